"""The ``robodraw`` command line: thin wiring of commands to the packages (the one place
that imports all of them)."""

__version__ = "0.1.0"
