"""The controller's state the parts share: run state, position, modal G-code state, offsets.

One object, passed to the G-code interpreter, the ``$`` commands and the status report, so
each reads and changes the same machine without reaching into the controller.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hardware.emulator.machine import Pos

WCS = ("G54", "G55", "G56", "G57", "G58", "G59")


@dataclass
class ModalState:
    """The G-code modal state grbl keeps between lines (a soft reset restores all but the
    offsets: G10 offsets live in EEPROM, and grblHAL keeps G92)."""

    motion: str = "G0"
    feed: float = 0.0
    wcs: str = "G54"
    absolute: bool = True
    offsets: dict[str, list[float]] = field(default_factory=lambda: {w: [0.0] * 5 for w in WCS})
    g92: list[float] = field(default_factory=lambda: [0.0] * 5)


@dataclass
class MachineState:
    """Run state (``Idle``/``Run``/``Hold``/``Alarm``/``Home``), position and settings."""

    position: Pos
    settings: dict[int, float]
    state: str = "Idle"
    substate: str = ""
    alarm_code: int = 0
    critical: bool = False
    """A critical alarm: only a soft reset is accepted until one comes."""
    modal: ModalState = field(default_factory=ModalState)
    wco_dirty: bool = True
    """The work offset changed: the next status report carries ``WCO:``."""

    @property
    def wco(self) -> Pos:
        """The work coordinate offset in effect (active G54–G59 + G92)."""
        w = self.modal.offsets[self.modal.wcs]
        return tuple(a + b for a, b in zip(w, self.modal.g92))  # type: ignore[return-value]

    @property
    def moving(self) -> bool:
        """Motion in progress: a reset now loses the position (``ALARM:3``)."""
        return self.state in ("Run", "Home") or (self.state == "Hold" and self.substate == "1")

    def reset_modes(self) -> None:
        """A soft reset: modal state back to defaults, offsets kept."""
        m = self.modal
        self.modal = ModalState(offsets=m.offsets, g92=m.g92)
