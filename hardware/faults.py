"""Errors of the hardware backend, each worded for the operator (port, line, axis, limit)."""

from __future__ import annotations

from robodraw_core.errors import RobodrawError


class HardwareError(RobodrawError):
    """Something went wrong talking to the robot or the camera."""


class SafetyError(HardwareError):
    """A command (or a whole plan) would leave the configured safety envelope; nothing was sent."""


class ConnectionLost(HardwareError):
    """The serial port vanished or stopped answering; names the port and the line in flight."""

    def __init__(self, port: str, line: str | None, cause: str) -> None:
        flight = f" while {line!r} was in flight" if line else ""
        super().__init__(f"serial port {port}: connection lost{flight}: {cause}")
        self.port = port
        self.line = line
        self.cause = cause


class ControllerError(HardwareError):
    """The motion controller refused a line (``error:N``) or raised an alarm (``ALARM:N``)."""

    def __init__(self, port: str, line: str | None, reply: str, meaning: str) -> None:
        on = f" to {line!r}" if line else ""
        super().__init__(f"serial port {port}: controller replied {reply}{on} ({meaning})")
        self.port = port
        self.line = line
        self.reply = reply
        self.meaning = meaning

    @property
    def is_alarm(self) -> bool:
        return self.reply.upper().startswith("ALARM")


class EmergencyStop(HardwareError):
    """Streaming was stopped by an e-stop (feed hold + reset) before the program finished."""


class CameraError(HardwareError):
    """The camera could not be opened or returned no frame."""
