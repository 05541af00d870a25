"""The ``$`` system commands: ``$X``, ``$H``, ``$G``, ``$$``, ``$I``, ``$#``, ``$N=v``.

These are what the driver's handshake and its alarm recovery use, so each answers with the
lines and status codes grblHAL (or grbl 1.1) gives; the replies go out through ``write``
before the command's own ``ok``/``error:N``.
"""

from __future__ import annotations

from collections.abc import Callable

from hardware.emulator.machine import Build
from hardware.emulator.planner import Planner
from hardware.emulator.state import WCS, MachineState
from hardware.emulator.transport import RxBuffer


class SystemCommands:
    """Runs one ``$`` line; the informational lines are written, the status code returned."""

    def __init__(self, build: Build, machine: MachineState, planner: Planner, rx: RxBuffer,
                 write: Callable[[str], None]) -> None:
        self.build = build
        self.machine = machine
        self.planner = planner
        self.rx = rx
        self.write = write

    def run(self, cmd: str) -> int:
        """0 or grbl's error code for one upper-cased, blank-free ``$`` command."""
        m = self.machine
        if cmd in ("$X", "$H"):
            return self._unlock_or_home(cmd)
        if cmd == "$G":
            return self._modes()
        if cmd == "$$":
            return 8 if m.state in ("Run", "Hold") else self._settings()
        if m.state not in ("Idle", "Alarm"):
            return 8
        if cmd == "$I":
            return self._build_info()
        if cmd == "$#":
            return self._offsets()
        if "=" in cmd and cmd[1:].split("=")[0].isdigit():
            return self._set(cmd)
        return 3

    def _unlock_or_home(self, cmd: str) -> int:
        """After a critical alarm only a reset is accepted; then ``$X`` unlocks in place and
        ``$H`` homes (if ``$22`` enables it)."""
        m = self.machine
        if m.critical:
            return 79 if self.build.flavour == "grblhal" else 9
        if cmd == "$X":
            if m.state == "Alarm":
                m.state, m.alarm_code = "Idle", 0
                self.write("[MSG:Caution: Unlocked]")
            return 0
        if not m.settings.get(22, 0):
            return 5
        if m.state not in ("Idle", "Alarm"):
            return 8
        m.position = self.build.limits.home
        m.state, m.alarm_code = "Idle", 0
        return 0

    def _modes(self) -> int:
        p = self.machine.modal
        self.write(f"[GC:{p.motion} {p.wcs} G17 G21 {'G90' if p.absolute else 'G91'} G94 M5 M9 "
                   f"T0 F{p.feed:g} S0]")
        return 0

    def _settings(self) -> int:
        s = self.machine.settings
        for k in sorted(s):
            v = s[k]
            self.write(f"${k}={int(v) if v == int(v) else f'{v:.3f}'}")
        return 0

    def _build_info(self) -> int:
        grblhal = self.build.flavour == "grblhal"
        self.write("[VER:1.1f.20231210:]" if grblhal else "[VER:1.1h.20190830:]")
        self.write(f"[OPT:V,{self.planner.capacity},{self.rx.capacity}]")
        if grblhal:
            axes = self.build.axes
            self.write(f"[AXS:{len(axes)}:{axes}]")
            self.write("[FIRMWARE:grblHAL]")
        return 0

    def _offsets(self) -> int:
        n = len(self.build.axes)
        p = self.machine.modal

        def fmt(v: list[float] | tuple[float, ...]) -> str:
            return ",".join(f"{x:.3f}" for x in list(v)[:n])

        for w in WCS:
            self.write(f"[{w}:{fmt(p.offsets[w])}]")
        self.write(f"[G28:{fmt([0.0] * 5)}]")
        self.write(f"[G30:{fmt([0.0] * 5)}]")
        self.write(f"[G92:{fmt(p.g92)}]")
        self.write("[TLO:0.000]")
        self.write(f"[PRB:{fmt([0.0] * 5)}:0]")
        return 0

    def _set(self, cmd: str) -> int:
        """``$N=v``; ``$10`` changes what the next report shows, so it carries ``WCO:``."""
        key, _, val = cmd[1:].partition("=")
        try:
            self.machine.settings[int(key)] = float(val)
        except ValueError:
            return 2
        if int(key) == 10:
            self.machine.wco_dirty = True
        return 0
