"""The line protocol spoken to the motion controller: a small, GRBL-like G-code dialect.

Lines (newline-terminated, one acknowledged at a time):
``G0``/``G1`` with words ``X Y Z A B`` (mm, mm, mm, deg, deg) and ``F`` (mm/min), ``G21`` (mm),
``G90`` (absolute), ``G94`` (feed per minute), ``G4 P<s>`` (dwell), ``M2`` (end), ``$H`` (home),
``$X`` (unlock after an alarm). Real-time bytes (no newline, no acknowledgement): ``?`` status
report ``<Idle|MPos:x,y,z,a,b>``, ``!`` feed hold, ``~`` resume, ``0x18`` soft reset.
Replies: ``ok``, ``error:N``, ``ALARM:N`` (codes below, numbered as GRBL 1.1 numbers them).

The program itself comes from :func:`planners.export_gcode.plan_to_gcode`; this module
parses it into :class:`ProgramLine` objects that carry each motion's full target and the
stroke it belongs to, so the safety envelope can name what it refuses.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from planners.errors import InputError

AXES = ("X", "Y", "Z", "A", "B")
REALTIME_STATUS = b"?"
REALTIME_HOLD = b"!"
REALTIME_RESUME = b"~"
REALTIME_RESET = b"\x18"
REALTIME = (REALTIME_STATUS, REALTIME_HOLD, REALTIME_RESUME, REALTIME_RESET)
BANNER = "Grbl 1.1h ['$' for help]"

ERROR_CODES: dict[int, str] = {
    1: "expected command letter",
    2: "bad number format",
    3: "invalid $ statement",
    9: "G-code locked out during alarm or jog state",
    15: "travel exceeds machine limits",
    20: "unsupported or invalid G-code command",
    22: "feed rate has not yet been set or is undefined",
    24: "two G-code commands that both require the use of the XYZ axis words",
    25: "a G-code word was repeated in the block",
}
ALARM_CODES: dict[int, str] = {
    1: "hard limit triggered; position lost, re-homing required",
    2: "soft limit: motion target exceeds machine travel",
    3: "reset while in motion; position lost, re-homing recommended",
    9: "homing failed",
}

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
            codes.append(f"{letter}{int(float(num))}")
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
        table = ERROR_CODES if self.kind == "error" else ALARM_CODES
        return table.get(self.code, "unknown code") if self.kind != "ok" else "accepted"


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


@dataclass(frozen=True)
class Status:
    """A status report: machine state (Idle, Run, Hold, Alarm, Home) and position."""

    state: str
    mpos: tuple[float, float, float, float, float]
    fields: dict[str, str] = field(default_factory=dict)

    @property
    def idle(self) -> bool:
        return self.state == "Idle"


def format_status(state: str, mpos: tuple[float, ...]) -> str:
    return "<" + state + "|MPos:" + ",".join(f"{v:.3f}" for v in mpos) + ">"


def parse_status(line: str) -> Status | None:
    """``<State|MPos:x,y,z[,a,b]|…>`` → Status, or None if ``line`` is no status report."""
    s = line.strip()
    if not (s.startswith("<") and s.endswith(">")):
        return None
    parts = s[1:-1].split("|")
    state = parts[0].split(":")[0]
    mpos: tuple[float, ...] = ()
    extra: dict[str, str] = {}
    for p in parts[1:]:
        k, _, v = p.partition(":")
        if k == "MPos":
            try:
                mpos = tuple(float(x) for x in v.split(","))
            except ValueError:
                return None
        else:
            extra[k] = v
    mpos = (mpos + (0.0,) * 5)[:5]
    return Status(state, mpos, extra)  # type: ignore[arg-type]
