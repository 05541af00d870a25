"""The thesis's GA homography refinement (§4.3), faithful and vectorised.

Genes are the 8 displacements ΔP of the 4 roughly picked points (Fig 4.6), binary coded at
resolution ``d_r`` over ``[d_min, d_max]`` (l_bit = 8·⌈log2((d_max − d_min)/d_r + 1)⌉), with the
operators of the Sheffield GA toolbox the thesis cites: linear ranking with pressure PRS
(Eqn 4.5), stochastic universal sampling of ``p_s``·N_ind parents, one-point crossover ``p_c``,
bit-flip mutation ``0.7 / l_bit``, fitness-based reinsertion (offspring replace the worst).

The thesis evaluated each individual by warping the whole image (45–60 min in MATLAB). Here a
whole generation is evaluated at once by mapping *ink pixels only*: executed ink that lands off
the original's ink (O_r, weighted by the homography's area change) and original ink whose
pre-image is not executed ink (R_o). The default objective is O_r + R_o, which cannot be won by
shrinking the drawing into the original's strokes; ``objective="thesis"`` is Eqn 4.3's O_r;
``"chamfer"`` is a symmetric truncated distance (a smoother landscape, for experiments).

Defaults depart from the thesis in two configurable ways, both because one thesis run from
±20 px corners stops at ~0.1–0.2 of the initial objective on thin lines: genes are Gray coded
(no Hamming cliffs), and ``extra_stages`` finer runs follow around the best individual.
Two independent first runs are made and the better one continues (``first_runs``).
``gray_code=False, first_runs=1, extra_stages=0`` is the thesis exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from robodraw_core.errors import ConfigError, InputError
from robodraw_env.vision.dlt import dlt_homography_batch


@dataclass(frozen=True)
class GAConfig:
    """Thesis Result 1 defaults (580×580): d_r 0.5 px, ±20 px, N_ind 60, N_gen 80, p_c 0.7."""

    d_r: float = field(default=0.5, metadata={"range": (0.01, 10.0)})
    d_min: float = field(default=-20.0, metadata={"range": (-200.0, 0.0)})
    d_max: float = field(default=20.0, metadata={"range": (0.0, 200.0)})
    n_ind: int = field(default=60, metadata={"range": (4, 1000)})
    n_gen: int = field(default=80, metadata={"range": (1, 10000)})
    prs: float = field(default=2.0, metadata={"range": (1.1, 2.0)})
    p_s: float = field(default=0.9, metadata={"range": (0.05, 1.0)})
    p_c: float = field(default=0.7, metadata={"range": (0.0, 1.0)})
    mutation_scale: float = field(default=0.7, metadata={"range": (0.0, 10.0)})  # p_m = this / l_bit
    seed_start: bool = True  # put ΔP ≈ 0 (the rough points themselves) into the first population
    max_points: int = field(default=8000, metadata={"range": (100, 10_000_000)})
    gray_code: bool = True  # Sheffield bs2rv option: Gray-coded genes (no Hamming cliffs)
    # Our addition (0 = the thesis): after the first run, ``extra_stages`` more runs
    # centred on the best ΔP so far, each with range and d_r divided by ``stage_shrink`` and
    # half the generations. One GA run at d_r = 0.5 px stops short of sub-pixel alignment.
    extra_stages: int = field(default=4, metadata={"range": (0, 10)})
    first_runs: int = field(default=2, metadata={"range": (1, 20)})  # independent thesis runs; best kept
    stage_shrink: float = field(default=2.5, metadata={"range": (1.5, 100.0)})

    @property
    def bits_per_gene(self) -> int:
        return int(math.ceil(math.log2((self.d_max - self.d_min) / self.d_r + 1)))

    @property
    def l_bit(self) -> int:
        return 8 * self.bits_per_gene

    @property
    def p_m(self) -> float:
        return self.mutation_scale / self.l_bit


@dataclass
class GAResult:
    H: np.ndarray  # captured -> reference
    delta: np.ndarray  # (4, 2) displacement of the rough points
    cost: float  # objective of H (GA estimate)
    initial_cost: float  # objective of the rough points (ΔP = 0)
    history: np.ndarray  # best objective after each generation (non-increasing)
    evaluations: int


OBJECTIVES = ("symmetric", "thesis", "chamfer")


class InkObjective:
    """O_r, R_o of many homographies at once, from ink pixel lists (see module docstring)."""

    def __init__(self, captured_ink: np.ndarray, reference_ink: np.ndarray, rng: np.random.Generator,
                 max_points: int = 8000, objective: str = "symmetric",
                 truncate_px: float = 20.0) -> None:
        if objective not in OBJECTIVES:
            raise ConfigError(f"objective: expected one of {list(OBJECTIVES)}, got {objective!r}")
        self.objective = objective
        self.cap = np.ascontiguousarray(captured_ink, dtype=bool)
        self.ref = np.ascontiguousarray(reference_ink, dtype=bool)
        cy, cx = np.nonzero(self.cap)
        ry, rx = np.nonzero(self.ref)
        if len(rx) == 0:
            raise InputError("reference: no ink found; nothing to align to")
        if len(cx) == 0:
            raise InputError("captured: no ink found in the camera image")
        self.n_ref = len(rx)
        self.ref_code = (1 + self.ref).astype(np.uint8)
        self.cap_code = self.cap.astype(np.uint8)
        self.truncate_px = float(truncate_px)
        if objective == "chamfer":
            def dt(m: np.ndarray) -> np.ndarray:
                d = cv2.distanceTransform((~m).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
                return np.minimum(d, self.truncate_px).astype(np.float32)

            self.dt_ref, self.dt_cap = dt(self.ref), dt(self.cap)
        # a fixed subsample (an unbiased estimate of the counts), the same for every individual
        self.cap_pts, self.cap_w = self._sample(cx, cy, rng, max_points)
        self.ref_pts, self.ref_w = self._sample(rx, ry, rng, max_points)

    @staticmethod
    def _sample(x: np.ndarray, y: np.ndarray, rng: np.random.Generator, k: int) -> tuple[np.ndarray, float]:
        n = len(x)
        if n > k:
            idx = rng.choice(n, size=k, replace=False)
            x, y = x[idx], y[idx]
        return np.stack([x, y], 1).astype(np.float32), n / len(x)

    @staticmethod
    def _map(H: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points (N, 2) through every H (B, 3, 3): x, y, w arrays (B, N), float32."""
        Hf = H.astype(np.float32)
        x, y = pts[:, 0][None], pts[:, 1][None]
        X = Hf[:, 0, 0:1] * x + Hf[:, 0, 1:2] * y + Hf[:, 0, 2:3]
        Y = Hf[:, 1, 0:1] * x + Hf[:, 1, 1:2] * y + Hf[:, 1, 2:3]
        W = Hf[:, 2, 0:1] * x + Hf[:, 2, 1:2] * y + Hf[:, 2, 2:3]
        return X / W, Y / W, W

    @staticmethod
    def _lookup(mask: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(inside, value) of ``mask`` at the nearest pixels of (x, y)."""
        h, w = mask.shape
        xi = np.floor(x + 0.5).astype(np.int32)
        yi = np.floor(y + 0.5).astype(np.int32)
        inside = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
        idx = np.clip(yi, 0, h - 1) * w + np.clip(xi, 0, w - 1)
        return inside, mask.ravel()[idx] & inside

    def terms(self, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(O_r, R_o) for a batch of homographies ``H`` (B, 3, 3), captured → reference."""
        H = np.asarray(H, np.float64).reshape(-1, 3, 3)
        # O_r: executed ink mapped into the reference frame, off the original's ink, weighted by
        # the area one camera pixel covers there (|det H| / w³). The lookup is one nearest-pixel
        # remap of a code image: 0 outside the frame, 1 paper, 2 ink.
        x, y, w = self._map(H, self.cap_pts)
        code = cv2.remap(self.ref_code, x, y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=0)
        area = np.abs(np.linalg.det(H)).astype(np.float32)[:, None] / np.abs(w) ** 3
        O_r = ((code == 1) * area).sum(axis=1, dtype=np.float64) * self.cap_w
        # R_o: original ink whose pre-image in the camera is not executed ink
        x, y, _ = self._map(np.linalg.inv(H), self.ref_pts)
        covered = cv2.remap(self.cap_code, x, y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                            borderValue=0)
        R_o = (covered == 0).sum(axis=1) * self.ref_w
        return O_r, R_o

    def chamfer(self, H: np.ndarray) -> np.ndarray:
        """Symmetric truncated chamfer distance (px): executed ink → original, original → executed."""
        H = np.asarray(H, np.float64).reshape(-1, 3, 3)
        t = self.truncate_px
        x, y, _ = self._map(H, self.cap_pts)
        inside, _ = self._lookup(self.ref, x, y)
        h, w = self.ref.shape
        idx = np.clip(np.floor(y + 0.5).astype(np.int32), 0, h - 1) * w + np.clip(
            np.floor(x + 0.5).astype(np.int32), 0, w - 1)
        d1 = (self.dt_ref.ravel()[idx] * inside).sum(1) / np.maximum(inside.sum(1), 1)
        x, y, _ = self._map(np.linalg.inv(H), self.ref_pts)
        inside, _ = self._lookup(self.cap, x, y)
        h, w = self.cap.shape
        idx = np.clip(np.floor(y + 0.5).astype(np.int32), 0, h - 1) * w + np.clip(
            np.floor(x + 0.5).astype(np.int32), 0, w - 1)
        d2 = np.where(inside, self.dt_cap.ravel()[idx], t).mean(1)
        return d1 + d2

    def __call__(self, H: np.ndarray) -> np.ndarray:
        if self.objective == "chamfer":
            return self.chamfer(H)
        O_r, R_o = self.terms(H)
        return O_r if self.objective == "thesis" else O_r + R_o


def decode(chrom: np.ndarray, cfg: GAConfig) -> np.ndarray:
    """Binary chromosomes (B, l_bit) → displacements (B, 4, 2), linear over [d_min, d_max]."""
    b = cfg.bits_per_gene
    genes = chrom.reshape(len(chrom), 8, b)
    weights = 2 ** np.arange(b - 1, -1, -1)
    if cfg.gray_code:  # Gray → binary: each bit is the XOR of all bits above it
        genes = np.bitwise_xor.accumulate(genes, axis=2)
    k = genes @ weights
    d = cfg.d_min + (cfg.d_max - cfg.d_min) * k / (2 ** b - 1)
    return d.reshape(-1, 4, 2)


def ranking_fitness(obj: np.ndarray, prs: float) -> np.ndarray:
    """Eqn 4.5: F = 2 − PRS + 2(PRS − 1)(x − 1)/(N − 1), x = 1 for the worst, N for the best."""
    n = len(obj)
    order = np.argsort(-obj, kind="stable")  # worst (largest objective) first
    pos = np.empty(n)
    pos[order] = np.arange(1, n + 1)
    return 2 - prs + 2 * (prs - 1) * (pos - 1) / max(n - 1, 1)


def sus(fitness: np.ndarray, n_sel: int, rng: np.random.Generator) -> np.ndarray:
    """Stochastic universal sampling: ``n_sel`` indices with equally spaced pointers, shuffled."""
    cum = np.cumsum(fitness)
    step = cum[-1] / n_sel
    pointers = rng.uniform(0, step) + step * np.arange(n_sel)
    idx = np.searchsorted(cum, pointers, side="right")
    return rng.permutation(np.minimum(idx, len(fitness) - 1))


def one_point_crossover(chrom: np.ndarray, p_c: float, rng: np.random.Generator) -> np.ndarray:
    """Pairs consecutive rows; each pair swaps tails after a random cut with probability ``p_c``."""
    out = chrom.copy()
    n, L = out.shape
    for i in range(0, n - 1, 2):
        if rng.random() < p_c:
            cut = int(rng.integers(1, L))
            a = out[i, cut:].copy()
            out[i, cut:] = out[i + 1, cut:]
            out[i + 1, cut:] = a
    return out


def ga_refine_staged(rough_points: np.ndarray, ref_points: np.ndarray, objective: InkObjective,
                     cfg: GAConfig, rng: np.random.Generator) -> GAResult:
    """The thesis GA, then ``cfg.extra_stages`` finer runs around its best individual."""
    from dataclasses import replace

    P0 = np.asarray(rough_points, np.float64).reshape(4, 2)
    runs = [ga_refine(P0, ref_points, objective, cfg, rng) for _ in range(cfg.first_runs)]
    res = min(runs, key=lambda r: r.cost)
    history = [np.minimum.reduce([r.history for r in runs])]
    delta, evals = res.delta.copy(), sum(r.evaluations for r in runs)
    stage_cfg = cfg
    best = res
    for _ in range(cfg.extra_stages):
        f = cfg.stage_shrink
        stage_cfg = replace(stage_cfg, d_min=stage_cfg.d_min / f, d_max=stage_cfg.d_max / f,
                            d_r=stage_cfg.d_r / f, n_gen=max(1, stage_cfg.n_gen // 2),
                            seed_start=True)
        r = ga_refine(P0 + delta, ref_points, objective, stage_cfg, rng)
        evals += r.evaluations
        if r.cost <= best.cost:
            delta = delta + r.delta
            best = r
        history.append(np.minimum(r.history, history[-1][-1]))
    H = dlt_homography_batch((P0 + delta)[None], np.asarray(ref_points, float).reshape(4, 2))[0]
    return GAResult(H=H, delta=delta, cost=best.cost, initial_cost=res.initial_cost,
                    history=np.concatenate(history), evaluations=evals)


def ga_refine(rough_points: np.ndarray, ref_points: np.ndarray, objective: InkObjective,
              cfg: GAConfig, rng: np.random.Generator) -> GAResult:
    """Evolve ΔP so that H = DLT(rough_points + ΔP → ref_points) minimises ``objective``."""
    P0 = np.asarray(rough_points, np.float64).reshape(4, 2)
    Q = np.asarray(ref_points, np.float64).reshape(4, 2)
    if cfg.d_max <= cfg.d_min:
        raise ConfigError(f"ga: d_max ({cfg.d_max}) must exceed d_min ({cfg.d_min})")
    L = cfg.l_bit

    def evaluate(chrom: np.ndarray) -> np.ndarray:
        H = dlt_homography_batch(P0[None] + decode(chrom, cfg), Q)
        o = objective(H)
        return np.where(np.isfinite(o), o, np.inf)

    initial = float(objective(dlt_homography_batch(P0[None], Q))[0])
    chrom = rng.integers(0, 2, size=(cfg.n_ind, L), dtype=np.int64)
    if cfg.seed_start:
        b = cfg.bits_per_gene
        k = int(round(-cfg.d_min / (cfg.d_max - cfg.d_min) * (2 ** b - 1)))
        code = k ^ (k >> 1) if cfg.gray_code else k
        bits = [(code >> (b - 1 - i)) & 1 for i in range(b)]
        chrom[0] = np.tile(bits, 8)
    obj = evaluate(chrom)
    evals = cfg.n_ind
    n_sel = max(int(math.floor(cfg.n_ind * cfg.p_s + 0.5)), 2)
    history = np.empty(cfg.n_gen)
    for g in range(cfg.n_gen):
        fit = ranking_fitness(obj, cfg.prs)
        sel = chrom[sus(fit, n_sel, rng)]
        sel = one_point_crossover(sel, cfg.p_c, rng)
        flips = rng.random(sel.shape) < cfg.p_m
        sel = np.where(flips, 1 - sel, sel)
        obj_sel = evaluate(sel)
        evals += len(sel)
        # fitness-based reinsertion: offspring replace the worst parents
        worst = np.argsort(-obj, kind="stable")[:n_sel]
        chrom[worst] = sel
        obj[worst] = obj_sel
        history[g] = obj.min()
    best = int(np.argmin(obj))
    delta = decode(chrom[best:best + 1], cfg)[0]
    H = dlt_homography_batch((P0 + delta)[None], Q)[0]
    return GAResult(H=H, delta=delta, cost=float(obj[best]), initial_cost=initial,
                    history=history, evaluations=evals)
