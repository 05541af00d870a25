"""The ``?`` status report: ``<State|MPos:…|Bf:free,rx|FS:…|WCO:…>`` as grbl formats it.

``$10`` picks ``MPos``/``WPos`` and whether ``Bf:`` is present; ``WCO:`` comes only every
10th report when idle, 30th when busy, or after a change, so the driver must remember the
last one it saw, exactly as against a real controller.
"""

from __future__ import annotations

from hardware.emulator.machine import Build
from hardware.emulator.planner import Planner
from hardware.emulator.state import MachineState
from hardware.emulator.transport import RxBuffer
from hardware.protocol import format_status


class StatusReporter:
    """Formats status reports; counts them for the ``WCO:`` refresh cadence."""

    def __init__(self, build: Build, machine: MachineState, planner: Planner,
                 rx: RxBuffer) -> None:
        self.build = build
        self.machine = machine
        self.planner = planner
        self.rx = rx
        self.reports = 0

    def report(self) -> str:
        m = self.machine
        pos = m.position
        if self.planner.head_started and m.state in ("Run", "Hold"):
            pos = self.planner.live_position(m.position)
        state = f"{m.state}:{m.substate}" if m.substate else m.state
        if m.state == "Alarm" and m.alarm_code and self.build.flavour == "grblhal":
            state = f"Alarm:{m.alarm_code}"  # grblHAL reports the code as the substate
        mask = int(m.settings.get(10, 1))
        fields: dict[str, str] = {}
        if mask & 2:
            free = self.planner.capacity - len(self.planner)
            fields["Bf"] = f"{free},{self.rx.capacity - len(self.rx)}"
        fields["FS"] = f"{m.modal.feed:g},0"
        n = len(self.build.axes)
        refresh = 30 if m.state in ("Run", "Hold", "Home") else 10
        self.reports += 1
        if m.wco_dirty or self.reports % refresh == 0:
            fields["WCO"] = ",".join(f"{v:.3f}" for v in m.wco[:n])
            m.wco_dirty = False
        shown = pos if mask & 1 else tuple(p - o for p, o in zip(pos, m.wco))
        if m.settings.get(13, 0):  # $13=1: report in inches (linear axes only)
            shown = tuple(v / 25.4 if k < 3 else v for k, v in enumerate(shown))
        return format_status(state, shown, fields, wpos=not mask & 1, n_axes=n)
