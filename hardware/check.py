"""``robodraw hardware check``: what the controller says about itself against the profile.

Connects (the driver's handshake: an empty line, ``$I``, ``$#``, ``$G``, then ``?`` and
``$$``), moves nothing, and lists what a first-run user must fix before drawing ("fix") and
what they should know ("note"): firmware and axes, state (with the alarm's remedy), work
offsets against ``serial.work_offsets``, soft/hard limits and homing, max travel against the
envelope's span, max rates against the profile's feeds, and the status report mask.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hardware.profile import HardwareProfile
from hardware.protocol import ALARMS, AXES, describe_alarm


@dataclass
class CheckReport:
    port: str
    firmware: str = ""
    version: str = ""
    banner: str = ""
    axes: str = ""
    planner_blocks: int | None = None
    rx_buffer_bytes: int | None = None
    state: str = ""
    machine_position: list[float] = field(default_factory=list)
    active_wcs: str = "G54"
    work_offset: dict[str, float] = field(default_factory=dict)
    settings: dict[int, float] = field(default_factory=dict)
    fix: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.fix

    def to_dict(self) -> dict[str, Any]:
        return {"port": self.port, "firmware": self.firmware, "version": self.version,
                "banner": self.banner, "axes": self.axes, "planner_blocks": self.planner_blocks,
                "rx_buffer_bytes": self.rx_buffer_bytes, "state": self.state,
                "machine_position": self.machine_position, "active_wcs": self.active_wcs,
                "work_offset": self.work_offset, "settings": {f"${k}": v for k, v in self.settings.items()},
                "fix": self.fix, "notes": self.notes, "ok": self.ok}


def check_controller(profile: HardwareProfile) -> CheckReport:
    """Connect to the profile's controller and compare it with the profile; moves nothing."""
    from hardware.driver import GrblDriver

    s = profile.serial
    rep = CheckReport(s.port)
    with GrblDriver(s.port, s.baud, reply_timeout_s=s.reply_timeout_s,
                    connect_timeout_s=s.connect_timeout_s) as drv:
        info = drv.info
        b = info.build
        rep.firmware, rep.version, rep.banner = b.firmware, b.version, info.banner
        rep.axes, rep.planner_blocks, rep.rx_buffer_bytes = b.axes, b.planner_blocks, b.rx_buffer_bytes
        st = drv.status()
        rep.state = st.text
        rep.machine_position = [round(v, 3) for v in st.mpos[:len(b.axes)]]
        rep.active_wcs = info.active_wcs
        rep.work_offset = {a: v for a, v in zip(AXES, info.work_offset())}
        if st.state in ("Idle", "Alarm"):
            rep.settings = drv.settings()
        alarm = int(st.substate) if st.substate.isdigit() else (drv.alarms[-1] if drv.alarms else 0)
    _compare(rep, profile, st.state, alarm)
    return rep


def _compare(rep: CheckReport, profile: HardwareProfile, state: str, alarm: int) -> None:
    s, safety, m = profile.serial, profile.safety, profile.motion
    fix, notes = rep.fix, rep.notes
    missing = [a for a in s.axes.upper() if a not in rep.axes]
    if missing:
        fix.append(f"the controller has axes {rep.axes} but serial.axes is {s.axes}: flash a build with "
                   f"{''.join(missing)} or set serial.axes: {rep.axes}")
    if state == "Alarm":
        info = ALARMS.get(alarm)
        what = describe_alarm(alarm) if alarm else "Alarm (locked)"
        fix.append(f"controller is in {what}: {info.operator if info else 'home it ($H), or unlock ($X)'}")
    elif state != "Idle":
        fix.append(f"controller is in {rep.state}, not Idle: let it finish, resume (~) or reset it")
    active = {a: v for a, v in rep.work_offset.items() if abs(v) > 1e-6}
    if active:
        desc = " ".join(f"{a}{v:g}" for a, v in active.items())
        if s.work_offsets == "require_zero":
            fix.append(f"work offset active ({rep.active_wcs}+G92: {desc}) and serial.work_offsets is "
                       f"require_zero: clear it (G10 L2 P{int(rep.active_wcs[1:]) - 53} X0 Y0 Z0; G92.1) "
                       "or set serial.work_offsets: g53")
        else:
            notes.append(f"work offset active ({rep.active_wcs}+G92: {desc}); serial.work_offsets is "
                         f"{s.work_offsets}, so {'every move carries G53' if s.work_offsets == 'g53' else 'it is zeroed before drawing'}")
    st = rep.settings
    if not st:
        notes.append("settings ($$) not read: the controller was not Idle")
        return
    if st.get(13, 0):
        fix.append("status reports are in inches ($13=1) but the profile is in mm: set $13=0")
    if not st.get(20, 0):
        fix.append("soft limits are off ($20=0): the controller will not refuse a move beyond its travel; "
                   "enable homing ($22=1) and soft limits ($20=1)")
    if not st.get(21, 0):
        notes.append("hard limits are off ($21=0): a limit switch will not stop the machine")
    if not st.get(22, 0):
        if s.home_on_connect:
            fix.append("serial.home_on_connect is true but homing is disabled ($22=0)")
        notes.append("homing is disabled ($22=0): machine coordinates are only as good as the power-on position")
    for k, a in enumerate(AXES):
        if a not in rep.axes or a not in s.axes.upper():
            continue
        rng = getattr(safety, a.lower())
        travel = st.get(130 + k)
        if travel is not None and rng.max - rng.min > travel + 1e-6:
            fix.append(f"safety.{a.lower()} spans {rng.max - rng.min:g} but ${130 + k} ({a} max travel) is "
                       f"{travel:g}: shrink the envelope to the machine's travel")
    rate_xy = min(st.get(110, float("inf")), st.get(111, float("inf")))
    for name in ("travel_feed_mm_min", "draw_feed_mm_min"):
        if getattr(m, name) > rate_xy:
            notes.append(f"motion.{name} {getattr(m, name):g} exceeds the X/Y max rate ($110/$111 {rate_xy:g}): "
                         "the controller will move slower than the profile says")
    if rate_xy != float("inf") and rate_xy > safety.max_feed_xy_mm_min:
        notes.append(f"G0 rapids run at the controller's max rates ($110/$111 {rate_xy:g} mm/min), above "
                     f"safety.max_feed_xy_mm_min {safety.max_feed_xy_mm_min:g}; lower $110/$111 if that is too fast")
    if 112 in st and m.plunge_feed_mm_min > st[112]:
        notes.append(f"motion.plunge_feed_mm_min {m.plunge_feed_mm_min:g} exceeds $112 {st[112]:g}")
    mask = int(st.get(10, 1))
    if not mask & 2:
        notes.append("status reports carry no planner state (Bf:, $10 bit 1): completion is judged "
                     "from Idle alone; $10=3 adds it")
    if not mask & 1:
        notes.append("status reports are in work coordinates ($10 bit 0 clear): the driver adds WCO")


def format_report(rep: CheckReport) -> str:
    lines = [f"controller on {rep.port}: {rep.firmware} {rep.version}" + (f" ({rep.banner})" if rep.banner else ""),
             f"  axes {rep.axes}; planner {rep.planner_blocks} blocks; receive buffer {rep.rx_buffer_bytes} bytes",
             f"  state {rep.state} at machine {rep.machine_position}",
             f"  work offset ({rep.active_wcs}+G92): "
             + " ".join(f"{a}{v:g}" for a, v in rep.work_offset.items())]
    if rep.settings:
        st = rep.settings
        lines.append(f"  soft limits $20={st.get(20, 0):g}, hard limits $21={st.get(21, 0):g}, "
                     f"homing $22={st.get(22, 0):g}, status mask $10={st.get(10, 0):g}")
        lines.append("  max travel " + " ".join(f"{a}{st[130 + k]:g}" for k, a in enumerate(AXES) if 130 + k in st)
                     + "; max rate " + " ".join(f"{a}{st[110 + k]:g}" for k, a in enumerate(AXES) if 110 + k in st))
    lines += [f"FIX: {f}" for f in rep.fix] + [f"note: {n}" for n in rep.notes]
    lines.append("ready to draw" if rep.ok else f"{len(rep.fix)} thing(s) to fix before drawing")
    return "\n".join(lines)
