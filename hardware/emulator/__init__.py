"""A grblHAL / grbl 1.1 motion controller on a real pseudo-terminal, for tests and dry runs.

:class:`ProtocolEmulator` opens a pty (``os.openpty``); the driver opens :attr:`port`, the
slave's path, exactly as it would open ``/dev/ttyUSB0``. A thread models what the firmware
does, point by point as grblHAL's core does it (``protocol.c``, ``gcode.c``, ``planner.c``):

* a serial receive buffer (bytes beyond it are lost, counted in :attr:`overflows`) and a
  **planner buffer** of ``planner_blocks`` moves: ``ok`` means *queued*; when the planner is
  full the parser stops reading and the ``ok`` waits until a block finishes;
* **motion timing**: every block takes the time of a rest-to-rest trapezoid at its feed
  (G0: the ``$110``+ max rates) and the ``$120``+ accelerations, scaled by ``time_scale``
  (1.0 = real time); ``M2``/``M30`` and ``G4`` wait for the planner to empty before their
  ``ok`` (so the ``ok`` to ``M2`` comes as late as the remaining motion;
  ``program_end_waits=False`` answers it at once while the motion goes on, as some firmware
  does);
* states ``Idle``/``Run``/``Hold:1`` (decelerating)/``Hold:0``/``Alarm``/``Home``; ``!``
  holds, ``~`` resumes, ``?`` answers ``<State|MPos:…|Bf:free,rx|FS:…|WCO:…>`` (``WPos`` when
  ``$10`` bit 0 is clear; ``WCO`` only every 10th report when idle, 30th when busy, or
  after a change, as grbl does);
* work offsets ``G54``–``G59`` (``G10 L2/L20``), ``G92``/``G92.1``, ``G53`` machine moves;
* ``$I`` (grblHAL: ``[AXS:n:XYZAB]``), ``$#``, ``$G``, ``$$``, ``$N=v``, ``$X``, ``$H``;
* a build with only some axes: a word for a missing axis is ``error:36`` on grblHAL
  (``error:20`` on grbl 1.1);
* **error persistence** (grblHAL at its default ``COMPATIBILITY_LEVEL`` 0): after an
  ``error:N`` every G-code line is answered with the same ``error:N`` until an empty line, a
  ``$`` command or a soft reset clears it;
* alarms: a soft-limit target raises ``ALARM:2``, a hard limit (injected) ``ALARM:1``; both
  are critical events ("[MSG:Reset to continue]"; ``$X``/``$H`` answer ``error:79`` and
  G-code ``error:9`` until a reset, then the machine stays locked until ``$X``/``$H``). A soft
  reset while in motion (``Run`` or ``Hold:1``) raises ``ALARM:3``; after a completed feed
  hold (``Hold:0``) it does not, and the position is kept.

Faults are injected by count of received motion lines (vanish: the port closes; crash: the
firmware dies with the port still open; a hard limit; an error reply), or by flags.

Modules: ``machine`` (the build, travel, faults, ``$$`` defaults), ``transport`` (the pty and
the receive buffer), ``planner`` (planner buffer and motion timing), ``state`` (run state,
position, modal state), ``gcode`` (the G-code interpreter), ``system`` (the ``$`` commands),
``report`` (the ``?`` status report), ``controller`` (:class:`ProtocolEmulator`, composing
them: the main loop, real-time commands, alarms and replies).
"""

from hardware.emulator.controller import ProtocolEmulator
from hardware.emulator.machine import (
    GRBL_BANNER,
    GRBLHAL_BANNER,
    Faults,
    Flavour,
    Pos,
    SoftLimits,
    default_settings,
)

__all__ = ["GRBLHAL_BANNER", "GRBL_BANNER", "Faults", "Flavour", "Pos", "ProtocolEmulator",
           "SoftLimits", "default_settings"]
