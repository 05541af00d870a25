"""The planner buffer and motion timing, as grbl's ``planner.c`` bounds them.

``ok`` means *queued here*: the parser stops when this buffer is full, and ``M2``/``G4`` wait
until it is empty. Each block takes the time of a rest-to-rest trapezoid (no junction
blending, so a program takes at least as long as on a real controller).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from hardware.emulator.machine import Pos


@dataclass
class Block:
    """One queued move."""

    target: Pos
    duration: float
    """Machine seconds (before ``time_scale``)."""
    motion_no: int = 0
    start: Pos | None = None
    """Where it began executing (None while it waits in the queue)."""
    elapsed: float = 0.0


def block_time(settings: dict[int, float], start: Pos, target: Pos, feed: float | None) -> float:
    """Rest-to-rest trapezoid time of one move (grbl limits each axis to its rate/accel);
    ``feed`` None is a rapid (G0) at the ``$110``+ max rates."""
    d = [t - s for s, t in zip(start, target)]
    length = math.sqrt(sum(v * v for v in d))
    if length <= 0:
        return 0.0
    unit = [v / length for v in d]
    v_max = math.inf
    a_max = math.inf
    for k, u in enumerate(unit):
        if abs(u) > 1e-12:
            rate = settings.get(110 + k, 1000.0) / 60.0
            acc = settings.get(120 + k, 100.0)
            v_max = min(v_max, rate / abs(u))
            a_max = min(a_max, acc / abs(u))
    v = v_max if feed is None else min(v_max, feed / 60.0)
    if length >= v * v / a_max:
        return length / v + v / a_max
    return 2.0 * math.sqrt(length / a_max)


def interpolate(b: Block, position: Pos) -> Pos:
    """Where the machine is inside block ``b`` (``position`` if it has not started)."""
    if b.start is None or b.duration <= 0:
        return position
    f = min(1.0, b.elapsed / b.duration)
    return tuple(s + (t - s) * f for s, t in zip(b.start, b.target))  # type: ignore[return-value]


class Planner:
    """A bounded FIFO of blocks; the head is the one executing."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.blocks: deque[Block] = deque()
        self.max_planned = 0
        """Most blocks ever queued at once."""

    def __len__(self) -> int:
        return len(self.blocks)

    @property
    def full(self) -> bool:
        return len(self.blocks) >= self.capacity

    @property
    def head_started(self) -> bool:
        """A block is executing (the machine is between two points)."""
        return bool(self.blocks) and self.blocks[0].start is not None

    def end(self, position: Pos) -> Pos:
        """Where the machine will be once everything queued has run."""
        return self.blocks[-1].target if self.blocks else position

    def live_position(self, position: Pos) -> Pos:
        """The position now, inside the executing block."""
        return interpolate(self.blocks[0], position) if self.blocks else position

    def push(self, block: Block) -> None:
        self.blocks.append(block)
        self.max_planned = max(self.max_planned, len(self.blocks))

    def clear(self) -> None:
        self.blocks.clear()

    def advance(self, position: Pos, seconds: float, alarm_motion: int | None) -> tuple[Pos, bool]:
        """Run ``seconds`` of machine time from ``position``. Returns the new position and
        whether block number ``alarm_motion`` just started (an injected limit-switch hit: the
        caller raises the alarm, the block never moves)."""
        while seconds > 0 and self.blocks:
            b = self.blocks[0]
            if b.start is None:
                b.start = position
                if alarm_motion is not None and b.motion_no == alarm_motion:
                    return position, True
            need = b.duration - b.elapsed
            if seconds >= need:
                position = b.target
                self.blocks.popleft()
                seconds -= need
            else:
                b.elapsed += seconds
                position = interpolate(b, position)
                seconds = 0.0
        return position, False
