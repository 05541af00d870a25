"""Fit the learned junction pairing (``planners.pairing``) on the tune split's ground truth.

Every junction of every tune drawing (KanjiVG renderings, Kai glyphs and line drawings, see
``planners.extract_corpus``) gives its candidate pairs of cut chain ends; a pair is positive
where both chains lie, near the junction, on the same true stroke (the ends continue each
other), negative where they lie on different ones; ends that lie on no one true stroke are
left out. A one-hidden-layer network is fitted by full-batch Adam with an explicit generator,
cross-validated by drawing (k folds), and written as JSON with its record.

    PYTHONPATH=$PWD python benchmarks/fit_pairing.py --out configs/pairing_model.json
    PYTHONPATH=$PWD python benchmarks/fit_pairing.py --half 0 --out /tmp/half0.json
    PYTHONPATH=$PWD python benchmarks/fit_pairing.py --set corners=learned --out /tmp/pc.json
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml  # noqa: E402

from planners.extract import ExtractConfig, pairing_samples  # noqa: E402
from planners.extract_corpus import kai_corpus, line_corpus, split_corpus  # noqa: E402
from planners.ground_truth import SyntheticDrawing, densify  # noqa: E402
from planners.pairing import FEATURES, PairingModel  # noqa: E402
from robodraw_core.configio import from_dict  # noqa: E402


def end_labels(sd: SyntheticDrawing, ends: list[np.ndarray], width: float) -> list[int | None]:
    """The true stroke each chain end lies on: most of the chain's first 4 line widths within
    half a width (+3 px) of it; None where no one stroke holds 60 % of those points."""
    dens = [densify(s, 1.0) for s in sd.strokes]
    tree = cKDTree(np.vstack(dens))
    lab = np.concatenate([np.full(len(d), k) for k, d in enumerate(dens)])
    out: list[int | None] = []
    for seq in ends:
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(seq, axis=0), axis=1))])
        sel = seq[s <= 4 * width]
        d, k = tree.query(sel)
        hit = lab[k][d <= 0.5 * width + 3]
        if not len(hit):
            out.append(None)
            continue
        best, n = collections.Counter(hit.tolist()).most_common(1)[0]
        out.append(int(best) if n >= 0.6 * len(sel) else None)
    return out


def collect(items: list[SyntheticDrawing], config: ExtractConfig | None = None,
            ) -> dict[str, np.ndarray]:
    """Of every labelled pair (the junctions of extraction with ``config``: e.g. after the
    learned corners): features ``x``, label ``y``, drawing index ``g``, the rule pairing's
    choice ``r``."""
    xs, ys, gs, rs = [], [], [], []
    for k, sd in enumerate(items):
        for smp in pairing_samples(sd.drawing(), config):
            labs = end_labels(sd, smp.ends_xy, smp.width)
            rule = set(smp.rule)
            for (i, j), f in zip(smp.pairs, smp.features):
                if labs[i] is None or labs[j] is None:
                    continue
                xs.append(f)
                ys.append(float(labs[i] == labs[j]))
                gs.append(k)
                rs.append(float((i, j) in rule))
    return {"x": np.array(xs), "y": np.array(ys), "g": np.array(gs, int), "r": np.array(rs)}


def fit(x: np.ndarray, y: np.ndarray, rng: np.random.Generator, hidden: int = 16,
        l2: float = 1e-3, steps: int = 3000, lr: float = 0.01) -> PairingModel:
    """Full-batch Adam on the logistic loss of a tanh network; standardised inputs."""
    mean = x.mean(axis=0)
    scale = np.where(x.std(axis=0) > 1e-9, x.std(axis=0), 1.0)
    z = (x - mean) / scale
    k = z.shape[1]
    params = [rng.normal(0, 1 / np.sqrt(k), (k, hidden)), np.zeros(hidden),
              rng.normal(0, 1 / np.sqrt(hidden), hidden), np.zeros(1)]
    m = [np.zeros_like(p) for p in params]
    v = [np.zeros_like(p) for p in params]
    n = len(y)
    for t in range(1, steps + 1):
        w1, b1, w2, b2 = params
        h = np.tanh(z @ w1 + b1)
        p = 1 / (1 + np.exp(-(h @ w2 + b2[0])))
        d_out = (p - y) / n
        g_w2 = h.T @ d_out + l2 * w2
        g_b2 = np.array([d_out.sum()])
        d_h = np.outer(d_out, w2) * (1 - h * h)
        g_w1 = z.T @ d_h + l2 * w1
        g_b1 = d_h.sum(axis=0)
        for q, (par, g) in enumerate(zip(params, (g_w1, g_b1, g_w2, g_b2))):
            m[q] = 0.9 * m[q] + 0.1 * g
            v[q] = 0.999 * v[q] + 0.001 * g * g
            par -= lr * (m[q] / (1 - 0.9 ** t)) / (np.sqrt(v[q] / (1 - 0.999 ** t)) + 1e-8)
    w1, b1, w2, b2 = params
    return PairingModel(mean, scale, w1, b1, w2, float(b2[0]))


def tune_items() -> list[SyntheticDrawing]:
    """The tune drawings, KanjiVG, Kai and lines pooled in that order (``--half`` counts them
    so, as ``benchmarks/extraction_eval.py --half`` does)."""
    return [*split_corpus("tune"), *kai_corpus("tune"), *line_corpus("tune")]


def fit_parser(description: str, hidden: int, what: str, example: str
               ) -> argparse.ArgumentParser:
    """The options every fit of a scorer on the tune split takes (this one's, the learned
    corners' ``benchmarks/fit_corners.py``)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--out", required=True)
    ap.add_argument("--half", type=int, choices=(0, 1), default=None,
                    help="fit on every other tune drawing only (to score it on the rest)")
    ap.add_argument("--hidden", type=int, default=hidden)
    ap.add_argument("--l2", type=float, default=1e-3)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cache", default="", help="npz of collected samples (reused if present)")
    ap.add_argument("--set", action="append", default=[],
                    help=f"KEY=VALUE extract override for the {what} it is fitted on (e.g. "
                         f"{example}); repeat")
    return ap


def samples(args: argparse.Namespace,
            collect_fn: Callable[[list[SyntheticDrawing], ExtractConfig], dict[str, np.ndarray]],
            ) -> dict[str, np.ndarray]:
    """The tune split's samples (``collect_fn`` with the ``--set`` overrides, or ``--cache``),
    of every other drawing with ``--half`` (drawing indices ``g`` renumbered)."""
    if args.cache and Path(args.cache).exists():
        d = dict(np.load(args.cache))
    else:
        over = {k: yaml.safe_load(v) for k, _, v in (kv.partition("=") for kv in args.set)}
        d = collect_fn(tune_items(), from_dict(ExtractConfig, over, "extract"))
        if args.cache:
            np.savez(args.cache, **d)
    if args.half is not None:  # every other drawing of tune_items()
        keep = d["g"] % 2 == args.half
        d = {k: v[keep] for k, v in d.items()}
        d["g"] = d["g"] // 2
    return d


def fold_of(args: argparse.Namespace, grp: np.ndarray) -> np.ndarray:
    """Each sample's cross-validation fold: drawings, not samples, are split."""
    return np.random.default_rng(args.seed + 1).integers(0, args.folds, grp.max() + 1)[grp]


def cv_accuracy(x: np.ndarray, y: np.ndarray, rule: np.ndarray, fold: np.ndarray,
                args: argparse.Namespace, rng: np.random.Generator) -> tuple[float, float]:
    """(the network's, the rule's) accuracy on held-out folds."""
    acc_l, acc_r = [], []
    for f in range(args.folds):
        tr, te = fold != f, fold == f
        m = fit(x[tr], y[tr], rng, args.hidden, args.l2, args.steps)
        acc_l.append(float(((m.prob(x[te]) > m.threshold) == (y[te] > 0.5)).mean()))
        acc_r.append(float(((rule[te] > 0.5) == (y[te] > 0.5)).mean()))
    return round(float(np.mean(acc_l)), 4), round(float(np.mean(acc_r)), 4)


def fit_record(script: str, argv: list[str] | None, args: argparse.Namespace, split_n: dict,
               t0: float) -> dict:
    """The model's record: its command (less ``--cache``: a cache of the same samples does
    not change the fit), split, sample counts and settings; the caller adds its scores."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--cache" in argv:
        k = argv.index("--cache")
        del argv[k:k + 2]
    return {"command": f"python benchmarks/{script} " + " ".join(argv),
            "split": "tune" + ("" if args.half is None else f" (half {args.half})"),
            **split_n, "hidden": args.hidden, "l2": args.l2, "steps": args.steps,
            "seed": args.seed, "wall_s": round(time.time() - t0, 1)}


def write_model(path: str, model: PairingModel, meta: dict,
                names: tuple[str, ...] = FEATURES) -> None:
    out = PairingModel(model.mean, model.scale, model.w1, model.b1, model.w2, model.b2,
                       model.threshold, meta, names)
    Path(path).write_text(json.dumps(out.to_json(), indent=1) + "\n", encoding="utf-8")
    print(json.dumps(meta))


def main(argv: list[str] | None = None) -> int:
    args = fit_parser(__doc__.splitlines()[0], 32, "junctions", "corners=learned"
                      ).parse_args(argv)
    t0 = time.time()
    d = samples(args, collect)
    x, y, grp, rule = d["x"], d["y"], d["g"], d["r"]
    rng = np.random.default_rng(args.seed)
    acc, acc_rule = cv_accuracy(x, y, rule, fold_of(args, grp), args, rng)
    model = fit(x, y, rng, args.hidden, args.l2, args.steps)
    meta = fit_record("fit_pairing.py", argv, args, {
        "pairs": int(len(y)), "positive": int(y.sum()), "drawings": int(grp.max() + 1)}, t0)
    meta.update(cv_pair_accuracy=acc, cv_rule_pair_accuracy=acc_rule)
    write_model(args.out, model, meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
