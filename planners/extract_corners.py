"""Corners, both ways: where two written strokes meet, and where one written stroke turns.

Two decisions the skeleton graph cannot make from its topology alone:

- **Tick or overhang** (a branch with a short free-end arm). A brush closes a box by running
  one stroke a little past the other: the short arm then *continues one of the other arms
  straight* while the third arm meets them at a corner. That is a crossing with a short arm (a
  junction; the strokes through it keep their identity), not a tick to prune. A tick on a
  curve (the other two arms continue each other) or a shoulder sticking out diagonally at a
  brush's turn is still pruned (:func:`is_overhang`).
- **An L of two strokes or a turn inside one** (a sharp bend of one skeleton chain, no branch).
  The thesis's order rules write a stroke top to bottom and left to right: a near-horizontal
  segment is drawn rightwards, any other downwards (or down-left, 撇; a shallow rise to the
  right, 提, is allowed too: :func:`pen_forward`). At a
  turn inside one stroke the pen arrives along one arm and leaves along the other (横折: in
  from the left, out downwards). Where both arms would be drawn *away* from the corner (the
  top-left of 口: the vertical and the top both start there) or both *towards* it (its bottom
  right: both end there), no single pen path makes the corner: two strokes meet and the chain
  is cut (:func:`split_two_stroke_corners`). A hook (a short last arm against the rules, or
  a 竖钩's long one leaving left and rising) and a corner inside a junction's ink are left
  alone. Where one pen path could turn, ink run on past the corner along one arm of a line
  of one width (:func:`pen_drawn`) is one stroke's end past the next one's start: two
  strokes (a round pen's turn has a round outside; a brush presses ink into its corners).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from planners.skeleton_graph import Edge, Node, SkeletonGraph


class ExtractConfig(Protocol):
    """The settings read here (``planners.extract.ExtractConfig``; a protocol, so that this
    module does not import the one that imports it)."""

    theta_thre_deg: float
    hook_deflection_deg: float
    overhang_min_factor: float
    overhang_deg: float
    overhang_turn_factor: float
    overhang_turn_deg: float
    overhang_turn_bulge: float
    overhang_blob_tip: float
    corner_split_deg: float
    corner_cross_factor: float
    corner_run_factor: float
    corner_run_bulge: float
    corner_run_spread: float
    corner_window_factor: float
    corner_fit_reach: float
    corner_hook_factor: float
    corner_hook_ratio: float
    corner_hook_rise_deg: float
    corner_split_down_right: bool
    corner_split_down_deg: float
    corner_split_down_in_deg: float
    corner_split_level_deg: float
    corner_split_closed: bool
    corner_learned_deg: float
    corner_learned_margin: float


CORNER_FEATURES = (
    "turn", "turn_small", "turn_large", "fold", "pen_path", "pen_path_box", "down_right",
    "hook_against", "hook_first", "hook_second", "first_x", "first_y", "second_x", "second_y",
    "run_first", "run_second", "run_bisector", "run_bulge", "pen_drawn", "spread",
    "len_first", "len_second", "free_first", "free_second", "branch_first", "branch_second",
    "closed_first", "closed_second", "corner_fat", "width_ratio", "crossed", "run_on", "box",
    "rule_two",
)
"""What the learned corners read of a sharp bend (:func:`corner_features`), in order."""


@dataclass(frozen=True)
class CornerSample:
    """One sharp bend of a chain that the corner decision saw: the chain's pixels (row, col)
    as the decision read them, the bend's index, its features and the rules' decision."""

    pixels: np.ndarray
    index: int
    win: float
    features: np.ndarray
    rule_two: bool
    corner: np.ndarray
    """Where the arms' lines meet (row, col): the junction, if the bend is one."""
    rule_junction: bool
    """Where two strokes meet there: the rules make the corner a junction (one stroke runs on
    past the other), not an L."""


def _arc(pix: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pix, axis=0), axis=1))])


def arm_direction(e: Edge, nid: int, reach: float) -> np.ndarray:
    """Unit direction (row, col) from node ``nid`` to the arm's point ``reach`` px along it."""
    pix = (e.pixels if e.u == nid else e.pixels[::-1]).astype(np.float64)
    s = _arc(pix)
    k = min(len(pix) - 1, int(np.searchsorted(s, reach)))
    d = pix[k] - pix[0]
    n = float(np.linalg.norm(d))
    return d / n if n > 0 else d


def _straight_run_on(stub: Edge, others: list[Edge], nid: int, local_w: float,
                     cos_straight: float, dt: np.ndarray | None, cfg: ExtractConfig) -> bool:
    """Whether a stub at a corner one pen path could turn is still an overhang: it runs on
    straight (``overhang_turn_deg``), far (``overhang_turn_factor`` line widths) and no wider
    than the arms (``overhang_turn_bulge``): a line run past the corner, where a brush's
    pressed shoulder is a bulge of ink (on the tune Kai glyphs 1.6–2.4 × the arms' width)."""
    if cfg.overhang_turn_factor <= 0 or dt is None:
        return False
    if stub.length < cfg.overhang_turn_factor * local_w or \
            cos_straight < np.cos(np.radians(cfg.overhang_turn_deg)):
        return False
    arms = np.concatenate([dt[e.pixels[:, 0], e.pixels[:, 1]] for e in others])
    spur = dt[stub.pixels[:, 0], stub.pixels[:, 1]]
    return float(spur.max()) <= cfg.overhang_turn_bulge * float(np.median(arms))


def is_overhang(stub: Edge, others: list[Edge], nid: int, local_w: float,
                cfg: ExtractConfig, dt: np.ndarray | None = None, brush: bool = False) -> bool:
    """Whether the free-end arm ``stub`` at a three-arm node is an overhang, not a tick.

    It must reach ``overhang_min_factor`` line widths, continue one of the two ``others``
    straight (deflection below ``overhang_deg``), and those two must meet at a corner (not
    continue each other: that is a tick on a stroke, or the stem of a T) that is no hook.
    At a corner one pen path could turn (a 横折) it must also be a straight line as wide as
    the arms (``_straight_run_on``, which needs the distance transform ``dt``): a box's top
    run past its right side, not the brush's shoulder. In a ``brush`` drawing (not
    :func:`pen_drawn`) its skeleton must also end in thinner ink than the line's
    (``_blob_tip``).
    """
    if cfg.overhang_min_factor <= 0 or len(others) != 2:
        return False
    reach = 3.0 * local_w
    ds = arm_direction(stub, nid, min(stub.length, reach))
    if others[0] is others[1]:  # one loop through the node: its two ends are the arms
        e = others[0]
        da = arm_direction(e, nid, min(e.length, reach))
        db = arm_direction(Edge(e.id, e.v, e.u, e.pixels[::-1]), nid, min(e.length, reach))
    else:
        da, db = (arm_direction(e, nid, min(e.length, reach)) for e in others)
    cos_ab = -float(da @ db)  # cos of the deflection going in along a and out along b
    if cos_ab >= np.cos(np.radians(cfg.theta_thre_deg)):
        return False  # a and b are one stroke: the stub is a tick on it
    if cos_ab <= np.cos(np.radians(cfg.hook_deflection_deg)):
        return False  # a hook's folded tip
    cos_over = np.cos(np.radians(cfg.overhang_deg))
    straight = [-float(ds @ da), -float(ds @ db)]
    k = int(np.argmax(straight))
    if straight[k] < cos_over:
        return False
    # how far its ink runs on past the node (its skeleton stops half a width short of the
    # ink's end), against the width of the stroke it continues (the node's other arm may be
    # wider: a vertical drawn heavier than the horizontal run past it)
    if dt is None:
        w_run, past = local_w, stub.length
    else:
        w_run = max(1.0, 2.0 * float(np.median(
            dt[others[k].pixels[:, 0], others[k].pixels[:, 1]])) - 1.0)
        tip = stub.pixels[-1] if stub.u == nid else stub.pixels[0]
        past = stub.length + float(dt[tip[0], tip[1]]) - 0.5 * w_run
    if past < cfg.overhang_min_factor * w_run:
        return False
    if one_pen_path(da, db, cfg):
        if not _straight_run_on(stub, others, nid, w_run, straight[k], dt, cfg):
            return False  # a turn inside one stroke: the stub is its shoulder
    elif brush and dt is not None and _blob_tip(stub, nid, w_run, dt, cfg):
        return False  # the bulk of a brush's blob (a hook's pressed corner, an end's knob)
    # the arm the stub does not continue: a hook's tip when short and flicked up (永's 亅)
    cont, third = (others[k], others[1 - k])
    d_third = (da, db)[1 - k]
    return not (third.length < cfg.corner_hook_ratio * cont.length and _flicks_up(d_third))


def _blob_tip(stub: Edge, nid: int, w_run: float, dt: np.ndarray, cfg: ExtractConfig) -> bool:
    """Whether a brush drawing's end arm stops in ink as wide as a blob's: its skeleton tip
    still ``overhang_blob_tip`` × the continued line's half width from the edge. A brush
    thins a stroke run on past a crossing to its tip (on the tune Kai glyphs the true
    overhangs' tips lie at ≤ 0.74 × the half width); the stub of a blob (the pressed corner of
    a hook, the knob at a stroke's end) ends in its fat middle (0.87–1.6 ×). Asked only at a
    corner no pen path turns, where the arms stay two strokes either way (the corner rules
    cut the L): what it decides is whether the corner is a junction, not the strokes."""
    if cfg.overhang_blob_tip <= 0:
        return False
    tip = stub.pixels[-1] if stub.u == nid else stub.pixels[0]
    return float(dt[tip[0], tip[1]]) >= cfg.overhang_blob_tip * 0.5 * w_run


def pen_forward(v: np.ndarray) -> bool:
    """Whether travel along ``v`` (row, col; y down) is a legal pen direction by the order
    rules: rightwards, rising to the right no steeper than 40° (提), downwards in any way,
    and down-left (撇) unless within 15° of a leftward horizontal."""
    phi = float(np.degrees(np.arctan2(-v[0], v[1])))  # 0 = right, 90 = up
    return -165.0 <= phi <= 40.0


def one_pen_path(da: np.ndarray, db: np.ndarray, cfg: ExtractConfig,
                 down_right: bool = True) -> bool:
    """Whether one pen path of the order rules turns at a corner whose arms leave it along
    ``da`` and ``db`` (row, col): in along one arm, out along the other. With ``down_right``
    (and ``corner_split_down_right``), not down a vertical and on to the right (a box's
    bottom left)."""
    a_to_b = pen_forward(-da) and pen_forward(db)
    b_to_a = pen_forward(-db) and pen_forward(da)
    if cfg.corner_split_down_right and down_right:
        lim = (cfg.corner_split_down_deg, cfg.corner_split_down_in_deg,
               cfg.corner_split_level_deg)
        a_to_b = a_to_b and not _down_then_right(-da, db, *lim)
        b_to_a = b_to_a and not _down_then_right(-db, da, *lim)
    return a_to_b or b_to_a


def _flicks_up(d: np.ndarray) -> bool:
    """Whether an arm (outward unit direction, row, col) rises diagonally, as a hook's tip does
    (not straight up, as a short vertical does)."""
    return float(d[0]) < -0.2 and abs(float(d[1])) > 0.3


def _hook(free: bool, arm: float, other: float, d: np.ndarray, fold: bool,
          cfg: ExtractConfig) -> bool:
    """Whether a bend's free arm (length ``arm``, outward direction ``d``) is a hook: short
    against the other arm and folded back, flicked up, or (much shorter still) run out to the
    left, as the hook of 门's 横折钩 or of 亅."""
    if not free or arm >= cfg.corner_hook_ratio * other:
        return False
    return fold or _flicks_up(d) or (float(d[1]) < -0.7 and arm < 0.5 * cfg.corner_hook_ratio
                                     * other)


def _hook_against_rules(ta: np.ndarray, tb: np.ndarray, cfg: ExtractConfig) -> bool:
    """Whether a bend no pen path of the order rules makes (arms leaving it along the fitted
    ``ta`` / ``tb``, row, col) is a 竖钩's hook, the one stroke end written against them: an
    arm leaving an upright one to the left and *rising* by ``corner_hook_rise_deg``. A 横 run
    into a box's bottom-right corner from the left is level or falls to the left (a 横 rises
    to the right), so that corner is still two strokes."""
    if cfg.corner_hook_rise_deg <= 0:
        return False
    rise = np.sin(np.radians(cfg.corner_hook_rise_deg))
    up = np.cos(np.radians(32.0))
    return any(other[0] < -up and hk[1] < -0.8 and hk[0] < -rise
               for other, hk in ((ta, tb), (tb, ta)))


def _down_then_right(v_in: np.ndarray, v_out: np.ndarray, down_deg: float = 45.0,
                     in_deg: float | None = None, level_deg: float = 15.0) -> bool:
    """A pen path down a vertical (within ``down_deg`` of straight down, or within ``in_deg``
    where it slants down to the right, towards the level arm, as a box's left side narrows
    the box at its foot) and on along a level line to the right: the bottom-left corner of a
    box (two strokes) as much as a 竖折 (one); a rising 提 is not level, and a 撇 slanting in
    from the right (撇折, ム) is no box's side."""
    n = float(np.linalg.norm(v_in))
    lim = down_deg if in_deg is None or float(v_in[1]) <= 0 else max(down_deg, in_deg)
    down = n > 0 and float(v_in[0]) >= np.cos(np.radians(lim)) * n
    level_right = float(v_out[1]) > 0 and abs(float(v_out[0])) <= np.tan(np.radians(level_deg)) * \
        float(v_out[1])
    return down and level_right


def _turn_profile(pix: np.ndarray, s: np.ndarray, win: float) -> tuple[np.ndarray, np.ndarray,
                                                                      np.ndarray]:
    """At each pixel: the turn angle (degrees) between the chord ``win`` px back and the chord
    ``win`` px on, and those chords' unit directions (outward from the pixel)."""
    n = len(pix)
    back_i = np.searchsorted(s, s - win, side="left").clip(0, n - 1)
    fwd_i = np.searchsorted(s, s + win, side="right").clip(0, n - 1)
    back = pix[back_i] - pix
    fwd = pix[fwd_i] - pix
    nb = np.linalg.norm(back, axis=1, keepdims=True)
    nf = np.linalg.norm(fwd, axis=1, keepdims=True)
    back = back / np.where(nb > 0, nb, 1.0)
    fwd = fwd / np.where(nf > 0, nf, 1.0)
    cos = np.clip(-(back * fwd).sum(axis=1), -1.0, 1.0)
    return np.degrees(np.arccos(cos)), back, fwd


def _fit_arm(pix: np.ndarray, s: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray,
                                                                             np.ndarray]:
    """A line (a point, a unit direction) through the chain's pixels with arc length in
    [lo, hi] (row, col)."""
    sel = pix[(s >= lo) & (s <= hi)]
    if len(sel) < 2:
        sel = pix[[int(np.searchsorted(s, lo).clip(0, len(s) - 1)),
                   int(np.searchsorted(s, hi).clip(0, len(s) - 1))]]
    c = sel.mean(axis=0)
    _, _, vt = np.linalg.svd(sel - c, full_matrices=False)
    return c, vt[0]


def _corner_geometry(pix: np.ndarray, s: np.ndarray, i: int, win: float, reach: float = 2.0,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the two arms' lines meet (row, col) and each arm's outward unit direction."""
    ca, ta = _fit_arm(pix, s, s[i] - reach * win, s[i] - 0.5 * win)
    cb, tb = _fit_arm(pix, s, s[i] + 0.5 * win, s[i] + reach * win)
    if float(ta @ (ca - pix[i])) < 0:
        ta = -ta
    if float(tb @ (cb - pix[i])) < 0:
        tb = -tb
    m = np.stack([ta, -tb], axis=1)
    if abs(float(np.linalg.det(m))) < 0.2:
        return pix[i].astype(np.float64), ta, tb
    k = np.linalg.solve(m, cb - ca)
    c = ca + k[0] * ta
    if float(np.linalg.norm(c - pix[i])) > win:
        c = pix[i].astype(np.float64)
    return c, ta, tb


def ink_run(ink: np.ndarray, p: np.ndarray, d: np.ndarray, limit: float) -> float:
    """How far the ink goes from ``p`` (row, col) along the unit direction ``d`` (≤ limit)."""
    h, w = ink.shape
    for k in range(int(limit * 2) + 1):
        q = p + d * (0.5 * k)
        r, c = int(round(q[0])), int(round(q[1]))
        if not (0 <= r < h and 0 <= c < w) or not ink[r, c]:
            return 0.5 * k
    return limit


def width_spread(g: SkeletonGraph, dt: np.ndarray) -> float:
    """The 10–90 % spread of the skeleton's distance to the edge over its median (inf where
    too little skeleton is left to say)."""
    px = [e.pixels for e in g.alive_edges()]
    if not px:
        return float("inf")
    allp = np.vstack(px)
    v = dt[allp[:, 0], allp[:, 1]]
    v = v[v > 1.0]
    if v.size < 10:
        return float("inf")
    lo, mid, hi = np.quantile(v, [0.1, 0.5, 0.9])
    return float((hi - lo) / mid)


def pen_drawn(g: SkeletonGraph, dt: np.ndarray, spread: float) -> bool:
    """Whether the drawing's lines are all of one width, as a round pen draws them: the
    10–90 % spread of the skeleton's distance to the edge is below ``spread`` × its median. A
    pen's turn has a round outside, so ink run on past a corner is one stroke's end; a brush
    presses ink into its corners and widens and thins along a stroke."""
    if spread <= 0:
        return False
    return bool(width_spread(g, dt) < spread)


def _run_width(dt: np.ndarray, p: np.ndarray, d: np.ndarray, lo: float, hi: float) -> float:
    """The widest the ink is (distance transform) along ``p + u·d`` for u in [lo, hi]."""
    h, w = dt.shape
    u = np.arange(lo, max(lo, hi) + 0.25, 0.5)
    q = np.round(p[None, :] + u[:, None] * d[None, :]).astype(int)
    q = q[(q[:, 0] >= 0) & (q[:, 0] < h) & (q[:, 1] >= 0) & (q[:, 1] < w)]
    return float(dt[q[:, 0], q[:, 1]].max()) if len(q) else 0.0


def _corner_cuts(pixels: np.ndarray, ends: tuple[str, str], ink: np.ndarray, dt: np.ndarray,
                 w: float, cfg: ExtractConfig, pen: bool = False, model: Any = None,
                 log: list[CornerSample] | None = None, spread: float = 0.0,
                 ) -> list[tuple[int, str, np.ndarray]]:
    """Where along a chain two written strokes meet: (index, kind, tip) with kind ``"cut"``
    (an L: both pieces end there) or ``"overhang"`` (one stroke runs past the corner: a
    junction, with the overhang's tip (row, col)). ``ends``: the kinds of the chain's end
    nodes (``"end"`` a free end, ``"branch"``, or anything else: a closed loop's seam).
    ``pen``: the drawing's lines are of one width (``pen_drawn``; ``spread`` its measure).
    ``model``: the learned corners' scorer (``planners.pairing.PairingModel`` over
    :data:`CORNER_FEATURES`), which decides one stroke or two in the rules' place; ``log``
    collects every bend decided (:class:`CornerSample`)."""
    pix = pixels.astype(np.float64)
    if len(pix) < 5:
        return []
    e_dt = dt[pixels[:, 0], pixels[:, 1]]
    s = _arc(pix)
    win = float(np.clip(cfg.corner_window_factor * w, 4.0, 40.0))
    if s[-1] < 2 * win:
        return []
    turn, back, fwd = _turn_profile(pix, s, win)
    inner = (s >= win) & (s <= s[-1] - win)
    turn = np.where(inner, turn, 0.0)  # a chord cut short by the chain's end measures nothing
    ok = turn >= cfg.corner_split_deg
    cuts: list[tuple[int, str, np.ndarray]] = []
    free_u, free_v = (k == "end" for k in ends)
    branch_u, branch_v = (k == "branch" for k in ends)
    near = 1.5 * w  # a bend this close to a branch lies in a junction's ink
    hook = cfg.corner_hook_factor * w
    learned = model is not None or log is not None
    # the learned corners also read the gentler bends the rules never cut
    cand = turn >= min(cfg.corner_split_deg, cfg.corner_learned_deg) if learned else ok
    if learned:
        t_small = _turn_profile(pix, s, 0.5 * win)[0]
        t_large = _turn_profile(pix, s, 2.0 * win)[0]
    last = -np.inf
    for i in np.nonzero(cand)[0]:
        lo, hi = max(0, int(np.searchsorted(s, s[i] - win))), int(np.searchsorted(s, s[i] + win))
        if turn[i] < turn[lo:hi + 1].max() or s[i] - last < 2 * win:
            continue  # not the sharpest point of this bend, or the same bend
        to_u, to_v = s[i], s[-1] - s[i]
        if (branch_u and to_u < near) or (branch_v and to_v < near):
            continue
        if (free_u and to_u < hook) or (free_v and to_v < hook):
            continue  # a hook, or a tick at the stroke's end
        fold = turn[i] >= cfg.hook_deflection_deg
        hooks = (_hook(free_u, to_u, to_v, back[i], fold, cfg),
                 _hook(free_v, to_v, to_u, fwd[i], fold, cfg))
        if any(hooks) and model is None:
            continue  # a short last arm folded back or flicked: a hook (亅, 乚, 门's 钩)
        # the arms' directions from lines fitted beyond the bend (a rounded corner's chords
        # point across it)
        c, ta, tb = _corner_geometry(pix, s, int(i), win, cfg.corner_fit_reach)
        against = not one_pen_path(ta, tb, cfg, False) and _hook_against_rules(ta, tb, cfg)
        if against and model is None:
            continue  # a 竖钩's hook: the one end written against the order rules
        runs: list[float] = []
        half = 0.5 * w
        if learned or turn[i] < cfg.hook_deflection_deg:
            # how far each arm's ink runs on past the corner, beyond the other arm's half width
            # (the rules read it short of a fold; the learned corners everywhere)
            near_px = np.abs(s - s[i])
            sel = (near_px >= 0.5 * win) & (near_px <= 2 * win)
            r = e_dt[sel] if sel.any() else np.array([0.5 * w + 0.5])
            half_m = max(0.5, float(np.median(r)) - 0.5)
            runs_all = [ink_run(ink, c, -t, 4 * w) - half_m for t in (ta, tb)]
            if turn[i] < cfg.hook_deflection_deg:
                half, runs = half_m, runs_all
        crossed = cfg.corner_cross_factor > 0 and len(runs) == 2 and \
            min(runs) >= cfg.corner_cross_factor * 2 * half
        # one stroke's end run on past the start of the next, a line no wider than its arms
        # (a brush's shoulder at a turn is a bulge of ink)
        two = crossed
        if not two and pen and cfg.corner_run_factor > 0 and len(runs) == 2:
            k = int(np.argmax(runs))
            two = runs[k] >= cfg.corner_run_factor * 2 * half and not _bulges(
                dt, c, (ta, tb)[k], half, runs[k], cfg)
        box = True
        need_box = cfg.corner_split_closed and not two and one_pen_path(ta, tb, cfg, False)
        closed = (_arm_closed(ok, s, i, win, -1, ends[0]), _arm_closed(ok, s, i, win, 1, ends[1])
                  ) if need_box or learned else (True, True)
        if need_box:
            # down and on to the right: a box's bottom left only where both arms lead on to
            # another corner or a junction (the box closes); an arm that runs out to a free
            # end is a 竖折's (凵, 山, 匚 whose foot is free)
            box = all(closed)
        rule_two = bool(ok[i]) and not (any(hooks) or against) and \
            not ((not box or one_pen_path(ta, tb, cfg)) and not two)
        decide = rule_two
        k_run = int(np.argmax(runs)) if runs else 0
        over = cfg.overhang_min_factor > 0 and bool(runs) and (
            runs[k_run] >= cfg.overhang_min_factor * 2 * half or crossed)
        if learned:
            feats = corner_features(
                turn=float(turn[i]), turn_small=float(t_small[i]), turn_large=float(t_large[i]),
                fold=fold, ta=ta, tb=tb, hooks=hooks, against=against, runs=runs_all,
                half=half_m, c=c, dt=dt, pen=pen, spread=spread, lengths=(to_u, to_v),
                ends=ends, closed=closed,
                corner_dt=float(e_dt[i]), w=w, ink=ink, crossed=crossed, two=two, box=box,
                rule_two=rule_two, cfg=cfg)
            if log is not None:
                log.append(CornerSample(pix.copy(), int(i), win, feats, bool(rule_two),
                                        np.asarray(c, float).copy(), over))
            if model is not None and not (any(hooks) or against or _shoulder(
                    ta, tb, runs_all, half_m, c, dt, cfg)):
                # the order rules' vetoes stand (a hook, a 竖钩, a brush's shoulder at a
                # turn); elsewhere the network overrules the rules where it is sure
                p = float(model.prob(feats)[0])
                if abs(p - model.threshold) > cfg.corner_learned_margin:
                    decide = p > model.threshold
        if not decide:
            continue  # a turn inside one stroke (ink past it is the brush's shoulder)
        if over:
            tip = c - (ta, tb)[k_run] * max(1.0, runs[k_run])
            cuts.append((int(i), "overhang", tip))
            last = s[i]
            continue
        cuts.append((int(i), "cut", pix[i]))
        last = s[i]
    return cuts


def _shoulder(ta: np.ndarray, tb: np.ndarray, runs: list[float], half: float, c: np.ndarray,
              dt: np.ndarray, cfg: ExtractConfig) -> bool:
    """Whether a bend one pen path could turn has a brush's pressed shoulder: the ink run on
    past it along an arm is wider than ``corner_run_bulge`` × the line (a line run on past a
    corner is as wide as the line)."""
    if not one_pen_path(ta, tb, cfg):
        return False
    k = int(np.argmax(runs))
    return runs[k] > 0 and _bulges(dt, c, (ta, tb)[k], half, runs[k], cfg)


def _bulges(dt: np.ndarray, c: np.ndarray, arm: np.ndarray, half: float, run: float,
            cfg: ExtractConfig) -> bool:
    """Whether the ink run on past the corner ``c`` against ``arm`` (``run`` px beyond the
    line's ``half`` width) is wider than ``corner_run_bulge`` × the line: a brush's pressed
    shoulder, not a line run on."""
    return _run_width(dt, c, -arm, half, half + run) > cfg.corner_run_bulge * (half + 0.5)


def corner_features(*, turn: float, turn_small: float, turn_large: float, fold: bool,
                    ta: np.ndarray, tb: np.ndarray, hooks: tuple[bool, bool], against: bool,
                    runs: list[float], half: float, c: np.ndarray, dt: np.ndarray, pen: bool,
                    spread: float, lengths: tuple[float, float], ends: tuple[str, str],
                    closed: tuple[bool, bool], corner_dt: float, w: float, ink: np.ndarray,
                    crossed: bool, two: bool, box: bool, rule_two: bool, cfg: ExtractConfig,
                    ) -> np.ndarray:
    """:data:`CORNER_FEATURES` of a bend whose arms leave the corner ``c`` along ``ta`` and
    ``tb`` (row, col): the turn at three scales, the order rules' verdicts, how far the ink
    runs on past the corner along each arm and across its outside (line widths), the arms'
    lengths and ends, the ink's width at the corner and along the line, and the rules' own
    reading. The arms come in pen order: the one a pen path of the order rules arrives
    along first, else the upper (then the left) one."""
    a_to_b = pen_forward(-ta) and pen_forward(tb)
    b_to_a = pen_forward(-tb) and pen_forward(ta)
    if a_to_b != b_to_a:
        first = 0 if a_to_b else 1
    else:
        first = 0 if (ta[0], ta[1]) <= (tb[0], tb[1]) else 1
    order = (first, 1 - first)
    arms = (ta, tb)
    lw = max(1.0, 2.0 * half)
    bis = ta + tb
    nb = float(np.linalg.norm(bis))
    run_bis = (ink_run(ink, c, -bis / nb, 4 * w) - half) / lw if nb > 0.1 else 0.0
    k = int(np.argmax(runs))
    bulge = _run_width(dt, c, -arms[k], half, half + max(runs[k], 0.5)) / (half + 0.5)
    down_right = _down_then_right(-ta, tb) or _down_then_right(-tb, ta)
    return np.array([
        turn / 180.0, turn_small / 180.0, turn_large / 180.0, float(fold),
        float(one_pen_path(ta, tb, cfg, False)), float(one_pen_path(ta, tb, cfg)),
        float(down_right), float(against), float(hooks[order[0]]), float(hooks[order[1]]),
        float(arms[order[0]][1]), float(arms[order[0]][0]), float(arms[order[1]][1]),
        float(arms[order[1]][0]), runs[order[0]] / lw, runs[order[1]] / lw, run_bis, bulge,
        float(pen), spread, float(np.log1p(lengths[order[0]] / lw)),
        float(np.log1p(lengths[order[1]] / lw)), float(ends[order[0]] == "end"),
        float(ends[order[1]] == "end"), float(ends[order[0]] == "branch"),
        float(ends[order[1]] == "branch"), float(closed[order[0]]), float(closed[order[1]]),
        corner_dt / (half + 0.5), lw / max(w, 1.0), float(crossed), float(two), float(box),
        float(rule_two),
    ], dtype=np.float64)


def _arm_closed(ok: np.ndarray, s: np.ndarray, i: int, win: float, step: int,
                end_kind: str) -> bool:
    """Whether the chain's arm from the bend at ``i`` (towards its start, ``step`` -1, or its
    end, +1) leads to another sharp bend or to a node that is no free end."""
    far = s[i] - s if step < 0 else s - s[i]
    other = ok & (far > 2 * win)
    return bool(other.any()) or end_kind != "end"


def _add_edge(g: SkeletonGraph, u: int, v: int, pixels: np.ndarray) -> None:
    eid = len(g.edges)
    g.edges.append(Edge(eid, u, v, pixels))
    g.nodes[u].edges.append(eid)
    g.nodes[v].edges.append(eid)


def _node(g: SkeletonGraph, kind: str, pixel: np.ndarray) -> int:
    g.nodes.append(Node(len(g.nodes), kind, np.round(pixel).astype(np.int64).reshape(1, 2)))
    return len(g.nodes) - 1


def split_two_stroke_corners(g: SkeletonGraph, ink: np.ndarray, dt: np.ndarray, width: float,
                             cfg: ExtractConfig, model: Any = None,
                             log: list[CornerSample] | None = None) -> int:
    """Cut every chain at the corners where two written strokes meet; returns the count.

    At an L both pieces get a free end at the corner pixel (node kind ``end``); where one
    stroke's ink runs on past the corner, the corner becomes a branch node with a third arm
    out to the overhang's tip, so that it is a junction like any crossing. ``model`` and
    ``log``: as :func:`_corner_cuts`'s (the learned corners).
    """
    if cfg.corner_split_deg >= 180.0:
        return 0
    spread = width_spread(g, dt)
    pen = cfg.corner_run_spread > 0 and spread < cfg.corner_run_spread
    spread = min(spread, 10.0)
    count = 0
    for e in list(g.alive_edges()):
        free_loop = e.u == e.v and sum(1 for x in g.nodes[e.u].edges
                                       if g.edges[x].alive) == 2
        pixels = e.pixels
        if free_loop:
            # its seam is arbitrary: put it where the loop is straightest, find the corners,
            # then start the loop at the first corner so that the pieces end at corners only
            core = pixels[:-1]
            n = len(core)
            win = float(np.clip(cfg.corner_window_factor * width, 4.0, 40.0))
            tri = np.vstack([core, core, core]).astype(np.float64)
            turn = _turn_profile(tri, _arc(tri), win)[0][n:2 * n]
            bent = np.nonzero(turn >= 0.5 * cfg.corner_split_deg)[0]
            if len(bent):  # the seam: the point furthest (cyclically) from any bend
                d = np.abs(np.arange(n)[:, None] - bent[None, :])
                k0 = int(np.argmax(np.minimum(d, n - d).min(axis=1)))
            else:
                k0 = 0
            core = np.roll(core, -k0, axis=0)
            cuts = _corner_cuts(np.vstack([core, core[:1]]), ("seam", "seam"), ink, dt, width,
                                cfg, pen, model, log, spread)
            if not cuts:
                continue
            i0 = cuts[0][0]
            core = np.roll(core, -i0, axis=0)
            pixels = np.vstack([core, core[:1]])
            first = cuts[0]
            cuts = [((i - i0) % len(core), kind, tip) for i, kind, tip in cuts[1:]]
        else:
            cuts = _corner_cuts(pixels, (g.nodes[e.u].kind, g.nodes[e.v].kind), ink, dt, width,
                                cfg, pen, model, log, spread)
            if not cuts:
                continue
        e.alive = False
        if free_loop:
            g.nodes[e.u].kind = "merged"
            _, kind0, tip0 = first
            if kind0 == "cut":
                prev_node, last_node = _node(g, "end", pixels[0]), _node(g, "end", pixels[0])
            else:
                prev_node = last_node = _overhang_node(g, pixels[0], tip0)
        else:
            prev_node, last_node = e.u, e.v
        prev_i = 0
        for i, kind, tip in cuts:
            if kind == "cut":
                end_here, start_next = _node(g, "end", pixels[i]), _node(g, "end", pixels[i])
            else:
                end_here = start_next = _overhang_node(g, pixels[i], tip)
            _add_edge(g, prev_node, end_here, pixels[prev_i:i + 1].copy())
            prev_node, prev_i = start_next, i
        _add_edge(g, prev_node, last_node, pixels[prev_i:].copy())
        count += len(cuts) + int(free_loop)
    return count


def _overhang_node(g: SkeletonGraph, at: np.ndarray, tip: np.ndarray) -> int:
    """A branch node at ``at`` with a straight arm out to the overhang's ``tip`` (row, col)."""
    b = _node(g, "branch", at)
    n = max(2, int(np.ceil(np.linalg.norm(tip - at))) + 1)
    line = np.round(np.linspace(at, tip, n)).astype(np.int64)
    _add_edge(g, b, _node(g, "end", line[-1]), line)
    return b
