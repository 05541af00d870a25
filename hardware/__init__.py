"""Real-robot backend: motion-controller drivers, camera capture, safety envelope, wire logs.

``profile`` (the robot's YAML), ``safety`` (the envelope every command is checked against),
``protocol`` (grbl 1.1 / grblHAL: replies, status reports, the full error and alarm tables
and the alarm policy) + ``program`` (the plan → lines translation through
``planners.export_gcode``: only the controller's axes, G53, a time limit from lengths and
feeds), ``driver`` (pyserial, the ``[hardware]`` extra: streaming, ``?`` polling, completion
by state, holds, stops), ``emulator`` (grblHAL on a real pty, for tests and dry runs),
``check`` (``robodraw hardware check``), ``emulated_episode`` (a whole episode on the
emulator), ``capture`` (camera capture), ``faults`` (the hardware's errors), ``hardware_executor`` (:class:`~hardware.hardware_executor.HardwareExecutor`, the
env's Executor), ``serial_log`` (wire logs).
Nothing here is imported by the env; only the command line builds it.
"""
