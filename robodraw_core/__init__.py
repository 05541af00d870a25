"""The foundation every stage stands on: user-facing errors, typed config loading, image I/O.

It imports nothing of the project's other packages (``planners``, ``robodraw_env``,
``agents``, ``hardware``, ``robodraw``): they all import it. See ``docs/architecture.md``.
"""
