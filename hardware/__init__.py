"""Real-robot backend: motion-controller drivers, camera capture, safety envelope, run logs.

``profile`` (the robot's YAML), ``safety`` (the envelope every command is checked against),
``protocol`` + ``program`` (the GRBL-like dialect and the plan → lines translation, through
``planners.export_gcode``), ``driver`` (pyserial, the ``[hardware]`` extra), ``emulator`` (the
controller on a real pty, for tests and dry runs), ``camera``, ``executor``
(:class:`~hardware.executor.HardwareExecutor`, the env's Executor), ``runlog`` (wire logs).
Nothing here is imported by the env; only the command line builds it.
"""
