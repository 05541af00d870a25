"""A studio's brushes and papers, each a named variation of the default brush and paper.

Brushes differ in size (how wide the line grows with depth), stiffness (wolf and horse hair
are springy, goat hair soft: softer brushes trail and fall short more) and how the belly lays
down; papers in absorbency (ink bleeding past the hairs), friction against the hairs and
flatness (how much of the trace breaks at a light touch, thesis Fig 5.7). Every entry belongs
to one split — ``train``, ``val`` or ``test`` — so that a corrector can be tuned on some
brushes and papers and reported on others it has never seen.

Values are multipliers of (``*_x``) or replacements for the :class:`BrushConfig` /
:class:`PaperConfig` defaults; the reason for each range is in ``configs/sim.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from robodraw_env.sim.config import BrushConfig, PaperConfig

Split = Literal["train", "val", "test"]
SPLITS: tuple[str, ...] = ("train", "val", "test")


@dataclass(frozen=True)
class BrushSpec:
    """A brush: scale factors of the default brush's size, stiffness and contact."""

    name: str
    split: Split
    width_x: float = 1.0  # line width growth with depth (size of the tuft)
    tip_x: float = 1.0  # hairline width at first touch
    stiffness_x: float = 1.0  # lateral bending stiffness (hair kind, tuft length)
    preload_x: float = 1.0  # hair tips' contact force at first touch
    span_x: float = 1.0  # depth over which the belly lays down
    lean_x: float = 1.0  # splay of the pressed hairs off the ferrule axis

    def apply(self, b: BrushConfig) -> BrushConfig:
        return replace(b, width_per_mm=b.width_per_mm * self.width_x,
                       width_tip_mm=b.width_tip_mm * self.tip_x,
                       stiffness_N_m=b.stiffness_N_m * self.stiffness_x,
                       preload_N=b.preload_N * self.preload_x,
                       contact_span_mm=b.contact_span_mm * self.span_x,
                       lean_mm_per_mm=b.lean_mm_per_mm * self.lean_x)


@dataclass(frozen=True)
class PaperSpec:
    """A paper: absorbency (bleed), friction against the hairs and flatness."""

    name: str
    split: Split
    bleed_mm: float = 0.05  # ink spreading into the paper, added to the line width
    friction_x: float = 1.0  # hair–paper friction coefficient
    height_x: float = 1.0  # unevenness of sheet and board

    def apply_paper(self, p: PaperConfig) -> PaperConfig:
        return replace(p, height_std_mm=p.height_std_mm * self.height_x,
                       sheet_std_mm=p.sheet_std_mm * self.height_x)


BRUSHES: tuple[BrushSpec, ...] = (
    BrushSpec("medium-wolf", "train"),
    BrushSpec("small-weasel", "train", width_x=0.75, tip_x=0.8, stiffness_x=1.25, span_x=0.8),
    BrushSpec("large-goat", "train", width_x=1.3, tip_x=1.3, stiffness_x=0.75, preload_x=1.1,
              span_x=1.3, lean_x=1.3),
    BrushSpec("stiff-horse", "train", width_x=0.9, stiffness_x=1.45, preload_x=0.9, lean_x=0.7),
    BrushSpec("mixed-hair", "val", width_x=1.1, stiffness_x=0.9, span_x=1.1),
    BrushSpec("soft-small-goat", "val", width_x=0.85, tip_x=0.9, stiffness_x=0.8, lean_x=1.2),
    BrushSpec("long-wolf", "test", width_x=1.05, stiffness_x=0.85, preload_x=1.15, span_x=1.2),
    BrushSpec("thick-sheep", "test", width_x=1.2, tip_x=1.2, stiffness_x=1.1, lean_x=0.8),
)

PAPERS: tuple[PaperSpec, ...] = (
    PaperSpec("sized-xuan", "train"),
    PaperSpec("raw-xuan", "train", bleed_mm=0.12, friction_x=1.1, height_x=1.2),
    PaperSpec("cartridge", "train", bleed_mm=0.02, friction_x=0.85, height_x=0.7),
    PaperSpec("mulberry", "val", bleed_mm=0.08, friction_x=1.05, height_x=1.3),
    PaperSpec("bamboo", "test", bleed_mm=0.06, friction_x=0.95, height_x=1.1),
    PaperSpec("cotton-rag", "test", bleed_mm=0.09, friction_x=1.15, height_x=0.9),
)


def entries(kind: Literal["brush", "paper"], split: str) -> tuple:
    """Library entries of ``kind`` in ``split`` (``all``: every one; ``none``: empty)."""
    table = BRUSHES if kind == "brush" else PAPERS
    if split == "none":
        return ()
    if split == "all":
        return table
    if split not in SPLITS:
        raise ValueError(f"library split must be one of {SPLITS + ('all', 'none')}, got {split!r}")
    return tuple(e for e in table if e.split == split)


def by_name(kind: Literal["brush", "paper"], name: str) -> BrushSpec | PaperSpec:
    table = BRUSHES if kind == "brush" else PAPERS
    for e in table:
        if e.name == name:
            return e
    raise KeyError(f"no {kind} named {name!r}; known: {[e.name for e in table]}")


def sample(rng: np.random.Generator, split: str) -> tuple[BrushSpec | None, PaperSpec | None]:
    """One brush and one paper of ``split`` (``None`` each when the split is ``none``)."""
    b, p = entries("brush", split), entries("paper", split)
    return (b[int(rng.integers(len(b)))] if b else None,
            p[int(rng.integers(len(p)))] if p else None)
