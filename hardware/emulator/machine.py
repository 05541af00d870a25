"""What the emulated controller is: its build (flavour, axes, timing), travel, faults, ``$$``.

Kept apart from the behaviour so every part (planner, G-code, ``$`` commands, reports) reads
the same description of the machine and none has to import the controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from hardware.protocol import AXES

Pos = tuple[float, float, float, float, float]
Flavour = Literal["grblhal", "grbl"]
GRBLHAL_BANNER = "GrblHAL 1.1f ['$' or '$HELP' for help]"
GRBL_BANNER = "Grbl 1.1h ['$' for help]"


@dataclass(frozen=True)
class SoftLimits:
    """The emulated machine's travel (its own limits, independent of the profile's envelope)."""

    lo: Pos = (0.0, 0.0, -5.0, -360.0, -90.0)
    hi: Pos = (800.0, 700.0, 145.0, 360.0, 90.0)
    home: Pos = (0.0, 0.0, 145.0, 0.0, 0.0)


@dataclass
class Faults:
    """Faults to inject, by 1-based count of received motion lines."""

    vanish_at_motion: int | None = None
    """Close the pty when this motion line arrives (it gets no reply)."""
    alarm_at_motion: int | None = None
    alarm_code: int = 1
    """Raise ``ALARM:<alarm_code>`` when that motion starts to execute (1: a limit switch hit)."""
    error_at_motion: int | None = None
    error_code: int = 33
    """Answer ``error:<error_code>`` to that motion line (33: motion target invalid)."""
    reply_delay_s: float = 0.0
    """Seconds the parser spends on each line before answering (a slow controller)."""
    silent: bool = False
    """Never answer lines or status queries (a hung controller, a wrong port)."""
    crash_at_motion: int | None = None
    """The firmware dies when this motion line arrives (a crash, a watchdog, the board's
    supply lost): motion stops where it is and nothing is answered any more, but the port
    stays open (the USB-serial bridge is still powered), unlike ``vanish_at_motion``."""


@dataclass
class Build:
    """The firmware build and its clock: what the parser accepts and how fast time runs."""

    axes: str
    flavour: Flavour
    limits: SoftLimits
    time_scale: float
    """Machine seconds → wall seconds (1.0 = real time, 0 = motion completes at once)."""
    program_end_waits: bool = True
    """``M2``/``M30`` wait for the planner to empty before their ``ok`` (grbl, grblHAL: a
    ``protocol_buffer_synchronize``). False: answered as soon as parsed while the queued
    motion goes on, as some firmware does, so an ``ok`` to the last line says nothing about
    the machine being done."""

    @property
    def banner(self) -> str:
        return GRBLHAL_BANNER if self.flavour == "grblhal" else GRBL_BANNER


def default_settings(axes: str, limits: SoftLimits) -> dict[int, float]:
    """``$$`` of the emulated build (numbering as grblHAL: axis k's settings are $1x0 + k)."""
    s: dict[int, float] = {0: 10, 1: 25, 10: 3, 11: 0.010, 12: 0.002, 13: 0, 20: 1, 21: 1,
                           22: 1, 23: 0}
    rate = {"X": 10000.0, "Y": 10000.0, "Z": 3000.0, "A": 20000.0, "B": 20000.0}
    acc = {"X": 500.0, "Y": 500.0, "Z": 200.0, "A": 1000.0, "B": 1000.0}
    for k, a in enumerate(AXES):
        if a in axes:
            s[100 + k] = 80.0
            s[110 + k] = rate[a]
            s[120 + k] = acc[a]
            s[130 + k] = limits.hi[k] - limits.lo[k]
    return s
