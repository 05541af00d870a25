"""Line stroke extraction (thesis §3.1–3.5): ink mask → strokes with junctions and tangents.

Pipeline: denoise (specks, pin-holes) → skeleton (scikit-image) → skeleton graph → prune
spurs shorter than the local line width → junctions: union of the maximum inscribed circles
(MIC, radius from the distance transform) at each branch cluster, skeleton erased inside it
(§3.3, Fig 3.8) → outward end tangents from a Bezier fit (§3.4) → reconnection of ends across
each junction by the cross-angle matrix and the mutual-best rule of Eqn 3.5 (§3.5), gaps
filled by straight segments → a :class:`DrawingPlan` whose nodes are the junctions and the
free stroke ends, each listing the stroke ends that meet there.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from scipy import ndimage
from skimage.morphology import skeletonize

from planners.bezier import end_tangent
from planners.extract_corners import (
    CORNER_FEATURES,
    CornerSample,
    is_overhang,
    pen_drawn,
    pen_forward,
    split_two_stroke_corners,
)
from planners.pairing import (
    FEATURES,
    EndGeometry,
    PairingModel,
    greedy_pairs,
    load_model,
    pair_features,
)
from planners.reconnect import cross_angle_matrix, mutual_best_pairs
from planners.skeleton_graph import Edge, SkeletonGraph, build_graph
from planners.types import Drawing, DrawingPlan, Junction, Stroke
from robodraw_core.errors import InputError

CORNER_MODEL_FILE = "corner_model.json"
"""The shipped learned corners (``configs/``)."""


def load_corner_model(path: str | None = None) -> PairingModel:
    """The learned corners' scorer: the shipped :data:`CORNER_MODEL_FILE` or the one at
    ``path`` (read once, as the pairing's, by ``planners.pairing.load_model``)."""
    return load_model(path or None, CORNER_MODEL_FILE, CORNER_FEATURES,
                      "benchmarks/fit_corners.py")


@dataclass(frozen=True)
class ExtractConfig:
    """Settings of stroke extraction; lengths in px of the target image."""

    theta_thre_deg: float = field(default=45.0, metadata={"range": (0.0, 180.0)})
    """Reconnection threshold θ_thre on the cross angle. The thesis uses 10°; 45° was chosen
    on the *tune* split of the corpus (``planners.extract_corpus``; with the corner rules and
    the strict whole count, KanjiVG and Kai: 0.949 of strokes whole vs 0.840 at 10°;
    docs/thesis-errata.md §6)."""
    repeat_pairing: bool = True
    """Apply Eqn 3.5 again to ends left unpaired (junctions of more than four arms)."""
    min_speck_px: int = field(default=6, metadata={"range": (0, 10_000)})
    """Ink components smaller than max(this, speck_width_frac · w²) are noise (w = line width)."""
    speck_width_frac: float = field(default=0.25, metadata={"range": (0.0, 10.0)})
    max_hole_px: int = field(default=6, metadata={"range": (0, 10_000)})
    """Holes smaller than max(this, hole_width_frac · w²) are pin-holes and filled."""
    hole_width_frac: float = field(default=0.5, metadata={"range": (0.0, 10.0)})
    spur_factor: float = field(default=1.0, metadata={"range": (0.0, 10.0)})
    """Prune end branches shorter than spur_factor × the local line width."""
    spur_mic_factor: float = field(default=2.5, metadata={"range": (0.0, 10.0)})
    """Also prune an end branch whose ink (its tip plus the tip's own radius) reaches less than
    spur_mic_factor × the MIC radius of its branch point: the shoulder of a brush corner, a
    blob at a stroke's start, a short overshoot tick all end inside the widened ink around
    the branch (0 = off)."""
    corner_stub_factor: float = field(default=2.0, metadata={"range": (0.0, 10.0)})
    """A corner inside one stroke (an L, a brush's pressed shoulder): at a three-arm branch
    whose two longer arms do *not* continue each other (deflection ≥ θ_thre), a free end arm
    whose ink reaches less than corner_stub_factor × the local line width from the branch is
    an overshoot tick or a shoulder, not a third stroke: the corner becomes one stroke that
    runs out to the stub's tip and back (0 = off). Where the two longer arms continue each
    other the stub is the stem of a T and stays."""
    hook_deflection_deg: float = field(default=110.0, metadata={"range": (0.0, 180.0)})
    hook_stub_factor: float = field(default=3.5, metadata={"range": (0.0, 20.0)})
    """A hook (the pen folds back by ≥ hook_deflection_deg, e.g. the end of 亅): the thick
    wedge where the two arms' inks merge leaves a branch with a stub to the hook's tip; a
    stub reaching less than hook_stub_factor × the local line width is that tip, and the
    stroke runs out to it and back (0 = off)."""
    overhang_min_factor: float = field(default=0.55, metadata={"range": (0.0, 10.0)})
    overhang_deg: float = field(default=40.0, metadata={"range": (0.0, 90.0)})
    """An end arm at a three-arm branch whose ink runs overhang_min_factor line widths past
    the node (its skeleton length plus its tip's radius, less half the width of the stroke it
    continues) and continues one of the other arms within overhang_deg, while those two meet
    at a corner, is an overhang (a brush closing a box), not a tick: the branch stays a
    junction and the strokes through it keep their identity (``planners.extract_corners``;
    0 = off). Measured on the ink, not the skeleton, which stops short of an end by a width
    that varies with the rendering; 0.55 chosen on the tune split (junction precision 0.961
    → 0.968, Kai glyphs 0.897 → 0.929, recall unchanged). Re-checked on the enlarged tune
    split: 0.45 gains 0.0003 of strokes whole for 0.03 of Kai and KanjiVG precision, 0.7
    loses recall (0.950 → 0.943)."""
    overhang_turn_factor: float = field(default=0.5, metadata={"range": (0.0, 10.0)})
    overhang_turn_deg: float = field(default=20.0, metadata={"range": (0.0, 90.0)})
    overhang_turn_bulge: float = field(default=1.3, metadata={"range": (0.5, 10.0)})
    """At a corner one pen path could turn (a 横折's), an end arm is still an overhang, not
    the brush's shoulder, where it reaches overhang_turn_factor line widths, runs on within
    overhang_turn_deg of straight and its ink is no wider than overhang_turn_bulge × the
    arms' (a shoulder is a bulge of ink: 1.6–2.4 × on the tune Kai glyphs; 0 = off). Neutral on
    the tune split; it is what makes a box whose top and bottom both run past its right side
    four strokes."""
    overhang_blob_tip: float = field(default=0.85, metadata={"range": (0.0, 10.0)})
    """In a brush drawing (not of one line width, ``corner_run_spread``), an end arm whose
    skeleton stops where the ink is still this fraction of the continued line's half width
    from the edge is the fat middle of a blob (a hook's pressed corner, a stroke end's knob),
    not a line run on past a crossing, which a brush thins to its tip: no overhang (0 = off;
    ``planners.extract_corners``)."""
    corner_split_deg: float = field(default=60.0, metadata={"range": (0.0, 180.0)})
    """A chain bending by at least this much where no pen path of the order rules can turn
    (both arms drawn away from the corner, or both towards it) is two written strokes meeting
    at an L and is cut there (180 = off)."""
    corner_cross_factor: float = field(default=0.45, metadata={"range": (0.0, 10.0)})
    """A bend one pen path could turn is still two strokes, crossing at their ends, where the
    ink runs on past the corner along *both* arms by this many line widths (each stroke run a
    little past the other: a turn has at most one shoulder; 0 = off). 0.45 on the tune split
    (junction recall 0.9406 → 0.9425; 0.3 costs precision; on the enlarged tune split 0.6
    moves strokes whole by +0.001 and junction recall by −0.0005: kept)."""
    corner_run_factor: float = field(default=0.15, metadata={"range": (0.0, 10.0)})
    corner_run_bulge: float = field(default=1.5, metadata={"range": (0.5, 10.0)})
    corner_run_spread: float = field(default=0.25, metadata={"range": (0.0, 10.0)})
    """... or, in a drawing of one line width (the 10–90 % spread of its skeleton's distance to
    the edge under corner_run_spread × the median: a round pen's), where the ink runs on past
    the corner along *one* arm by corner_run_factor line widths, no wider than
    corner_run_bulge × the arms: one stroke's end run past the start of the next (阝's 横撇
    past its 弯钩, 子's 横撇 past its 竖钩). A pen's turn has a round outside; a brush presses
    ink into the corners of its turns (the tune Kai glyphs and line drawings, spread 0.3–1.0,
    where this would cost 0.013 of strokes whole; the KanjiVG ones ≤ 0.15; 0 = off). On the
    tune split KanjiVG 0.9471 → 0.9592 of strokes whole (0.9148 → 0.9202 pooled; 0.1–0.25
    alike, bulge 1.0–1.5 within 0.001)."""
    corner_window_factor: float = field(default=2.0, metadata={"range": (0.5, 10.0)})
    """The bend is measured between chords this many line widths long (clipped to 4–40 px)."""
    corner_fit_reach: float = field(default=2.0, metadata={"range": (1.0, 10.0)})
    """The arms' directions at a bend: lines fitted from half a window to this many windows
    beyond it."""
    corner_hook_factor: float = field(default=4.0, metadata={"range": (0.0, 20.0)})
    """A bend closer than this many line widths to a free end is a hook or an end's tick: kept."""
    corner_hook_ratio: float = field(default=0.7, metadata={"range": (0.0, 1.0)})
    """A bend whose free arm rises diagonally and is shorter than this fraction of the other
    arm is a hook (亅, 乚): kept."""
    corner_hook_rise_deg: float = field(default=6.0, metadata={"range": (0.0, 90.0)})
    """A bend no pen path of the order rules makes is still one stroke, a 竖钩's hook, where an
    arm leaves an upright one to the left rising by at least this much: a hook is the one
    stroke end written against the rules, while a 横 run into a box's bottom-right corner is
    level or falls to the left (0 = off). On the tune split 0.9112 → 0.9148 of strokes whole
    pooled (line drawings 0.8775 → 0.8845: the hanzi-writer hooks are long; 3–10° alike)."""
    corner_split_down_right: bool = True
    """Also cut a bend down a vertical and on to the right along a level line (a box's
    bottom-left corner written as two strokes; off: a 竖折, one stroke). The order rules allow
    both; the geometry of a line drawing cannot tell them apart."""
    corner_split_down_deg: float = field(default=15.0, metadata={"range": (0.0, 90.0)})
    """... where the arm coming down lies within this many degrees of straight down (a box's
    side is upright; a 撇 slanting into a 撇折, ム's bottom left, is not). 15° chosen on the
    tune split (0.932 → 0.939 of strokes whole pooled, lines 0.878 → 0.893; 45° is the old
    "more down than sideways"; below 12° wobbly KanjiVG verticals stop counting). On the
    enlarged tune split 25° costs 0.002–0.005 of strokes whole."""
    corner_split_down_in_deg: float = field(default=30.0, metadata={"range": (0.0, 90.0)})
    """... or within this many degrees where it slants down to the right, towards the level
    arm (a box's left side leaning in at its foot, as a hanzi-writer 口's does; a 撇 slants
    the other way). 30° chosen on the enlarged tune split (with the two below: 0.893 → 0.896
    whole pooled; 30–40° alike)."""
    corner_split_level_deg: float = field(default=38.0, metadata={"range": (0.0, 45.0)})
    """... and where the arm leaving to the right lies within this many degrees of level (the
    arm is fitted from just past the corner, where a drawn corner's rounding lifts it: 20° on
    a 因's bottom). 38° chosen on the enlarged tune split (15° before; with the rule below
    0.888 → 0.894 whole pooled, 38–45° alike); a steeper 提 (竖提) is no box's foot."""
    corner_split_closed: bool = True
    """... and, at a bend of a chain, only where both arms lead on to another corner or a
    junction: the box closes. The arms of 凵 or 山's 竖折 and 匚's foot run out to a free end
    and the 竖折 stays one stroke. On the enlarged tune split 0.881 → 0.888 whole pooled
    (line drawings 0.855 → 0.866, KanjiVG 0.964 → 0.968), where dropping the bottom-left cut
    altogether costs KanjiVG's boxes 0.08."""
    junction_split_factor: float = field(default=1.5, metadata={"range": (0.0, 20.0)})
    """A junction region whose branch points fall in groups further apart than this many line
    widths is reported as one junction per group (木's crossing and the 撇 and 捺 leaving the
    stem just below it), each stroke end at the group it heads for; reconnection still pairs
    the ends across the whole region (0 = one junction per region). 1.5 (the distance the
    ground truth merges junctions within) chosen on the tune split: junction recall 0.943 →
    0.956, precision 0.968 → 0.969, strokes unchanged."""
    mic_scale: float = field(default=1.2, metadata={"range": (0.5, 4.0)})
    """Erase skeleton inside discs of mic_scale × MIC radius at each branch pixel (§3.3)."""
    tangent_window_factor: float = field(default=3.5, metadata={"range": (0.5, 20.0)})
    """Bezier tangent window along the skeleton from a cut end: factor × line width,
    clipped to [tangent_window_min_px, tangent_window_max_px]."""
    tangent_window_min_px: float = field(default=20.0, metadata={"range": (2.0, 200.0)})
    tangent_window_max_px: float = field(default=40.0, metadata={"range": (2.0, 400.0)})
    tangent_skip_factor: float = field(default=0.0, metadata={"range": (0.0, 10.0)})
    """At a junction, start the tangent window this many line widths beyond the cut, where
    the skeleton is no longer pulled toward the other arms."""
    bezier_degree: int = field(default=2, metadata={"range": (1, 10)})
    bezier_pin_ends: bool = False
    """Pin the fitted Bezier to the end pixel (thesis style); off: least squares throughout."""
    centre_from_tangents: bool = True
    """Place a junction where its arms' tangent lines meet (least squares) rather than at the
    skeleton's branch pixels, which lie behind the tip of an acute junction."""
    join_unpaired_to_centre: bool = True
    """Extend a stroke end left unpaired at a junction straight to the junction centre."""
    smooth_window: int = field(default=5, metadata={"range": (1, 51)})
    """Moving-average window (points) that removes the pixel staircase; 1 = raw pixels."""
    tail_stub_factor: float = field(default=3.0, metadata={"range": (0.0, 20.0)})
    tail_stub_deg: float = field(default=135.0, metadata={"range": (0.0, 180.0)})
    """A junction arm shorter than tail_stub_factor × the line width that runs out to a free
    end and is left unpaired by Eqn 3.5 is the tail of a stroke that ends there (the pen's
    exit curl along the stroke it meets) or the kink it starts with, not a stroke of its own:
    it is joined to the unpaired end it deflects least from, below tail_stub_deg, where one
    pen path of the order rules runs along both (so a 点 beside a 撇's start stays its own
    stroke; 0 = off). Chosen on the tune split (lines: 0.862 → 0.878 of strokes whole with
    exit tails, 0.893 → 0.898 with entry kinks too; nothing else moved; on the enlarged tune
    split 2 costs 0.003 pooled, 4 trades Kai for line drawings at no net gain)."""
    pairing: Literal["rules", "learned"] = "rules"
    """How the ends at a junction are paired: ``rules`` (Eqn 3.5's mutual best angle below
    θ_thre, then the exit-tail rule: the thesis's way, the default) or ``learned``
    (``planners.pairing``: every candidate pair scored from the junction's geometry, the rule
    pairing among its inputs, by the model fitted on the tune split's characters; ``robodraw
    plan --pairing learned``). For characters: fitted on one half of the tune drawings and
    scored on the other, the learned pairing recovered 0.928 / 0.933 of strokes whole where
    the rules recovered 0.919 / 0.922 (junctions unchanged). It is not the default because
    it was fitted on characters only: on the bundled pavilion it joins the roof's two slopes
    over the ridge into one stroke, which the thesis's case study draws as two."""
    pairing_model: str = ""
    """The learned pairing's model file ('' = the shipped ``configs/pairing_model.json``)."""
    pairing_max_deg: float = field(default=90.0, metadata={"range": (0.0, 180.0)})
    """The learned pairing joins no two ends deflecting by this much or more: on the tune
    split 10 of 3872 true continuations turn further, and past the angles it was fitted on
    a network's guess is no evidence (it joined an arrow head's two barbs)."""
    corners: Literal["rules", "learned"] = "rules"
    """How a sharp bend of a chain is read, one written stroke turning or two meeting:
    ``rules`` (the order rules' pen paths, the ink run past the corner, the box rule:
    ``planners.extract_corners``, the default) or ``learned`` (a small network over the
    bend's geometry and those rules' verdicts, ``corner_model``, fitted on the tune split's
    characters by ``benchmarks/fit_corners.py``; ``robodraw plan --corners learned``)."""
    corner_model: str = ""
    """The learned corners' model file ('' = the shipped ``configs/corner_model.json``)."""
    corner_learned_deg: float = field(default=40.0, metadata={"range": (0.0, 180.0)})
    """The learned corners read every bend of at least this much (and of corner_split_deg,
    the rules' own): a 横 run on into the next stroke's start at 45° is as much two strokes
    as an L."""
    corner_learned_margin: float = field(default=0.3, metadata={"range": (0.0, 0.5)})
    """The learned corners overrule the rules only where the network is this sure (its
    probability this far from its threshold; 0 = always): on the tune split, by 5-fold
    cross-validation, 0.3 keeps 30 of the 44 right overrulings and drops 19 of the 33 wrong
    ones."""
    reconnect: bool = True
    """False: skip §3.3–3.5 (strokes = skeleton-graph edges between nodes: the naive
    baseline)."""


@dataclass
class _End:
    edge: int
    side: int  # 0 = at pixels[0] (node u), 1 = at pixels[-1] (node v)
    tangent: np.ndarray | None = None


def _line_width(dt: np.ndarray, skel: np.ndarray) -> float:
    v = dt[skel]
    if v.size == 0:
        return 1.0
    return float(max(1.0, 2.0 * np.median(v) - 1.0))


def denoise(ink: np.ndarray, config: ExtractConfig) -> np.ndarray:
    """Remove ink specks and fill pin-holes, both scaled by the line width."""
    ink = ink.astype(bool)
    dt = cv2.distanceTransform(ink.astype(np.uint8), cv2.DIST_L2, 3)
    width = float(max(1.0, 2.0 * np.percentile(dt[dt > 0], 98) - 1.0)) if ink.any() else 1.0
    speck = max(config.min_speck_px, config.speck_width_frac * width * width)
    hole = max(config.max_hole_px, config.hole_width_frac * width * width)
    eight = np.ones((3, 3), dtype=bool)
    lab, n = ndimage.label(ink, structure=eight)
    if n:
        sizes = np.bincount(lab.ravel())
        keep = sizes >= speck
        keep[0] = False
        ink = keep[lab]
    bg_lab, nb = ndimage.label(~ink)  # 4-connected background
    if nb:
        sizes = np.bincount(bg_lab.ravel())
        border = np.unique(np.concatenate([bg_lab[0], bg_lab[-1], bg_lab[:, 0], bg_lab[:, -1]]))
        small = sizes < hole
        small[0] = False
        small[border] = False
        ink = ink | small[bg_lab]
    return ink


def _ink_reach(e: Edge, nid: int, centre_rc: np.ndarray, dt: np.ndarray) -> float:
    """How far an end arm's ink reaches from its node: to the skeleton tip, plus the tip's
    own radius (the cap beyond the skeleton)."""
    tip = e.pixels[-1] if e.u == nid else e.pixels[0]
    return float(np.linalg.norm(tip - centre_rc)) + float(dt[tip[0], tip[1]])


def _prune_spurs(g: SkeletonGraph, dt: np.ndarray, config: ExtractConfig,
                 brush: bool = False) -> dict[int, np.ndarray]:
    """Drop end branches shorter than the local line width; a node of degree 2 is no junction.

    Returns, per node left with two arms that fold back (a hook, ``hook_deflection_deg``)
    after exactly one spur was cut there, the spur's pixels from the node outward: it ran to
    the hook's tip, and the stroke must still reach it (``_dissolve_degree_two``).
    """
    cut: dict[int, list[np.ndarray]] = {}
    for _ in range(3):
        changed = False
        for node in g.nodes:
            if node.kind != "branch" or g.degree(node.id) < 3:
                continue
            inc = g.incident(node.id)
            spurs = []
            others = []
            for e in inc:
                other = e.v if e.u == node.id else e.u
                if e.u != e.v and g.nodes[other].kind == "end":
                    spurs.append(e)
                else:
                    others.append(e)
            if not spurs:
                continue
            # the local line width: along the arms that are not candidate spurs (or all arms)
            ref = others or inc
            vals = np.concatenate([dt[e.pixels[:, 0], e.pixels[:, 1]] for e in ref])
            local_w = max(1.0, 2.0 * float(np.median(vals)) - 1.0)
            r_b = float(dt[node.pixels[:, 0], node.pixels[:, 1]].max())
            b_xy = node.pixels.mean(axis=0)
            spurs = [e for e in spurs if (e.length < config.spur_factor * local_w
                     or _ink_reach(e, node.id, b_xy, dt) < config.spur_mic_factor * r_b)
                     and not (len(inc) == 3 and is_overhang(
                         e, [x for x in inc if x is not e], node.id, local_w, config, dt,
                         brush))]
            spurs.sort(key=lambda e: e.length)
            deg = g.degree(node.id)
            for e in spurs:
                if deg <= 2:
                    break
                e.alive = False
                cut.setdefault(node.id, []).append(e.pixels if e.u == node.id else e.pixels[::-1])
                deg -= 1
                changed = True
        if not changed:
            break
    out: dict[int, np.ndarray] = {}
    cos_hook = np.cos(np.radians(config.hook_deflection_deg))
    for nid, px in cut.items():
        inc = g.incident(nid)
        if len(px) != 1 or len(inc) != 2 or any(e.u == e.v for e in inc):
            continue
        w = max(1.0, 2.0 * float(dt[px[0][0][0], px[0][0][1]]))
        da, db = (_arm_direction(e, nid, min(e.length, 3 * w)) for e in inc)
        if -float(da @ db) <= cos_hook:  # a hook: the pen folds back, the spur ran to its tip
            out[nid] = px[0]
    return out


def _arm_direction(e: Edge, nid: int, reach: float) -> np.ndarray:
    """Unit direction (row, col) from node ``nid`` to the arm's point ``reach`` px along it."""
    pix = e.pixels if e.u == nid else e.pixels[::-1]
    pix = pix.astype(np.float64)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pix, axis=0), axis=1))])
    k = min(len(pix) - 1, int(np.searchsorted(s, reach)))
    d = pix[k] - pix[0]
    n = float(np.linalg.norm(d))
    return d / n if n > 0 else d


def _prune_corner_stubs(g: SkeletonGraph, dt: np.ndarray, config: ExtractConfig,
                        brush: bool = False) -> dict[int, np.ndarray]:
    """Cut the tick, shoulder or hook-tip stub at corners inside one stroke.

    Returns, per node whose stub was cut, the stub's pixels from the node outward: the merged
    stroke runs out along them and back (``_dissolve_degree_two``).
    """
    out: dict[int, np.ndarray] = {}
    if config.corner_stub_factor <= 0 and config.hook_stub_factor <= 0:
        return out
    cos_thre = np.cos(np.radians(config.theta_thre_deg))
    cos_hook = np.cos(np.radians(config.hook_deflection_deg))
    for node in g.nodes:
        if node.kind != "branch":
            continue
        inc = g.incident(node.id)
        if len(inc) != 3 or any(e.u == e.v for e in inc):
            continue
        vals = np.concatenate([dt[e.pixels[:, 0], e.pixels[:, 1]] for e in inc])
        local_w = max(1.0, 2.0 * float(np.median(vals)) - 1.0)
        centre = node.pixels.mean(axis=0)

        # an arm to another branch is never a stub
        r = [_ink_reach(e, node.id, centre, dt)
             if g.nodes[e.v if e.u == node.id else e.u].kind == "end" else np.inf for e in inc]
        k = int(np.argmin(r))
        if not np.isfinite(r[k]):
            continue
        a, b = (inc[i] for i in range(3) if i != k)
        if min(a.length, b.length) < r[k]:
            continue  # the stub is not the shortest arm by length
        ra, rb = min(a.length, 3 * local_w), min(b.length, 3 * local_w)
        da, db = _arm_direction(a, node.id, ra), _arm_direction(b, node.id, rb)
        # deflection of a pen going in along a and out along b: arccos(-da·db)
        cos_defl = -float(da @ db)
        if cos_defl >= cos_thre:
            continue  # a and b continue each other: the stub is the stem of a T
        limit = config.hook_stub_factor if cos_defl <= cos_hook else config.corner_stub_factor
        if r[k] >= limit * local_w:
            continue
        stub = inc[k]
        if is_overhang(stub, [a, b], node.id, local_w, config, dt, brush):
            continue  # a box's corner closed past the other stroke: a junction
        stub.alive = False
        out[node.id] = stub.pixels if stub.u == node.id else stub.pixels[::-1]
    return out


def _dissolve_degree_two(g: SkeletonGraph, stubs: dict[int, np.ndarray] | None = None) -> None:
    """Merge the two chains at a branch node left with degree 2 (an L corner is one stroke);
    where a corner's stub was cut (``stubs``), the merged chain runs out along it and back."""
    for node in g.nodes:
        if node.kind != "branch":
            continue
        inc = g.incident(node.id)
        if len({e.id for e in inc}) == 1 and inc[0].u == inc[0].v:
            e = inc[0]  # a loop hanging on a node of nothing else: a closed loop
            e.loop = True
            if len(inc) == 2:  # listed at both its ends: no junction, a loop's seam
                node.kind = "loop"
            continue
        if len(inc) != 2 or any(e.u == e.v for e in inc):
            if len(inc) == 1:
                node.kind = "end"
            continue
        a, b = inc
        pa = a.pixels if a.v == node.id else a.pixels[::-1]
        ua = a.u if a.v == node.id else a.v
        pb = b.pixels if b.u == node.id else b.pixels[::-1]
        vb = b.v if b.u == node.id else b.u
        a.alive = b.alive = False
        eid = len(g.edges)
        loop = ua == vb and ua == node.id
        mid = [pa]
        if stubs and node.id in stubs:
            st = stubs[node.id]
            mid += [st[1:], st[::-1][1:]]
        new = Edge(eid, ua, vb, np.vstack([*mid, pb[1:]]), loop=loop)
        g.edges.append(new)
        g.nodes[ua].edges.append(eid)
        if vb != ua:
            g.nodes[vb].edges.append(eid)
        else:
            g.nodes[ua].edges.append(eid)
        node.kind = "merged"
        # the merged chain passes through the (former) node: a closed loop if ua == vb
        if ua == vb:
            new.loop = g.degree(ua) == 2


class _UnionFind:
    def __init__(self, n: int) -> None:
        self.p = list(range(n))

    def find(self, a: int) -> int:
        while self.p[a] != a:
            self.p[a] = self.p[self.p[a]]
            a = self.p[a]
        return a

    def union(self, a: int, b: int) -> None:
        self.p[self.find(a)] = self.find(b)


def _inside(pix_rc: np.ndarray, centres_rc: np.ndarray, radii: np.ndarray) -> np.ndarray:
    d2 = ((pix_rc[:, None, :] - centres_rc[None, :, :]) ** 2).sum(axis=2)
    return (d2 < (radii[None, :] ** 2)).any(axis=1)


def _smooth(points: np.ndarray, window: int, closed: bool) -> np.ndarray:
    if window <= 1 or len(points) < 3:
        return points
    k = window // 2
    if closed:
        core = points[:-1]
        ext = np.vstack([core[-k:], core, core[:k]]) if len(core) > k else core
        if len(core) <= k:
            return points
        ker = np.ones(2 * k + 1) / (2 * k + 1)
        out = np.stack([np.convolve(ext[:, i], ker, mode="valid") for i in range(2)], axis=1)
        return np.vstack([out, out[:1]])
    n = len(points)
    out = points.copy()
    c = np.vstack([np.zeros((1, 2)), np.cumsum(points, axis=0)])
    idx = np.arange(n)
    half = np.minimum(np.minimum(idx, n - 1 - idx), k)  # shrink the window near the ends
    out = (c[idx + half + 1] - c[idx - half]) / (2 * half + 1)[:, None]
    return out


def _segment(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Points from a (excluded) to b (included) every ≤ 1 px."""
    d = float(np.linalg.norm(b - a))
    n = max(1, int(np.ceil(d)))
    t = np.linspace(0.0, 1.0, n + 1)[1:, None]
    return a[None, :] * (1 - t) + b[None, :] * t


@dataclass
class _Chains:
    """Skeleton edges cut back where they enter a junction region, and what lies at their ends."""

    points: dict[int, np.ndarray] = field(default_factory=dict)
    """Edge id → (m, 2) xy points left after cutting."""
    roots: dict[int, tuple[int | None, int | None]] = field(default_factory=dict)
    """Edge id → the junction region (its root node id) at side 0 and side 1, or None."""
    ends_at: dict[int, list[_End]] = field(default_factory=dict)
    """Junction root → the cut chain ends inside its region."""

    def end_xy(self, eid: int, side: int) -> np.ndarray:
        p = self.points[eid]
        return p[0] if side == 0 else p[-1]


@dataclass
class _Walk:
    """Chains joined end to end by the links: one stroke before smoothing and node assignment."""

    points: np.ndarray
    first: tuple[int, int] | None
    last: tuple[int, int] | None
    closed: bool
    through: list[int]
    """Junction roots the walk passes through (linked across) rather than ends at."""
    dot: bool = False


_Link = dict[tuple[int, int], tuple[int, int]]
"""Chain end (edge id, side) → the chain end it continues into."""


def _ink_and_distance(drawing: Drawing, cfg: ExtractConfig) -> tuple[np.ndarray, np.ndarray]:
    """Denoised ink and its distance transform; an error where no ink would be left."""
    ink = np.asarray(drawing.ink, dtype=bool)
    if not ink.any():
        raise InputError(f"{drawing.source or 'drawing'}: no ink to extract")
    ink = denoise(ink, cfg)
    if not ink.any():
        raise InputError(f"{drawing.source or 'drawing'}: only specks of ink "
                         "(all removed as noise)")
    dt = cv2.distanceTransform(np.pad(ink, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    return ink, dt


def _pruned_graph(skel: np.ndarray, dt: np.ndarray, cfg: ExtractConfig,
                  width: float, ink: np.ndarray,
                  corner_log: list[CornerSample] | None = None) -> SkeletonGraph:
    """The skeleton graph without spurs and corner stubs, degree-2 nodes merged away, and
    chains cut where two written strokes meet at an L (``planners.extract_corners``)."""
    g = build_graph(skel)
    # a brush's lines widen and thin (the overhang's blob test applies to them only)
    brush = cfg.corner_run_spread > 0 and not pen_drawn(g, dt, cfg.corner_run_spread)
    _dissolve_degree_two(g, _prune_spurs(g, dt, cfg, brush))
    # after the first merge: a stub that hung off a branch point a few pixels away (two branch
    # points closer than a line width) now hangs off the junction it belongs to
    _dissolve_degree_two(g, _prune_corner_stubs(g, dt, cfg, brush))
    if cfg.reconnect:
        model = load_corner_model(cfg.corner_model) if cfg.corners == "learned" else None
        split_two_stroke_corners(g, ink, dt, width, cfg, model, corner_log)
    return g


def _junction_regions(g: SkeletonGraph, dt: np.ndarray, cfg: ExtractConfig,
                      ) -> tuple[dict[int, int], dict[int, tuple[np.ndarray, np.ndarray]]]:
    """Union of the MICs at each junction's branch pixels (§3.3), merged where they swallow an
    edge between two junctions: one region per group of branch nodes that are one junction.

    Returns each junction node's region root, and per root the discs' centres (row, col) and
    radii.
    """
    junction_nodes = [n for n in g.nodes if n.kind == "branch" and g.degree(n.id) >= 3] \
        if cfg.reconnect else []
    uf = _UnionFind(len(g.nodes))
    discs: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for n in junction_nodes:
        r = dt[n.pixels[:, 0], n.pixels[:, 1]].astype(np.float64) * cfg.mic_scale
        discs[n.id] = (n.pixels.astype(np.float64), r)
    is_junction = {n.id for n in junction_nodes}
    for e in g.alive_edges():
        if e.u in is_junction and e.v in is_junction and e.u != e.v:
            c = np.vstack([discs[e.u][0], discs[e.v][0]])
            r = np.concatenate([discs[e.u][1], discs[e.v][1]])
            if _inside(e.pixels.astype(np.float64), c, r).all():
                uf.union(e.u, e.v)
    groups: dict[int, list[int]] = {}
    for nid in is_junction:
        groups.setdefault(uf.find(nid), []).append(nid)
    gdisc = {root: (np.vstack([discs[m][0] for m in ms]), np.concatenate([discs[m][1] for m in ms]))
             for root, ms in groups.items()}
    root_of = {nid: uf.find(nid) for nid in is_junction}
    return root_of, gdisc


def _cut_chains(g: SkeletonGraph, root_of: dict[int, int],
                gdisc: dict[int, tuple[np.ndarray, np.ndarray]]) -> _Chains:
    """Cut each edge where it enters a junction region; collect the cut ends per junction."""
    chains = _Chains(ends_at={root: [] for root in gdisc})
    for e in g.alive_edges():
        pix = e.pixels.astype(np.float64)
        ru, rv = root_of.get(e.u), root_of.get(e.v)
        keep = np.ones(len(pix), dtype=bool)
        if ru is not None:
            keep &= ~_cut_mask(pix, gdisc[ru], from_start=True)
        if rv is not None:
            keep &= ~_cut_mask(pix, gdisc[rv], from_start=False)
        if not keep.any():
            continue  # wholly inside a junction region
        kept = pix[keep]
        chains.points[e.id] = kept[:, ::-1].copy()  # xy
        chains.roots[e.id] = (ru, rv)
        if ru is not None:
            chains.ends_at[ru].append(_End(e.id, 0))
        if rv is not None:
            chains.ends_at[rv].append(_End(e.id, 1))
    return chains


def _region_centres(gdisc: dict[int, tuple[np.ndarray, np.ndarray]], mic_scale: float,
                    ) -> tuple[dict[int, np.ndarray], dict[int, float]]:
    """Per junction region its centre (xy, the discs' mean) and the radius that covers them."""
    centre: dict[int, np.ndarray] = {}
    radius: dict[int, float] = {}
    for root in gdisc:
        c_rc, r = gdisc[root]
        c = c_rc[:, ::-1].mean(axis=0)
        centre[root] = c
        radius[root] = float((np.linalg.norm(c_rc[:, ::-1] - c, axis=1) + r / mic_scale).max())
    return centre, radius


def _end_tangents(chains: _Chains, centre: dict[int, np.ndarray], width_all: float,
                  cfg: ExtractConfig) -> dict[tuple[int, int], np.ndarray | None]:
    """Outward Bezier tangent (§3.4) at every chain end, fitted over a window of skeleton.

    At a junction the window may start beyond the cut (``tangent_skip_factor``), where the
    skeleton is no longer pulled toward the other arms.
    """
    win = float(np.clip(cfg.tangent_window_factor * width_all, cfg.tangent_window_min_px,
                        cfg.tangent_window_max_px))
    tangents: dict[tuple[int, int], np.ndarray | None] = {}
    for eid, pts in chains.points.items():
        s_all = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        for side in (0, 1):
            seq = pts if side == 0 else pts[::-1]
            s = s_all if side == 0 else s_all[-1] - s_all[::-1]
            root = chains.roots[eid][side]
            skip = cfg.tangent_skip_factor * width_all if root is not None else 0.0
            if s[-1] < skip + win:
                skip = max(0.0, s[-1] - win)
            i0 = int(np.searchsorted(s, skip, side="left"))
            m = int(np.searchsorted(s, skip + win, side="right"))
            window = seq[i0:max(m, i0 + 2)]
            if root is not None and s[-1] < 0.5 * win:
                # a stub too short for a fit: it points away from the junction centre
                window = np.vstack([centre[root][None], seq])
            tangents[(eid, side)] = end_tangent(window, cfg.bezier_degree, cfg.bezier_pin_ends)
    return tangents


def _centres_from_tangents(chains: _Chains,
                           tangents: dict[tuple[int, int], np.ndarray | None],
                           centre: dict[int, np.ndarray], radius: dict[int, float]) -> None:
    """Move each junction centre to where its arms' tangent lines meet (least squares).

    The skeleton's branch point sits inside the ink blob, well behind the tip of an acute
    junction.
    """
    for root, ends in chains.ends_at.items():
        _refine_centre(root, ends, chains.points, tangents, centre, radius)


def _pen_turns(t_stroke: np.ndarray, t_stub: np.ndarray) -> bool:
    """Whether one pen path of the order rules runs along the stroke's end (tangent
    ``t_stroke``) and the stub (``t_stub``; xy, a chain end's tangent points out of the chain,
    into the junction): arriving along the stroke and on into its exit tail (which may leave
    any way: a hook turns left), or down the stub into the stroke (an entry kink) and away
    along the stroke."""
    exit_tail = pen_forward(t_stroke[::-1])
    entry_kink = pen_forward(t_stub[::-1]) and pen_forward(-t_stroke[::-1])
    return exit_tail or entry_kink


def _link_tails(usable: list[_End], ang: np.ndarray, chains: _Chains, g: SkeletonGraph,
                link: _Link, width: float, cfg: ExtractConfig,
                tangents: dict[tuple[int, int], np.ndarray | None]) -> None:
    """Join each short free-end arm left unpaired at a junction (a stroke's exit tail) to the
    unpaired end it deflects least from (``tail_stub_factor``)."""
    def free_len(x: _End) -> float:
        e = g.edges[x.edge]
        far = e.v if x.side == 0 else e.u
        if chains.roots[x.edge][1 - x.side] is not None or g.nodes[far].kind != "end":
            return np.inf
        p = chains.points[x.edge]
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())

    open_ = [i for i, x in enumerate(usable) if (x.edge, x.side) not in link]
    if len(open_) < 2:
        return
    lens = {i: free_len(usable[i]) for i in open_}
    stubs = sorted((i for i in open_ if lens[i] < cfg.tail_stub_factor * width),
                   key=lambda i: lens[i])
    for i in stubs:
        a = usable[i]
        if (a.edge, a.side) in link:
            continue
        cand = [j for j in open_ if j != i and j not in stubs
                and (usable[j].edge, usable[j].side) not in link
                and usable[j].edge != a.edge]
        if not cand:
            continue
        j = min(cand, key=lambda k: ang[i, k])
        if ang[i, j] >= cfg.tail_stub_deg:
            continue
        b = usable[j]
        if not _pen_turns(tangents[(b.edge, b.side)], tangents[(a.edge, a.side)]):
            continue  # no pen path arrives along the stroke and leaves along the stub
        link[(a.edge, a.side)] = (b.edge, b.side)
        link[(b.edge, b.side)] = (a.edge, a.side)


def end_geometry(chains: _Chains, g: SkeletonGraph, x: _End, tangent: np.ndarray,
                 dt: np.ndarray, width: float) -> EndGeometry:
    """What the learned pairing reads of a cut chain end (``planners.pairing``)."""
    pts = chains.points[x.edge]
    seq = pts if x.side == 0 else pts[::-1]
    steps = np.linalg.norm(np.diff(seq, axis=0), axis=1)
    length = float(steps.sum())
    e = g.edges[x.edge]
    far = e.v if x.side == 0 else e.u
    free = chains.roots[x.edge][1 - x.side] is None and g.nodes[far].kind == "end"
    s = np.concatenate([[0.0], np.cumsum(steps)])
    near = seq[(s >= 0.5 * width) & (s <= 3.0 * width)]
    if len(near) == 0:
        near = seq
    rc = np.clip(np.round(near[:, ::-1]).astype(int), 0, np.array(dt.shape) - 1)
    w_end = 2.0 * float(np.median(dt[rc[:, 0], rc[:, 1]])) - 1.0
    t = np.asarray(tangent, float)
    back = seq[min(len(seq) - 1, int(np.searchsorted(s, 6.0 * width)))]
    chord = seq[0] - back
    nc = float(np.linalg.norm(chord))
    bend = float(np.arctan2(chord[0] * t[1] - chord[1] * t[0], chord @ t)) if nc > 1e-9 else 0.0
    return EndGeometry(t, seq[0].copy(), length / width, free, max(w_end, 0.5) / width, bend)


def _candidates(usable: list[_End], ang: np.ndarray, chains: _Chains, g: SkeletonGraph,
                tangents: dict[tuple[int, int], np.ndarray | None], dt: np.ndarray,
                width: float, rule: list[tuple[int, int]], max_deg: float,
                ) -> tuple[list[tuple[int, int]], np.ndarray]:
    """One junction's candidate pairs (ends of two chains deflecting by less than
    ``max_deg``) and their features (``planners.pairing``)."""
    cand = [(i, j) for i in range(len(usable)) for j in range(i + 1, len(usable))
            if usable[i].edge != usable[j].edge and ang[i, j] < max_deg]
    if not cand:
        return [], np.zeros((0, len(FEATURES)))
    geo = [end_geometry(chains, g, x, tangents[(x.edge, x.side)], dt, width) for x in usable]
    rs = set(rule)
    return cand, np.stack([pair_features(geo, ang, i, j, rs) for i, j in cand])


def _learned_pairs(usable: list[_End], ang: np.ndarray, chains: _Chains, g: SkeletonGraph,
                   tangents: dict[tuple[int, int], np.ndarray | None], dt: np.ndarray,
                   width: float, rule: list[tuple[int, int]], model: PairingModel,
                   max_deg: float = 180.0) -> list[tuple[int, int]]:
    """The pairs the learned scorer takes at one junction (``planners.pairing``)."""
    cand, feats = _candidates(usable, ang, chains, g, tangents, dt, width, rule, max_deg)
    if not cand:
        return []
    return greedy_pairs(model.prob(feats), cand, model.threshold)


def _junction_ends(chains: _Chains, tangents: dict[tuple[int, int], np.ndarray | None],
                   ) -> Iterator[tuple[list[_End], np.ndarray]]:
    """Per junction with two or more ends that have a tangent: those ends and their
    cross-angle matrix (Eqn 3.3–3.4)."""
    for ends in chains.ends_at.values():
        usable = [x for x in ends if tangents.get((x.edge, x.side)) is not None]
        if len(usable) < 2:
            continue
        tan = np.stack([tangents[(x.edge, x.side)] for x in usable])
        yield usable, cross_angle_matrix(tan)


def _rule_pairs(usable: list[_End], ang: np.ndarray, chains: _Chains, g: SkeletonGraph,
                cfg: ExtractConfig, width_all: float,
                tangents: dict[tuple[int, int], np.ndarray | None]) -> list[tuple[int, int]]:
    """Eqn 3.5's pairs at one junction, then the exit tails' (``_link_tails``)."""
    link: _Link = {}
    pairs = mutual_best_pairs(ang, cfg.theta_thre_deg, repeat=cfg.repeat_pairing)
    for i, j in pairs:
        a, b = usable[i], usable[j]
        link[(a.edge, a.side)] = (b.edge, b.side)
        link[(b.edge, b.side)] = (a.edge, a.side)
    if cfg.tail_stub_factor > 0:
        _link_tails(usable, ang, chains, g, link, width_all, cfg, tangents)
    index = {(x.edge, x.side): k for k, x in enumerate(usable)}
    return sorted({tuple(sorted((index[a], index[b]))) for a, b in link.items()})


def _link_ends(chains: _Chains, tangents: dict[tuple[int, int], np.ndarray | None],
               g: SkeletonGraph, cfg: ExtractConfig, width_all: float = 1.0,
               dt: np.ndarray | None = None) -> _Link:
    """Reconnection across each junction (Eqn 3.3–3.5, or the learned pairing where
    ``cfg.pairing`` says so; it needs ``dt``), and closed loops linked to themselves."""
    link: _Link = {}
    model = None
    if cfg.pairing == "learned":
        if dt is None:
            raise ValueError("the learned pairing needs the distance transform")
        model = load_model(cfg.pairing_model or None)
    for usable, ang in _junction_ends(chains, tangents):
        pairs = _rule_pairs(usable, ang, chains, g, cfg, width_all, tangents)
        if model is not None:
            pairs = _learned_pairs(usable, ang, chains, g, tangents, dt, width_all, pairs, model,
                                   cfg.pairing_max_deg)
        for i, j in pairs:
            a, b = usable[i], usable[j]
            link[(a.edge, a.side)] = (b.edge, b.side)
            link[(b.edge, b.side)] = (a.edge, a.side)

    # a chain that starts and ends on the same non-junction node is a closed loop
    for eid, (ru, rv) in chains.roots.items():
        e = g.edges[eid]
        if e.u == e.v and ru is None and rv is None:
            link[(eid, 0)] = (eid, 1)
            link[(eid, 1)] = (eid, 0)
    return link


def _walk(chains: _Chains, link: _Link, used: set[int], eid: int, side: int) -> _Walk:
    """Follow chains from end (eid, side) onward until a non-linked end, gaps filled straight."""
    pieces: list[np.ndarray] = []
    through: list[int] = []
    first = (eid, side)
    cur = (eid, side)
    closed = False
    while True:
        e, s = cur
        used.add(e)
        pts = chains.points[e] if s == 0 else chains.points[e][::-1]
        if pieces:
            pieces.append(_segment(pieces[-1][-1], pts[0]))
        pieces.append(pts)
        out = (e, 1 - s)
        nxt = link.get(out)
        if nxt is None:
            last = out
            break
        root = chains.roots[e][1 - s]
        if root is not None:
            through.append(root)
        if nxt == first:
            pieces.append(_segment(pieces[-1][-1], pieces[0][0]))
            closed = True
            last = out
            break
        if nxt[0] in used:
            last = out
            break
        cur = nxt
    return _Walk(np.vstack(pieces), first, last, closed, through)


def _assemble_walks(chains: _Chains, link: _Link, g: SkeletonGraph) -> list[_Walk]:
    """Every chain on exactly one walk: from the unlinked ends top-left first, then around the
    closed cycles of links that remain; each isolated dot is a one-point walk."""
    used: set[int] = set()
    walks: list[_Walk] = []

    def terminal_order(es: tuple[int, int]) -> tuple[float, float]:
        p = chains.end_xy(*es)
        return (float(p[1]), float(p[0]))

    starts = [(eid, side) for eid in chains.points for side in (0, 1) if (eid, side) not in link]
    starts.sort(key=terminal_order)
    for eid, side in starts:
        if eid in used:
            continue
        walks.append(_walk(chains, link, used, eid, side))
    for eid in sorted(chains.points):  # what remains lies on closed cycles of links or loops
        if eid in used:
            continue
        walks.append(_walk(chains, link, used, eid, 0))
    for n in g.nodes:  # isolated dots: a one-point stroke
        if n.kind == "dot":
            xy = n.pixels[:, ::-1].astype(np.float64)
            walks.append(_Walk(xy, None, None, False, [], dot=True))
    return walks


def _walk_stroke(sid: int, w: _Walk, chains: _Chains,
                 tangents: dict[tuple[int, int], np.ndarray | None],
                 centre: dict[int, np.ndarray], dt: np.ndarray, width_all: float,
                 cfg: ExtractConfig, end_key: dict[tuple[int, int], int] | None = None,
                 ) -> tuple[Stroke, int | None, int | None]:
    """Stroke ``sid`` along a walk, and the junction roots at its start and end (or None).

    An end left unpaired at a junction is extended to the centre; the points are smoothed; the
    width is the stroke's own, from the distance transform along it.
    """
    end_key = end_key or {}
    pts = w.points
    closed = w.closed
    bare = closed or w.dot
    t_start = None if bare else tangents.get(w.first)
    t_end = None if bare else tangents.get(w.last)
    start_root = None if bare else end_key.get(w.first, chains.roots[w.first[0]][w.first[1]])
    end_root = None if bare else end_key.get(w.last, chains.roots[w.last[0]][w.last[1]])
    if cfg.join_unpaired_to_centre and not closed:
        if start_root is not None and np.linalg.norm(pts[0] - centre[start_root]) > 0.5:
            pts = np.vstack([_segment(pts[0], centre[start_root])[::-1], pts])
        if end_root is not None and np.linalg.norm(pts[-1] - centre[end_root]) > 0.5:
            pts = np.vstack([pts, _segment(pts[-1], centre[end_root])])
    pts = _smooth(pts, cfg.smooth_window, closed)
    sk = np.clip(np.round(pts[:, ::-1]).astype(int), 0, np.array(dt.shape) - 1)
    dvals = dt[sk[:, 0], sk[:, 1]]
    width = float(max(1.0, 2.0 * np.median(dvals[dvals > 0]) - 1.0)) if (dvals > 0).any() \
        else width_all
    st = Stroke(id=sid, points=pts, closed=closed, width_px=width,
                start_tangent=t_start, end_tangent=t_end)
    return st, start_root, end_root


def _junctions(centre: dict[int, np.ndarray], radius: dict[int, float],
               ) -> tuple[list[Junction], dict[int, int]]:
    """One junction node per region, numbered top-to-bottom, left-to-right; and root → id."""
    jid_of_root = {root: k for k, root in
                   enumerate(sorted(centre, key=lambda r: (centre[r][1], centre[r][0])))}
    junctions = [Junction(k, centre[root], radius[root], "junction", [])
                 for root, k in sorted(jid_of_root.items(), key=lambda t: t[1])]
    return junctions, jid_of_root


def _add_free_ends(strokes: list[Stroke], junctions: list[Junction], dt: np.ndarray) -> None:
    """A ``free_end`` node at every open stroke end that is not at a junction (node id -1)."""
    nid = len(junctions)
    for st in strokes:
        if st.closed:
            continue
        for which in ("start", "end"):
            if (st.start_node if which == "start" else st.end_node) != -1:
                continue
            p = st.start if which == "start" else st.end
            rc = np.clip(np.round(p[::-1]).astype(int), 0, np.array(dt.shape) - 1)
            r = float(max(0.5, dt[rc[0], rc[1]] - 0.5))
            junctions.append(Junction(nid, p, r, "free_end", [(st.id, which)]))
            if which == "start":
                st.start_node = nid
            else:
                st.end_node = nid
            nid += 1


def _split_regions(g: SkeletonGraph, root_of: dict[int, int], chains: _Chains,
                   tangents: dict[tuple[int, int], np.ndarray | None],
                   centre: dict[int, np.ndarray], radius: dict[int, float], dt: np.ndarray,
                   width: float, cfg: ExtractConfig) -> tuple[dict[tuple[int, int], int],
                                                               dict[int, int]]:
    """Junction regions whose branch points form groups further apart than
    ``junction_split_factor`` line widths become one junction per group: new keys in
    ``centre`` / ``radius`` (the group nearest the region's centre keeps it), each chain end
    at the one it heads for (``_aimed_at``). Returns each chain end's junction key where it is
    not its region's root, and each split root's main key (for the strokes that pass
    through)."""
    end_key: dict[tuple[int, int], int] = {}
    main: dict[int, int] = {}
    if cfg.junction_split_factor <= 0:
        return end_key, main
    members: dict[int, list[int]] = {}
    for nid, root in root_of.items():
        members.setdefault(root, []).append(nid)
    gap = cfg.junction_split_factor * width
    next_key = len(g.nodes)
    for root, nids in members.items():
        if len(nids) < 2 or root not in centre:
            continue
        xy = np.array([g.nodes[n].pixels.mean(axis=0)[::-1] for n in nids])
        group = list(range(len(nids)))  # single linkage: merge groups closer than the gap
        d = np.linalg.norm(xy[:, None] - xy[None], axis=2)
        for a in range(len(nids)):
            for b in range(a + 1, len(nids)):
                if d[a, b] < gap and group[a] != group[b]:
                    old_g, new_g = group[b], group[a]
                    group = [new_g if x == old_g else x for x in group]
        labels = sorted(set(group))
        if len(labels) < 2:
            continue
        c0, r0 = centre.pop(root), radius.pop(root)
        pos = [xy[[i for i, x in enumerate(group) if x == lab]].mean(axis=0) for lab in labels]
        k_main = int(np.argmin([np.linalg.norm(p - c0) for p in pos]))
        keys = []
        for k, (lab, p) in enumerate(zip(labels, pos)):
            key = next_key
            next_key += 1
            keys.append(key)
            if k == k_main:
                centre[key], radius[key] = c0, r0
            else:
                pix = np.vstack([g.nodes[nids[i]].pixels for i, x in enumerate(group) if x == lab])
                centre[key] = p
                radius[key] = float(dt[pix[:, 0], pix[:, 1]].max())
        main[root] = keys[k_main]
        for x in chains.ends_at.get(root, []):
            end_key[(x.edge, x.side)] = keys[_aimed_at(chains.end_xy(x.edge, x.side),
                                                       tangents.get((x.edge, x.side)),
                                                       [centre[kk] for kk in keys], width)]
    return end_key, main


def _aimed_at(q: np.ndarray, t: np.ndarray | None, cands: list[np.ndarray],
              width: float) -> int:
    """The candidate junction a chain end at ``q`` heads for: nearest to the line on along its
    tangent ``t`` (into the junction), among those not behind it; the nearest without one."""
    if t is None:
        return int(np.argmin([np.linalg.norm(q - c) for c in cands]))
    score = []
    for c in cands:
        v = c - q
        along = float(v @ t)
        score.append(np.inf if along < -0.5 * width else float(np.linalg.norm(v - along * t)))
    if not np.isfinite(min(score)):
        return int(np.argmin([np.linalg.norm(q - c) for c in cands]))
    return int(np.argmin(score))


def _strokes_and_nodes(walks: list[_Walk], chains: _Chains,
                       tangents: dict[tuple[int, int], np.ndarray | None],
                       centre: dict[int, np.ndarray], radius: dict[int, float],
                       dt: np.ndarray, width_all: float, cfg: ExtractConfig,
                       end_key: dict[tuple[int, int], int] | None = None,
                       main: dict[int, int] | None = None,
                       ) -> tuple[list[Stroke], list[Junction], dict[int, list[int]]]:
    """Strokes numbered by the position of their first point, the junction and free-end nodes
    listing the stroke ends there, and per junction id the strokes passing through it.
    ``end_key`` / ``main``: the junctions of split regions (``_split_regions``)."""
    main = main or {}
    junctions, jid_of_root = _junctions(centre, radius)
    strokes: list[Stroke] = []
    through_map: dict[int, list[int]] = {}
    order = sorted(range(len(walks)), key=lambda i: (walks[i].points[0][1], walks[i].points[0][0]))
    for sid, i in enumerate(order):
        w = walks[i]
        st, start_root, end_root = _walk_stroke(sid, w, chains, tangents, centre, dt, width_all,
                                                cfg, end_key)
        for root in w.through:
            through_map.setdefault(jid_of_root[main.get(root, root)], []).append(sid)
        if not w.closed:
            for which, root in (("start", start_root), ("end", end_root)):
                if root is not None:
                    j = junctions[jid_of_root[root]]
                    j.ends.append((sid, which))
                    nid = j.id
                else:
                    nid = -1  # free end: filled in by _add_free_ends
                if which == "start":
                    st.start_node = nid
                else:
                    st.end_node = nid
        strokes.append(st)
    _add_free_ends(strokes, junctions, dt)
    return strokes, junctions, through_map


def corner_samples(drawing: Drawing, config: ExtractConfig | None = None) -> list[CornerSample]:
    """Every sharp bend the corner decision reads, with its features, to fit the learned
    corners (``planners.extract_corners.CORNER_FEATURES``)."""
    cfg = config or ExtractConfig()
    ink, dt = _ink_and_distance(drawing, cfg)
    skel = skeletonize(ink)
    log: list[CornerSample] = []
    _pruned_graph(skel, dt, cfg, _line_width(dt, skel), ink, log)
    return log


def _cut_graph(drawing: Drawing, cfg: ExtractConfig) -> tuple[
        SkeletonGraph, dict[int, int], _Chains, dict[tuple[int, int], np.ndarray | None],
        dict[int, np.ndarray], dict[int, float], np.ndarray, float]:
    """§3.2–3.4: the pruned skeleton graph, its junction regions, the chains cut back at them,
    their end tangents and the junctions' centres and radii: everything reconnection reads."""
    ink, dt = _ink_and_distance(drawing, cfg)
    skel = skeletonize(ink)
    width_all = _line_width(dt, skel)
    g = _pruned_graph(skel, dt, cfg, width_all, ink)
    root_of, gdisc = _junction_regions(g, dt, cfg)
    chains = _cut_chains(g, root_of, gdisc)
    centre, radius = _region_centres(gdisc, cfg.mic_scale)
    tangents = _end_tangents(chains, centre, width_all, cfg)
    if cfg.centre_from_tangents:
        _centres_from_tangents(chains, tangents, centre, radius)
    return g, root_of, chains, tangents, centre, radius, dt, width_all


@dataclass
class PairingSample:
    """One junction's candidate pairs, as the learned pairing sees them (for fitting it)."""

    pairs: list[tuple[int, int]]
    features: np.ndarray
    """(len(pairs), len(planners.pairing.FEATURES))"""
    rule: list[tuple[int, int]]
    """The pairs the rule pairing takes."""
    ends_xy: list[np.ndarray]
    """Per end, the cut chain's points (xy) from that end on into the chain."""
    width: float


def pairing_samples(drawing: Drawing, config: ExtractConfig | None = None) -> list[PairingSample]:
    """Every junction's candidate pairs and their features, to fit ``planners.pairing``."""
    cfg = config or ExtractConfig()
    g, _, chains, tangents, _, _, dt, width_all = _cut_graph(drawing, cfg)
    out = []
    for usable, ang in _junction_ends(chains, tangents):
        rule = _rule_pairs(usable, ang, chains, g, cfg, width_all, tangents)
        cand, feats = _candidates(usable, ang, chains, g, tangents, dt, width_all, rule,
                                  cfg.pairing_max_deg)
        if not cand:
            continue
        pts = [chains.points[x.edge] if x.side == 0 else chains.points[x.edge][::-1]
               for x in usable]
        out.append(PairingSample(cand, feats, rule, pts, width_all))
    return out


def extract_plan(drawing: Drawing, config: ExtractConfig | None = None) -> DrawingPlan:
    """Strokes, junctions and free ends of a line drawing (thesis chapter 3), in no set order.

    Stroke ``id``s follow the top-to-bottom, left-to-right position of the stroke's first
    point; tangents are outward unit Bezier tangents; every node lists the stroke ends that
    *end* there (a stroke that passes through a junction has no end there; those strokes are
    listed in ``meta["junction_through"]``).
    """
    cfg = config or ExtractConfig()
    g, root_of, chains, tangents, centre, radius, dt, width_all = _cut_graph(drawing, cfg)
    link = _link_ends(chains, tangents, g, cfg, width_all, dt)
    walks = _assemble_walks(chains, link, g)
    end_key, main = _split_regions(g, root_of, chains, tangents, centre, radius, dt, width_all,
                                   cfg)
    strokes, junctions, through_map = _strokes_and_nodes(walks, chains, tangents, centre, radius,
                                                         dt, width_all, cfg, end_key, main)
    return DrawingPlan(
        image_shape=drawing.shape, px_per_mm=drawing.px_per_mm, strokes=strokes,
        junctions=junctions, source=drawing.source,
        meta={"line_width_px": round(width_all, 3), "theta_thre_deg": cfg.theta_thre_deg,
              "junction_through": {str(k): v for k, v in sorted(through_map.items())}},
    )


def _refine_centre(root: int, ends: list[_End], chains: dict[int, np.ndarray],
                   tangents: dict[tuple[int, int], np.ndarray | None],
                   centre: dict[int, np.ndarray], radius: dict[int, float]) -> None:
    a = np.zeros((2, 2))
    b = np.zeros(2)
    k = 0
    for x in ends:
        t = tangents.get((x.edge, x.side))
        if t is None:
            continue
        p = chains[x.edge][0] if x.side == 0 else chains[x.edge][-1]
        proj = np.eye(2) - np.outer(t, t)
        a += proj
        b += proj @ p
        k += 1
    if k < 2 or np.linalg.eigvalsh(a)[0] < 0.1 * k:
        return  # (nearly) parallel arms: keep the skeleton's centre
    c = np.linalg.solve(a, b)
    c0, r0 = centre[root], radius[root]
    shift = float(np.linalg.norm(c - c0))
    if shift > 1.5 * r0 + 2.0:
        return
    centre[root] = c
    radius[root] = r0 + shift


def _cut_mask(pix: np.ndarray, disc: tuple[np.ndarray, np.ndarray], from_start: bool) -> np.ndarray:
    """Pixels of the chain inside the junction region, counted from one end until it exits."""
    inside = _inside(pix, disc[0], disc[1])
    mask = np.zeros(len(pix), dtype=bool)
    seq = range(len(pix)) if from_start else range(len(pix) - 1, -1, -1)
    for i in seq:
        if not inside[i]:
            break
        mask[i] = True
    return mask


def skeleton_strokes(drawing: Drawing, config: ExtractConfig | None = None) -> list[np.ndarray]:
    """The naive baseline: one stroke per skeleton-graph edge (no junction handling)."""
    cfg = config or ExtractConfig()
    ink = denoise(np.asarray(drawing.ink, dtype=bool), cfg)
    skel = skeletonize(ink)
    g = build_graph(skel)
    out = [e.pixels[:, ::-1].astype(np.float64) for e in g.alive_edges()]
    out += [n.pixels[:, ::-1].astype(np.float64) for n in g.nodes if n.kind == "dot"]
    return out
