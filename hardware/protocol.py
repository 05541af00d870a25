"""The line protocol spoken to the motion controller: grbl 1.1 / grblHAL.

Lines (newline-terminated): ``G0``/``G1`` with words ``X Y Z A B`` (mm, mm, mm, deg, deg) and
``F`` (mm/min), ``G53`` (machine coordinates, this line only), ``G21`` (mm), ``G90``
(absolute), ``G94`` (feed per minute), ``G4 P<s>`` (dwell; waits for the planner to empty),
``M2`` (end; acknowledged only after all queued motion has finished), ``$H`` (home), ``$X``
(unlock), ``$I`` (build info, grblHAL's ``[AXS:n:XYZAB]``), ``$#`` (work offsets), ``$$``
(settings), ``$G`` (modal state). ``ok`` means *queued in the planner*, not done: the
machine is finished when ``?`` reports ``Idle`` with an empty planner (``Bf:``). Real-time
bytes (no newline, no acknowledgement): ``?`` status report ``<Idle|MPos:…|Bf:…|WCO:…>``
(``WPos:`` instead of ``MPos:`` when ``$10`` bit 0 is clear), ``!`` feed hold, ``~`` cycle
start / resume, ``0x18`` soft reset. Replies: ``ok``, ``error:N``, ``ALARM:N`` (the full
grblHAL tables below).

The program itself comes from :func:`planners.export_gcode.plan_to_gcode`; this module
parses it into :class:`ProgramLine` objects that carry each motion's full target and the
stroke it belongs to, so the safety envelope can name what it refuses.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from robodraw_core.errors import InputError

AXES = ("X", "Y", "Z", "A", "B")
REALTIME_STATUS = b"?"
REALTIME_HOLD = b"!"
REALTIME_RESUME = b"~"
REALTIME_RESET = b"\x18"
REALTIME = (REALTIME_STATUS, REALTIME_HOLD, REALTIME_RESUME, REALTIME_RESET)

# grbl 1.1 / grblHAL status codes (grblHAL core errors.h; 1-38 are grbl 1.1's own numbering)
ERROR_CODES: dict[int, str] = {
    1: "G-code words consist of a letter and a value; the letter was not found",
    2: "missing G-code word value or bad number format",
    3: "'$' system command not recognized or not supported",
    4: "negative value received for an expected positive value",
    5: "homing cycle failure: homing is not enabled in the settings",
    6: "step pulse time must be at least 3 microseconds (grblHAL: 2)",
    7: "settings read failed; affected settings were restored to defaults",
    8: "'$' command only valid when the controller is Idle",
    9: "G-code locked out during alarm or jog state",
    10: "soft limits cannot be enabled without homing also enabled",
    11: "max characters per line exceeded; the line was not executed",
    12: "'$' setting value would exceed the maximum step rate",
    13: "safety door detected as opened and door state initiated",
    14: "build info or startup line exceeded the line length limit; not stored",
    15: "jog target exceeds machine travel; jog ignored",
    16: "jog command has no '=' or contains prohibited G-code",
    17: "laser mode requires PWM output",
    18: "reset asserted",
    19: "non-positive value",
    20: "unsupported or invalid G-code command found in block",
    21: "more than one G-code command from the same modal group in block",
    22: "feed rate has not yet been set or is undefined",
    23: "G-code command in block requires an integer value",
    24: "more than one G-code command that requires axis words found in block",
    25: "repeated G-code word found in block",
    26: "no axis words found in block for a command or modal state that requires them",
    27: "line number value is invalid",
    28: "G-code command is missing a required value word",
    29: "G59.x work coordinate systems are not supported",
    30: "G53 only allowed with G0 and G1 motion modes",
    31: "axis words found in block when no command or modal state uses them",
    32: "G2/G3 arcs require at least one in-plane axis word",
    33: "motion command target is invalid",
    34: "arc radius value is invalid",
    35: "G2/G3 arcs require at least one in-plane offset word",
    36: "unused value words found in block (e.g. an axis letter this controller build does not have)",
    37: "G43.1 dynamic tool length offset is not assigned to the configured tool length axis",
    38: "tool number greater than max supported value or undefined tool selected",
    39: "value out of range",
    40: "G-code command not allowed when a tool change is pending",
    41: "spindle not running when motion commanded in CSS or spindle sync mode",
    42: "plane must be ZX for threading",
    43: "max feed rate exceeded",
    44: "RPM out of range",
    45: "only homing is allowed when a limit switch is engaged",
    46: "home the machine to continue",
    47: "ATC: current tool is not set (set it with M61)",
    48: "value word conflict",
    49: "power-on self test failed; a hard reset is required",
    50: "emergency stop active",
    51: "motor fault",
    52: "setting value is out of range",
    53: "setting is not available (limited driver support)",
    54: "retract position is less than drill depth",
    55: "attempt to home two auto-squared axes at the same time",
    56: "coordinate system is locked",
    57: "unexpected file demarcation",
    58: "port is not available",
    60: "SD card mount failed",
    61: "file read error",
    62: "failed to open directory",
    63: "directory not found",
    64: "SD card not mounted",
    65: "file system not mounted",
    66: "file system is read only",
    70: "Bluetooth initialisation failed",
    71: "unknown operation in expression",
    72: "divide by zero in expression",
    73: "expression argument out of range",
    74: "invalid expression argument",
    75: "expression syntax error",
    76: "expression result is NaN or infinite",
    77: "authentication required",
    78: "access denied",
    79: "not allowed while a critical event is active (reset the controller first)",
    80: "flow statement only allowed in a file system macro",
    81: "unknown flow statement",
    82: "stack overflow while executing a flow statement",
    83: "out of memory while executing a flow statement",
    84: "could not open file",
    253: "user defined error",
}


@dataclass(frozen=True)
class AlarmInfo:
    """What an alarm means and what may be done about it (the executor's alarm policy)."""

    meaning: str
    position_kept: bool
    """True when the controller still knows where it is (an unlock cannot cause a crash)."""
    operator: str
    """What the operator must do before the next drawing."""


# grblHAL core alarms.h (1-9 are grbl 1.1's). position_kept follows the firmware's own
# descriptions: only a soft limit (feed hold before the stop) and the probe alarms keep it.
ALARMS: dict[int, AlarmInfo] = {
    1: AlarmInfo("hard limit triggered; machine position is likely lost", False,
                 "clear the limit switch, reset the controller (Ctrl-X) and re-home ($H)"),
    2: AlarmInfo("soft limit: a motion target exceeds machine travel; position retained", True,
                 "reset the controller (Ctrl-X) and unlock ($X); check the profile's envelope "
                 "against the controller's $130-$135 travel"),
    3: AlarmInfo("reset while in motion; machine position is likely lost", False,
                 "re-home the machine ($H); unlock ($X) only if you know the position is right"),
    4: AlarmInfo("probe fail: probe not in the expected initial state", True,
                 "check the probe, then unlock ($X)"),
    5: AlarmInfo("probe fail: no contact within the programmed travel", True,
                 "check the probe, then unlock ($X)"),
    6: AlarmInfo("homing fail: the homing cycle was reset", False, "re-home ($H)"),
    7: AlarmInfo("homing fail: safety door opened during homing", False,
                 "close the door and re-home ($H)"),
    8: AlarmInfo("homing fail: pull-off travel failed to clear the limit switch", False,
                 "increase the pull-off setting ($27) or check the wiring, then re-home ($H)"),
    9: AlarmInfo("homing fail: limit switch not found within the search distance", False,
                 "check max travel ($130-$135) and the switch wiring, then re-home ($H)"),
    10: AlarmInfo("e-stop asserted", False, "clear the e-stop, reset the controller and re-home ($H)"),
    11: AlarmInfo("homing required", False, "home the machine ($H)"),
    12: AlarmInfo("limit switch engaged", False, "clear the limit switch, then reset and re-home ($H)"),
    13: AlarmInfo("probe protection triggered", True, "clear the probe, then unlock ($X)"),
    14: AlarmInfo("spindle at-speed timeout", True, "check the spindle, then unlock ($X)"),
    15: AlarmInfo("homing fail: second switch of an auto-squared axis not found", False,
                 "check the switches, then re-home ($H)"),
    16: AlarmInfo("power-on self test failed", False, "power-cycle the controller"),
    17: AlarmInfo("motor fault", False, "check the motor drivers, power-cycle, re-home ($H)"),
    18: AlarmInfo("homing fail: bad configuration", False, "fix the homing settings, re-home ($H)"),
}
ALARM_CODES: dict[int, str] = {k: v.meaning for k, v in ALARMS.items()}
CRITICAL_ALARMS = frozenset({1, 2, 10, 17})
"""Alarms after which grblHAL refuses everything but a soft reset ("[MSG:Reset to continue]")."""

_WORD = re.compile(r"([A-Za-z$])\s*([-+]?(?:\d+\.?\d*|\.\d+))?")


@dataclass(frozen=True)
class Block:
    """One parsed line: its G/M codes and axis/feed/parameter words."""

    codes: tuple[str, ...]
    words: dict[str, float]
    text: str

    @property
    def is_motion(self) -> bool:
        return any(c in ("G0", "G1") for c in self.codes)


def strip_comment(line: str) -> str:
    """The line without ``;`` comments, ``( … )`` comments and surrounding blanks."""
    line = line.split(";", 1)[0]
    line = re.sub(r"\([^)]*\)", "", line)
    return line.strip()


def parse_block(line: str) -> Block:
    """Parse one G-code line (comments already allowed); raises InputError on bad syntax."""
    text = strip_comment(line)
    codes: list[str] = []
    words: dict[str, float] = {}
    pos = 0
    compact = text.replace(" ", "").upper()
    if compact.startswith("$"):
        return Block((compact,), {}, text)
    while pos < len(compact):
        m = _WORD.match(compact, pos)
        if m is None or m.start() != pos:
            raise InputError(f"line {line!r}: cannot read a G-code word at {compact[pos:]!r}")
        letter, num = m.group(1), m.group(2)
        if num is None:
            raise InputError(f"line {line!r}: word {letter!r} has no number")
        if letter in "GM":
            v = float(num)
            codes.append(f"{letter}{int(v)}" if v == int(v) else f"{letter}{v:g}")
        else:
            if letter in words:
                raise InputError(f"line {line!r}: word {letter} repeated")
            words[letter] = float(num)
        pos = m.end()
    return Block(tuple(codes), words, text)


@dataclass(frozen=True)
class ProgramLine:
    """A line to send, with the machine position it ends at and where it came from."""

    text: str
    index: int
    """Position in the program (0-based)."""
    target: tuple[float, float, float, float, float] | None = None
    """(X, Y, Z, A, B) after a motion line, in machine units; None for non-motion lines."""
    feed: float | None = None
    rapid: bool = False
    start: tuple[float, float, float, float, float] | None = None
    stroke_id: int | None = None
    stroke_number: int | None = None
    """1-based position of the stroke in the plan's execution order."""

    @property
    def is_motion(self) -> bool:
        return self.target is not None

    def where(self) -> str:
        s = f"program line {self.index + 1}"
        if self.stroke_id is not None:
            s += f" (stroke {self.stroke_number}, id {self.stroke_id})"
        return s


_STROKE_COMMENT = re.compile(r";\s*stroke\s+(\d+)\s+\(id\s+(-?\d+)\)")


def parse_program(text: str, start: tuple[float, float, float, float, float] | None = None
                  ) -> list[ProgramLine]:
    """Lines of a G-code program with each motion's full target (modal G0/G1, F, absolute).

    ``start`` is the machine position before the first line; axes not yet commanded keep
    it (``None``: unknown, treated as 0 for A/B and refused for X/Y/Z by the envelope only
    if a motion leaves one of them unset).
    """
    pos: list[float | None] = list(start) if start is not None else [None] * 5
    motion: str | None = None
    feed: float | None = None
    stroke_id: int | None = None
    stroke_no: int | None = None
    out: list[ProgramLine] = []
    for raw in text.splitlines():
        m = _STROKE_COMMENT.search(raw)
        if m:
            stroke_no, stroke_id = int(m.group(1)), int(m.group(2))
        body = strip_comment(raw)
        if not body:
            continue
        block = parse_block(body)
        for c in block.codes:
            if c in ("G0", "G1"):
                motion = c
            elif c in ("G20", "G91"):
                raise InputError(f"line {body!r}: only mm (G21) and absolute (G90) programs are supported")
        if "F" in block.words:
            feed = block.words["F"]
        axes_given = [a for a in AXES if a in block.words]
        idx = len(out)
        if axes_given and motion is not None and not any(c.startswith("G4") for c in block.codes):
            before = tuple(pos)
            for k, a in enumerate(AXES):
                if a in block.words:
                    pos[k] = block.words[a]
            target = tuple(0.0 if (v is None and k >= 3) else (float("nan") if v is None else v)
                           for k, v in enumerate(pos))
            startp = None if any(v is None for v in before[:3]) else tuple(
                0.0 if v is None else v for v in before)
            out.append(ProgramLine(body, idx, target, feed, motion == "G0", startp,  # type: ignore[arg-type]
                                   stroke_id, stroke_no))
        else:
            out.append(ProgramLine(body, idx, stroke_id=stroke_id, stroke_number=stroke_no))
        if body.upper().startswith("M2"):
            stroke_id = stroke_no = None
    return out


def motion_line(target: dict[str, float], feed: float | None = None, rapid: bool = False,
                decimals: int = 3) -> str:
    """``G0``/``G1`` with the given axis words, formatted like the program."""
    parts = ["G0" if rapid else "G1"]
    for a in AXES:
        if a in target:
            parts.append(f"{a}{target[a]:.{decimals}f}")
    if feed is not None:
        parts.append(f"F{feed:.{decimals}f}")
    return " ".join(parts)


# --- replies ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reply:
    kind: str  # "ok" | "error" | "alarm"
    code: int = 0
    text: str = "ok"

    @property
    def meaning(self) -> str:
        if self.kind == "ok":
            return "accepted"
        table = ERROR_CODES if self.kind == "error" else ALARM_CODES
        return table.get(self.code, f"code {self.code} is not in the grbl/grblHAL tables")


def parse_reply(line: str) -> Reply | None:
    """An acknowledgement (``ok``/``error:N``/``ALARM:N``), or None for any other message."""
    s = line.strip()
    if s == "ok":
        return Reply("ok")
    for prefix, kind in (("error:", "error"), ("ALARM:", "alarm")):
        if s.startswith(prefix):
            try:
                return Reply(kind, int(s[len(prefix):]), s)
            except ValueError:
                return Reply(kind, -1, s)
    return None


def describe_alarm(code: int) -> str:
    info = ALARMS.get(code)
    return f"ALARM:{code} ({info.meaning})" if info else f"ALARM:{code} (not in the grblHAL alarm table)"


# --- status reports -------------------------------------------------------------------------
Vec = tuple[float, ...]


@dataclass(frozen=True)
class Status:
    """A status report: state (Idle, Run, Hold, Jog, Alarm, Door, Check, Home, Sleep, Tool),
    machine position, and the optional fields (``Bf:`` planner/receive buffer, ``WCO:``)."""

    state: str
    mpos: tuple[float, float, float, float, float]
    fields: dict[str, str] = field(default_factory=dict)
    substate: str = ""
    wco: tuple[float, float, float, float, float] | None = None
    """Work coordinate offset in effect (reported every few reports; carried over by the driver)."""
    reported_wpos: bool = False
    """True when the controller reported WPos ($10 bit 0 clear): ``mpos`` = WPos + WCO."""

    @property
    def idle(self) -> bool:
        return self.state == "Idle"

    @property
    def text(self) -> str:
        return f"{self.state}:{self.substate}" if self.substate else self.state

    @property
    def planner_free(self) -> int | None:
        """Free planner blocks from ``Bf:`` (None when the controller does not report it)."""
        bf = self.fields.get("Bf")
        if not bf:
            return None
        try:
            return int(bf.split(",")[0])
        except ValueError:
            return None

    @property
    def wpos(self) -> tuple[float, ...]:
        w = self.wco or (0.0,) * 5
        return tuple(m - o for m, o in zip(self.mpos, w))


def _pad5(v: Vec) -> tuple[float, float, float, float, float]:
    return (tuple(v) + (0.0,) * 5)[:5]  # type: ignore[return-value]


def format_status(state: str, pos: Vec, fields: dict[str, str] | None = None, wpos: bool = False,
                  n_axes: int = 5) -> str:
    key = "WPos" if wpos else "MPos"
    parts = [state, key + ":" + ",".join(f"{v:.3f}" for v in tuple(pos)[:n_axes])]
    for k, v in (fields or {}).items():
        parts.append(f"{k}:{v}")
    return "<" + "|".join(parts) + ">"


def parse_status(line: str, last_wco: Vec | None = None) -> Status | None:
    """``<State[:sub]|MPos:…|…>`` or ``<…|WPos:…|…>`` → Status (machine position either way:
    MPos = WPos + WCO, with the last reported WCO when this report carries none), or None."""
    s = line.strip()
    if not (s.startswith("<") and s.endswith(">")):
        return None
    parts = s[1:-1].split("|")
    state, _, sub = parts[0].partition(":")
    pos: Vec | None = None
    wpos = False
    extra: dict[str, str] = {}
    wco: Vec | None = last_wco
    for p in parts[1:]:
        k, _, v = p.partition(":")
        try:
            if k in ("MPos", "WPos"):
                pos = tuple(float(x) for x in v.split(","))
                wpos = k == "WPos"
            elif k == "WCO":
                wco = tuple(float(x) for x in v.split(","))
                extra[k] = v
            else:
                extra[k] = v
        except ValueError:
            return None
    if pos is None:
        return None
    wco5 = _pad5(wco) if wco is not None else None
    m = _pad5(pos)
    if wpos:
        if wco5 is None:
            wco5 = (0.0,) * 5  # type: ignore[assignment]
        m = tuple(a + b for a, b in zip(m, wco5))  # type: ignore[assignment]
    return Status(state, m, extra, sub, wco5, wpos)


# --- $I, $#, $$ ------------------------------------------------------------------------------
@dataclass(frozen=True)
class BuildInfo:
    """What ``$I`` says about the firmware build."""

    version: str = ""
    firmware: str = "grbl"
    axes: str = "XYZ"
    """Axis letters of this build (grblHAL ``[AXS:n:XYZAB]``; grbl 1.1 has XYZ only)."""
    planner_blocks: int | None = None
    rx_buffer_bytes: int | None = None
    lines: tuple[str, ...] = ()


def parse_build_info(lines: list[str]) -> BuildInfo:
    version, firmware, axes = "", "grbl", ""
    blocks = rx = None
    for ln in lines:
        body = ln.strip()[1:-1] if ln.startswith("[") and ln.endswith("]") else ""
        key, _, val = body.partition(":")
        if key == "VER":
            version = val.rstrip(":")
        elif key == "FIRMWARE":
            firmware = val
        elif key == "AXS":
            _, _, axes = val.partition(":")
        elif key == "OPT":
            bits = val.split(",")
            try:
                blocks = int(bits[1]) if len(bits) > 1 else None
                rx = int(bits[2]) if len(bits) > 2 else None
            except ValueError:
                pass
    return BuildInfo(version, firmware, axes.upper() or "XYZ", blocks, rx, tuple(lines))


def parse_offsets(lines: list[str]) -> dict[str, tuple[float, ...]]:
    """``$#`` → {"G54": (x, y, z, …), …, "G92": …, "TLO": (z,)} (the PRB entry is skipped)."""
    out: dict[str, tuple[float, ...]] = {}
    for ln in lines:
        if not (ln.startswith("[") and ln.endswith("]")):
            continue
        key, _, val = ln[1:-1].partition(":")
        if key == "PRB":
            continue
        try:
            out[key] = tuple(float(x) for x in val.split(":")[0].split(","))
        except ValueError:
            continue
    return out


def parse_settings(lines: list[str]) -> dict[int, float]:
    """``$$`` → {number: value} (non-numeric values, e.g. strings, are skipped)."""
    out: dict[int, float] = {}
    for ln in lines:
        m = re.match(r"\$(\d+)=([-+]?[\d.]+)", ln.strip())
        if m:
            out[int(m.group(1))] = float(m.group(2))
    return out


def parse_modes(lines: list[str]) -> tuple[str, ...]:
    """``$G`` → the active modal words, e.g. ("G0", "G54", "G17", "G21", "G90", …)."""
    for ln in lines:
        if ln.startswith("[GC:") and ln.endswith("]"):
            return tuple(ln[4:-1].split())
    return ()
