"""Fit the learned corners (``ExtractConfig.corners = "learned"``) on the tune split's truth.

Every sharp bend that the corner decision of ``planners.extract_corners`` reads, in every tune
drawing (KanjiVG renderings, Kai glyphs and line drawings, see ``planners.extract_corpus``),
is labelled from the ground truth: the chain's stretch before the bend and its stretch after
it (from half a corner window to two windows away) each lie on a set of true strokes (those
within half their width + 2 px of 80 % of its points); one written stroke turning where a
true stroke holds both stretches and the corner between them, two strokes meeting where no
true stroke holds both; bends whose stretches lie on no true stroke are left out. A
one-hidden-layer network (``benchmarks/fit_pairing.py``'s fit) is fitted on the bends'
features (``CORNER_FEATURES``), cross-validated by drawing, and written as JSON with its
record.

    PYTHONPATH=$PWD python benchmarks/fit_corners.py --out configs/corner_model.json
    PYTHONPATH=$PWD python benchmarks/fit_corners.py --half 0 --out /tmp/corners_half0.json
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from fit_pairing import (  # noqa: E402
    cv_accuracy,
    fit,
    fit_parser,
    fit_record,
    fold_of,
    samples,
    write_model,
)

from planners.extract import ExtractConfig, corner_samples  # noqa: E402
from planners.extract_corners import CORNER_FEATURES, CornerSample  # noqa: E402
from planners.ground_truth import SyntheticDrawing, densify  # noqa: E402


def _on(trees: list[cKDTree], tols: np.ndarray, pts: np.ndarray, frac: float) -> set[int]:
    """The true strokes within their tolerance of at least ``frac`` of ``pts``."""
    if not len(pts):
        return set()
    return {k for k, (t, tol) in enumerate(zip(trees, tols))
            if float((t.query(pts)[0] <= tol).mean()) >= frac}


def corner_label(sd: SyntheticDrawing, smp: CornerSample) -> int | None:
    """1 where two true strokes meet at the bend, 0 where one turns there, None if unknown."""
    widths = (sd.stroke_widths if sd.stroke_widths is not None
              else np.full(len(sd.strokes), sd.width))
    trees = [cKDTree(densify(st, 1.0)) for st in sd.strokes]
    tols = 0.5 * np.asarray(widths, float) + 2.0
    xy = smp.pixels[:, ::-1]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    d = s - s[smp.index]
    a = _on(trees, tols, xy[(d <= -0.5 * smp.win) & (d >= -2 * smp.win)], 0.8)
    b = _on(trees, tols, xy[(d >= 0.5 * smp.win) & (d <= 2 * smp.win)], 0.8)
    if not a or not b:
        return None
    both = a & b
    if not both:
        return 1
    corner = xy[np.abs(d) <= 0.5 * smp.win]
    return 0 if _on([trees[k] for k in both], tols[list(both)], corner, 0.9) else None


def junction_label(sd: SyntheticDrawing, smp: CornerSample) -> float:
    """1 where a true junction lies within the recall's tolerance (1.5 line widths) of the
    corner: one stroke runs on past the other there; 0 for an L."""
    tj = np.asarray(sd.junctions, float).reshape(-1, 2)
    if not len(tj):
        return 0.0
    return float(np.min(np.linalg.norm(tj - smp.corner[::-1], axis=1)) <= 1.5 * sd.width)


def collect(items: list[SyntheticDrawing], config: ExtractConfig | None = None,
            ) -> dict[str, np.ndarray]:
    """Of every labelled bend: features ``x``, one stroke or two ``y``, drawing index ``g``,
    the rules' decision ``r``; where two strokes meet, a true junction there ``yj`` and the
    rules' ``rj``."""
    xs, ys, gs, rs, yj, rj = [], [], [], [], [], []
    for k, sd in enumerate(items):
        for smp in corner_samples(sd.drawing(), config):
            lab = corner_label(sd, smp)
            if lab is None:
                continue
            xs.append(smp.features)
            ys.append(float(lab))
            gs.append(k)
            rs.append(float(smp.rule_two))
            yj.append(junction_label(sd, smp) if lab else np.nan)
            rj.append(float(smp.rule_junction))
    return {"x": np.array(xs).reshape(-1, len(CORNER_FEATURES)), "y": np.array(ys),
            "g": np.array(gs, int), "r": np.array(rs), "yj": np.array(yj), "rj": np.array(rj)}


def main(argv: list[str] | None = None) -> int:
    args = fit_parser(__doc__.splitlines()[0], 16, "bends", "corner_learned_deg=30"
                      ).parse_args(argv)
    t0 = time.time()
    d = samples(args, collect)
    x, y, grp, rule = d["x"], d["y"], d["g"], d["r"]
    two = y > 0.5
    rng = np.random.default_rng(args.seed)
    fold = fold_of(args, grp)
    acc, acc_rule = cv_accuracy(x, y, rule, fold, args, rng)
    # where two strokes meet: is it a junction (one runs on past the other) or an L? A
    # network reading that does no better than the overhang rule; its scores are recorded
    acc_j, acc_j_rule = cv_accuracy(x[two], d["yj"][two], d["rj"][two], fold[two], args, rng)
    model = fit(x, y, rng, args.hidden, args.l2, args.steps)
    meta = fit_record("fit_corners.py", argv, args, {
        "bends": int(len(y)), "two_strokes": int(y.sum()), "drawings": int(grp.max() + 1)}, t0)
    meta.update(cv_accuracy=acc, cv_rule_accuracy=acc_rule,
                two_stroke_bends_at_a_junction=int(np.nansum(d["yj"][two])),
                cv_junction_accuracy=acc_j, cv_rule_junction_accuracy=acc_j_rule)
    write_model(args.out, model, meta, CORNER_FEATURES)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
