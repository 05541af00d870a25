"""The thesis's three case studies (§5.3): drawings, steps and what the thesis's robot did.

Each case is a bundled drawing at the thesis's own size and pixel scale
(``benchmarks/make_bundled_drawing.py`` says how the sizes and line widths follow from the
thesis's numbers), the rule's steps the thesis used on it, and the thesis's outcome: the
execution at which the drawing was accepted, z there, and the junctions connected per
execution where the thesis gives them (case 1 counts them; cases 2 and 3 describe them).
"""

from __future__ import annotations

from dataclasses import dataclass

from planners.types import Drawing


@dataclass(frozen=True)
class ThesisCase:
    """One case study: the drawing, the rule's steps, and the thesis's numbers."""

    number: int
    drawing: str  # a bundled drawing's name
    title: str
    figures: str  # where the thesis shows it
    size_cm: tuple[float, float]  # width x height
    dz_step_mm: float
    dl_step_px: float
    accepted_at: int  # the execution the thesis accepted
    z_accepted_mm: float
    # connected junction fraction per execution (1st, 2nd, ...); None where not stated
    connected: tuple[float | None, ...]
    account: tuple[str, ...]  # what the thesis says of each execution
    # "we set z = 0 mm such that the brush tip is pressed more on the paper" (cases 2, 3)
    pressed_at_zero: bool = False

    @property
    def z_datum_mm(self) -> float:
        """How far this case's z = 0 lies below case 1's, where the hair tips just touch."""
        return Z_DATUM_MM if self.pressed_at_zero else 0.0

    @property
    def z_per_execution(self) -> tuple[float, ...]:
        """The rule's z at executions 1..accepted_at: from 0 by one step each time."""
        return tuple(round(k * self.dz_step_mm, 3) for k in range(self.accepted_at))

    def load(self) -> Drawing:
        """The bundled drawing at its own scale."""
        from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

        return load_image_drawing(bundled_drawing_path(self.drawing))


# fitted with the brush (agents/evaluation/case_fit.py, docs/fits/); the thesis gives no number
Z_DATUM_MM = 0.0

CASES: dict[int, ThesisCase] = {
    1: ThesisCase(
        1, "pavilion", "line drawing (26 junctions)", "Fig 4.2, 5.6-5.13", (17.4, 17.4),
        -0.3, 3.0, 7, -1.8,
        (None, 0 / 26, 11 / 26, 25 / 26, 26 / 26, 26 / 26, 26 / 26),
        ("z = 0: traces broken by uneven paper", "no junction connected",
         "11 of 26 connected", "25 of 26: junction 8 reopened (more force, more offset)",
         "all 26 connected, strokes still thin", "only pressed deeper", "accepted")),
    2: ThesisCase(
        2, "qinqing", "親情 in seal script", "Fig 3.19, 5.14", (3.29, 8.15),
        -0.4, 4.0, 4, -1.2,
        (None, None, 1.0, 1.0),
        ("z = 0 set to press more from the start", "only the cross junctions connected",
         "every junction connected, strokes still thin", "accepted"), True),
    3: ThesisCase(
        3, "tiger", "虎, a character painting", "Fig 3.18, 5.15-5.17", (16.4, 7.89),
        -0.3, 3.0, 4, -0.9,
        (None, None, None, 1.0),
        ("z = 0 set to press on the paper", "some junctions connected",
         "one stroke end at a junction still open, strokes still thin", "accepted"), True),
}


def case(number: int) -> ThesisCase:
    """The case study ``number`` (1, 2 or 3), with a clear error otherwise."""
    from robodraw_core.errors import InputError

    if number not in CASES:
        raise InputError(f"case: expected one of {sorted(CASES)}, got {number!r}")
    return CASES[number]
