"""Stroke order (thesis §3.1, §3.6): which stroke next, and which way round, to cut pen-up travel.

Three methods:

- ``"preorder"``: the thesis's baseline (Fig 3.2): top→down, left→right roots, depth-first
  through the stroke graph with a branch list.
- ``"ce"``: the Cross-Entropy method exactly as in the thesis (N = 1000, ρ = 0.05, α = 0.8),
  over the asymmetric end→start distance of Eqn 3.6 (squared, as printed, by default).
- ``"best"`` (default): the order as an asymmetric TSP path over stroke ends — greedy start,
  then local search (Or-opt segment moves, and with reversal allowed 2-opt and optimal
  orientation by dynamic programming), iterated with double-bridge kicks within a kick budget
  (a count, not a clock: the same input and seed give the same order on any machine).

Pen-up travel is always reported as the plain (not squared) distance, in px.
The tour is an open path: the pen starts at the first stroke and stops after the last.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from planners.types import DrawingPlan, Stroke
from robodraw_core.errors import ConfigError

METHODS = ("preorder", "ce", "best")


@dataclass(frozen=True)
class OrderConfig:
    """Settings of the order solvers."""

    ce_samples: int = field(default=1000, metadata={"range": (10, 1_000_000)})
    ce_rho: float = field(default=0.05, metadata={"range": (0.001, 1.0)})
    ce_alpha: float = field(default=0.8, metadata={"range": (0.0, 1.0)})
    ce_max_iter: int = field(default=300, metadata={"range": (1, 100_000)})
    ce_patience: int = field(default=5, metadata={"range": (1, 1000)})
    """CE stops when the elite threshold γ has not improved for this many iterations."""
    ce_distance: Literal["squared", "plain"] = "squared"
    """Eqn 3.6 as printed (squared) or the plain distance the pen travels."""
    kicks_per_stroke: float = field(default=16.0, metadata={"range": (0.0, 100_000.0)})
    """Kick budget of the ``best`` solver's iterated local search: this × strokes double-bridge
    kicks (at most ``max_kicks``). A count, not a clock, so that the same input and seed give
    the same order on any machine under any load."""
    max_kicks: int = field(default=100_000, metadata={"range": (0, 10_000_000)})
    time_budget_s: float | None = field(default=None, metadata={"range": (0.0, 3600.0)})
    """Optional wall-clock safety cap (off by default). When it ends the search before the kick
    budget, the result depends on the machine: ``meta["order"]["time_capped"]`` says so."""
    max_stall_kicks: int = field(default=3000, metadata={"range": (1, 10_000_000)})
    stall_kicks_per_stroke: int = field(default=8, metadata={"range": (1, 100_000)})
    """After min(max_stall_kicks, this × strokes) kicks without improvement, restart from the
    best tour shaken by a few global double bridges (until the kick budget is spent)."""
    restarts_without_gain: int = field(default=3, metadata={"range": (0, 1_000_000)})
    """Stop early after this many restarts in a row that did not improve the best tour."""
    neighbours: int = field(default=24, metadata={"range": (1, 1000)})
    """Candidate list size of the local search (nearest stroke ends)."""


# ---------------------------------------------------------------------------------------
# geometry of a candidate order
# ---------------------------------------------------------------------------------------

def _ends(strokes: list[Stroke]) -> tuple[np.ndarray, np.ndarray]:
    s = np.array([st.start for st in strokes], dtype=np.float64).reshape(-1, 2)
    e = np.array([st.end for st in strokes], dtype=np.float64).reshape(-1, 2)
    return s, e


def path_cost(starts: np.ndarray, ends: np.ndarray, order: np.ndarray, flip: np.ndarray | None = None,
              squared: bool = False) -> float:
    """Pen-up travel of visiting strokes in ``order`` (flip[k] = drawn reversed)."""
    order = np.asarray(order, dtype=np.int64)
    if len(order) < 2:
        return 0.0
    flip = np.zeros(len(order), bool) if flip is None else np.asarray(flip, bool)
    ins = np.where(flip[:, None], ends[order], starts[order])
    outs = np.where(flip[:, None], starts[order], ends[order])
    d2 = ((outs[:-1] - ins[1:]) ** 2).sum(axis=1)
    return float(d2.sum() if squared else np.sqrt(d2).sum())


def _cdist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a[:, None, :] - b[None, :, :]
    return np.sqrt((d * d).sum(axis=2))


# ---------------------------------------------------------------------------------------
# the best solver: ATSP path, greedy + Or-opt (+2-opt/orientation DP) + double-bridge ILS
# ---------------------------------------------------------------------------------------

def _orient_dp(starts: np.ndarray, ends: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Optimal orientation of every stroke for a fixed order (2-state dynamic programme)."""
    n = len(order)
    if n == 0:
        return np.zeros(0, bool)
    pin = np.stack([starts[order], ends[order]], axis=1)  # entry point for flip = 0 / 1
    pout = np.stack([ends[order], starts[order]], axis=1)  # exit point for flip = 0 / 1
    cost = np.zeros(2)
    back = np.zeros((n, 2), dtype=np.int64)
    for k in range(1, n):
        # trans[a, b]: from stroke k-1 in state a to stroke k in state b
        trans = np.linalg.norm(pout[k - 1][:, None, :] - pin[k][None, :, :], axis=2)
        tot = cost[:, None] + trans
        back[k] = np.argmin(tot, axis=0)
        cost = tot.min(axis=0)
    flip = np.zeros(n, bool)
    s = int(np.argmin(cost))
    for k in range(n - 1, -1, -1):
        flip[k] = bool(s)
        s = int(back[k, s])
    return flip


def _greedy(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool, first: int) -> tuple[np.ndarray, np.ndarray]:
    n = len(starts)
    left = np.ones(n, bool)
    order = [first]
    flip = [False]
    left[first] = False
    cur = ends[first]
    for _ in range(n - 1):
        idx = np.nonzero(left)[0]
        ds = np.linalg.norm(starts[idx] - cur, axis=1)
        if allow_reverse:
            de = np.linalg.norm(ends[idx] - cur, axis=1)
            ks, ke = int(np.argmin(ds)), int(np.argmin(de))
            if de[ke] < ds[ks]:
                j, f = int(idx[ke]), True
            else:
                j, f = int(idx[ks]), False
        else:
            j, f = int(idx[int(np.argmin(ds))]), False
        order.append(j)
        flip.append(f)
        left[j] = False
        cur = starts[j] if f else ends[j]
    return np.array(order, np.int64), np.array(flip, bool)


class _Tour:
    """A cyclic tour over node 0 (the depot: pen off the sheet, free start and end) and the
    strokes 1..n, each with a flip bit. Local search by reversal-free 3-opt "segment
    insertion" (which contains Or-opt) from neighbour lists with don't-look bits; with
    reversal allowed also 2-opt segment reversal and single-stroke flips.
    """

    def __init__(self, starts: np.ndarray, ends: np.ndarray, allow_reverse: bool, k: int) -> None:
        n = len(starts)
        self.n, self.m = n, n + 1
        self.allow_reverse = allow_reverse
        z = np.zeros((n + 1, n + 1))

        def mat(a: np.ndarray, b: np.ndarray) -> list[list[float]]:
            out = z.copy()
            out[1:, 1:] = _cdist(a, b)
            return out.tolist()

        # d(a, b) = M[flip_a][flip_b][a][b]: from the exit of a to the entry of b
        self.M = [[mat(ends, starts), mat(ends, ends)], [mat(starts, starts), mat(starts, ends)]]
        base = _cdist(ends, starts)
        if allow_reverse:
            base = np.minimum.reduce([base, _cdist(ends, ends), _cdist(starts, starts),
                                      _cdist(starts, ends)])
        np.fill_diagonal(base, np.inf)
        kk = min(k, n - 1)
        nb = np.argsort(base, axis=1)[:, :kk] + 1
        self.N: list[list[int]] = [[]] + [[0] + row.tolist() for row in nb]
        # first-stroke candidates: strokes whose start is far from every other stroke's end
        inc = base.min(axis=0) if n > 1 else np.zeros(n)
        self.N[0] = (np.argsort(-inc)[:kk] + 1).tolist()
        self.tour: list[int] = []
        self.pos: list[int] = []
        self.flip: list[bool] = [False] * (n + 1)
        self.dirty = (0, n + 1)

    def set(self, order: np.ndarray, flip: np.ndarray) -> None:
        self.tour = [0] + [int(x) + 1 for x in order]
        self.flip = [False] + [bool(x) for x in flip]
        self._index()

    def _index(self, lo: int = 0, hi: int | None = None) -> None:
        """Refresh positions of tour[lo:hi] (all by default) and widen the dirty range."""
        hi = self.m if hi is None else hi
        if lo == 0 and hi == self.m:
            pos = [0] * self.m
            for i, x in enumerate(self.tour):
                pos[x] = i
            self.pos = pos
        else:
            pos, tour = self.pos, self.tour
            for i in range(lo, hi):
                pos[tour[i]] = i
        self.dirty = (min(self.dirty[0], lo), max(self.dirty[1], hi))

    def restore(self, tour: list[int], flip: list[bool]) -> None:
        """Go back to a saved tour that differs from the current one only in the dirty range."""
        lo, hi = self.dirty
        self.tour = list(tour)
        self.flip = list(flip)
        pos = self.pos
        for i in range(lo, hi):
            pos[tour[i]] = i
        self.dirty = (self.m, 0)

    def d(self, a: int, b: int) -> float:
        return self.M[self.flip[a]][self.flip[b]][a][b]

    def cost(self) -> float:
        t = self.tour
        return sum(self.d(t[i], t[i + 1]) for i in range(self.m - 1)) + self.d(t[-1], t[0])

    def succ(self, x: int) -> int:
        return self.tour[(self.pos[x] + 1) % self.m]

    def pred(self, x: int) -> int:
        return self.tour[self.pos[x] - 1]

    def rel(self, a: int, x: int) -> int:
        return (self.pos[x] - self.pos[a]) % self.m

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        i = self.pos[0]
        t = self.tour[i + 1:] + self.tour[:i]
        return np.array([x - 1 for x in t], np.int64), np.array([self.flip[x] for x in t], bool)

    # --- moves --------------------------------------------------------------------------
    def _try_or3(self, a: int) -> list[int] | None:
        """Reversal-free 3-opt: a→a1 … b→b1 … c→c1 becomes a→b1 … c→a1 … b→c1."""
        if not self.allow_reverse:
            return self._try_or3_fixed(a)
        d, m = self.d, self.m
        a1 = self.succ(a)
        daa = d(a, a1)
        for b1 in self.N[a]:
            g1 = daa - d(a, b1)
            if g1 <= 1e-9 or b1 in (a1, a):
                continue
            b = self.pred(b1)
            rb1 = self.rel(a, b1)
            g1b = g1 + d(b, b1)
            for c1 in self.N[b]:
                g2 = g1b - d(b, c1)
                if g2 <= 1e-9:
                    continue
                rc1 = m if c1 == a else self.rel(a, c1)
                if rc1 <= rb1:
                    continue
                c = self.pred(c1)
                if g2 + d(c, c1) - d(c, a1) > 1e-7:
                    return self._apply_or3(a, a1, b, b1, c, c1, rb1, rc1)
        return None

    def _try_or3_fixed(self, a: int) -> list[int] | None:
        """The same move with fixed directions: one distance matrix, sorted candidate lists."""
        D, m, pos, tour, N = self.M[0][0], self.m, self.pos, self.tour, self.N
        pa = pos[a]
        a1 = tour[(pa + 1) % m]
        Da = D[a]
        daa = Da[a1]
        for b1 in N[a]:
            g1 = daa - Da[b1]
            if g1 <= 1e-9:
                break
            if b1 in (a1, a):
                continue
            pb1 = pos[b1]
            b = tour[pb1 - 1]
            rb1 = (pb1 - pa) % m
            Db = D[b]
            g1b = g1 + Db[b1]
            for c1 in N[b]:
                g2 = g1b - Db[c1]
                if g2 <= 1e-9:
                    break
                rc1 = m if c1 == a else (pos[c1] - pa) % m
                if rc1 <= rb1:
                    continue
                c = tour[pos[c1] - 1]
                if g2 + D[c][c1] - D[c][a1] > 1e-7:
                    return self._apply_or3(a, a1, b, b1, c, c1, rb1, rc1)
        return None

    def _apply_or3(self, a: int, a1: int, b: int, b1: int, c: int, c1: int,
                   rb1: int, rc1: int) -> list[int]:
        i = self.pos[a]
        if i + rc1 <= self.m:  # both segments lie inside the array: swap them in place
            t = self.tour
            t[i + 1:i + rc1] = t[i + rb1:i + rc1] + t[i + 1:i + rb1]
            self._index(i + 1, i + rc1)
        else:
            t = self.tour[i:] + self.tour[:i]
            self.tour = [a] + t[rb1:rc1] + t[1:rb1] + t[rc1:]
            self._index()
        return [a, a1, b, b1, c, c1]

    def _try_2opt(self, a: int) -> list[int] | None:
        a1 = self.succ(a)
        daa = self.d(a, a1)
        for b in self.N[a]:
            if b == a:
                continue
            rb = self.rel(a, b)
            if rb < 1:
                continue
            b1 = self.succ(b)
            if b1 == a:
                continue
            old = daa + self.d(b, b1)
            # after reversing a1..b: a -> rev(b), rev(a1) -> b1
            fb, fa1 = self.flip[b], self.flip[a1]
            self.flip[b] = not fb
            new1 = self.d(a, b)
            self.flip[b] = fb
            self.flip[a1] = not fa1
            new2 = self.d(a1, b1)
            self.flip[a1] = fa1
            if b == a1:
                self.flip[b] = not fb
                new1, new2 = self.d(a, b), self.d(b, b1)
                self.flip[b] = fb
            if old - new1 - new2 > 1e-7:
                i = self.pos[a]
                t = self.tour[i:] + self.tour[:i]
                seg = t[1:rb + 1][::-1]
                for x in seg:
                    self.flip[x] = not self.flip[x]
                self.tour = [a] + seg + t[rb + 1:]
                self._index()
                return [a, a1, b, b1]
        return None

    def local_search(self, queue: list[int]) -> None:
        active = [False] * self.m
        for x in queue:
            active[x] = True
        q = list(dict.fromkeys(queue))
        while q:
            a = q.pop()
            active[a] = False
            touched = self._try_or3(a)
            if touched is None and self.allow_reverse:
                touched = self._try_2opt(a)
            if touched is None:
                touched = self._try_or3(self.pred(a))
            if touched is not None:
                for x in touched:
                    if not active[x]:
                        active[x] = True
                        q.append(x)
                if not active[a]:
                    active[a] = True
                    q.append(a)

    def double_bridge(self, rng: np.random.Generator, span: int = 30) -> list[int]:
        """Segment-swap kick A B C D → A C B D, local: B and C at most ``span`` long each."""
        m = self.m
        if m - 1 <= 3 * span:
            p1, p2, p3 = (int(x) for x in np.sort(rng.choice(np.arange(1, m), size=3, replace=False)))
        else:
            p1 = int(rng.integers(1, m - 2))
            p2 = min(m - 2, p1 + int(rng.integers(1, span + 1)))
            p3 = min(m - 1, p2 + int(rng.integers(1, span + 1)))
            if not p1 < p2 < p3:
                p1, p2, p3 = m - 3, m - 2, m - 1
        t = list(self.tour)
        self.tour[p1:p3] = t[p2:p3] + t[p1:p2]
        self._index(p1, p3)
        return [t[p1 - 1], t[p1], t[p2 - 1], t[p2], t[p3 - 1], t[p3 % m], t[0], t[-1]]


def solve_best(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool = True,
               rng: np.random.Generator | None = None,
               config: OrderConfig | None = None,
               stats: dict[str, float | int | bool] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Order and flips minimising plain pen-up travel (open ATSP path over stroke ends).

    Greedy nearest-neighbour start, local search, then iterated local search with
    double-bridge kicks (accepting only improvements) until the kick budget
    (``kicks_per_stroke`` × strokes, at most ``max_kicks``) is spent or
    ``restarts_without_gain`` restarts in a row found nothing better. Everything it does is
    counted, never timed, so the result depends only on the input, the settings and ``rng``
    (unless the optional ``time_budget_s`` cap is set and hit). ``stats``, when given, receives
    the kicks made and whether the time cap ended the search.
    """
    cfg = config or OrderConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    n = len(starts)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, bool)
    if n == 1:
        return np.zeros(1, np.int64), np.zeros(1, bool)
    t0 = time.perf_counter()
    tour = _Tour(starts, ends, allow_reverse, cfg.neighbours)
    best_o, best_f, best_c = None, None, np.inf
    firsts = {int(np.argmin(starts[:, 1] * 1e6 + starts[:, 0]))}
    firsts |= {int(x) for x in rng.choice(n, size=min(n, 3), replace=False)}
    for f0 in sorted(firsts):
        o, fl = _greedy(starts, ends, allow_reverse, f0)
        c = path_cost(starts, ends, o, fl)
        if c < best_c:
            best_o, best_f, best_c = o, fl, c
    tour.set(best_o, best_f)
    tour.local_search(list(range(tour.m)))
    if allow_reverse:
        o, _ = tour.result()
        tour.set(o, _orient_dp(starts, ends, o))
        tour.local_search(list(range(tour.m)))
    best_c = tour.cost()
    best_t, best_fl = list(tour.tour), list(tour.flip)
    stall = 0
    glob_c, glob_t, glob_f = best_c, list(best_t), list(best_fl)
    stall_limit = min(cfg.max_stall_kicks, cfg.stall_kicks_per_stroke * n)
    fruitless = 0
    budget = min(cfg.max_kicks, int(round(cfg.kicks_per_stroke * n)))
    kicks, capped = 0, False
    if n >= 8:
        while kicks < budget:
            if cfg.time_budget_s is not None and time.perf_counter() - t0 > cfg.time_budget_s:
                capped = True
                break
            kicks += 1
            if stall >= stall_limit:
                # this basin is exhausted: restart from the best tour, shaken by global kicks
                if fruitless >= cfg.restarts_without_gain:
                    break
                fruitless += 1
                tour.restore(glob_t, glob_f)
                tour._index()
                for _k in range(max(3, n // 20)):
                    tour.double_bridge(rng, span=tour.m)
                tour.local_search(list(range(tour.m)))
                best_c, best_t, best_fl, stall = tour.cost(), list(tour.tour), list(tour.flip), 0
                continue
            tour.dirty = (tour.m, 0)
            touched = tour.double_bridge(rng)
            tour.local_search(touched)
            lo, hi = tour.dirty
            if lo > 0 and hi < tour.m:  # only the dirty range changed: compare its edges
                t, tb = tour.tour, best_t
                a0, a1 = lo - 1, hi
                c_new = sum(tour.d(t[i], t[i + 1]) for i in range(a0, a1))
                fl = tour.flip
                tour.flip = best_fl
                c_old = sum(tour.d(tb[i], tb[i + 1]) for i in range(a0, a1))
                tour.flip = fl
                c = best_c + c_new - c_old
            else:
                c = tour.cost()
            if c < best_c - 1e-9:
                best_c, best_t, best_fl, stall = tour.cost(), list(tour.tour), list(tour.flip), 0
                if best_c < glob_c - 1e-9:
                    glob_c, glob_t, glob_f = best_c, list(best_t), list(best_fl)
                    fruitless = 0
            else:
                tour.restore(best_t, best_fl)
                stall += 1
        best_c, best_t, best_fl = glob_c, glob_t, glob_f
    else:  # tiny: exhaustive over orders (and orientations by DP)
        import itertools
        for perm in itertools.permutations(range(n)):
            o = np.array(perm, np.int64)
            fl = _orient_dp(starts, ends, o) if allow_reverse else np.zeros(n, bool)
            c = path_cost(starts, ends, o, fl)
            if c < best_c - 1e-9:
                best_c = c
                tour.set(o, fl)
                best_t, best_fl = list(tour.tour), list(tour.flip)
    if stats is not None:
        stats.update({"kicks": kicks, "kick_budget": budget, "time_capped": capped})
    tour.tour, tour.flip = best_t, best_fl
    tour._index()
    o, fl = tour.result()
    if allow_reverse:
        f2 = _orient_dp(starts, ends, o)
        if path_cost(starts, ends, o, f2) < path_cost(starts, ends, o, fl):
            fl = f2
    return o, fl


# ---------------------------------------------------------------------------------------
# the Cross-Entropy method (thesis §3.6)
# ---------------------------------------------------------------------------------------

def solve_ce(starts: np.ndarray, ends: np.ndarray, rng: np.random.Generator | None = None,
             config: OrderConfig | None = None) -> tuple[np.ndarray, dict[str, float]]:
    """CE over strokes in their given direction; node 0 of the chain is a free depot.

    Each iteration samples ``ce_samples`` tours from a transition matrix P, keeps the best
    ρ-fraction, and smooths P toward their transition frequencies with α.
    """
    cfg = config or OrderConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    n = len(starts)
    if n <= 1:
        return np.arange(n, dtype=np.int64), {"iterations": 0}
    m = n + 1  # node 0 = depot (pen off the sheet), nodes 1..n = strokes
    d = np.zeros((m, m))
    diff = ends[:, None, :] - starts[None, :, :]
    d2 = (diff ** 2).sum(axis=2)
    d[1:, 1:] = d2 if cfg.ce_distance == "squared" else np.sqrt(d2)
    np.fill_diagonal(d, 0.0)
    p = np.full((m, m), 1.0 / (m - 1))
    np.fill_diagonal(p, 0.0)
    ns = cfg.ce_samples
    n_elite = max(1, int(np.ceil(cfg.ce_rho * ns)))
    best_tour, best_cost = None, np.inf
    gamma_hist: list[float] = []
    it = 0
    while it < cfg.ce_max_iter:
        it += 1
        tours = np.zeros((ns, m), dtype=np.int64)
        unvisited = np.ones((ns, m), dtype=bool)
        unvisited[:, 0] = False
        cur = np.zeros(ns, dtype=np.int64)
        rows = np.arange(ns)
        for step in range(1, m):
            w = p[cur] * unvisited
            tot = w.sum(axis=1, keepdims=True)
            zero = tot[:, 0] <= 0
            if zero.any():  # numerically dead rows: uniform over what is left
                w[zero] = unvisited[zero]
                tot[zero] = w[zero].sum(axis=1, keepdims=True)
            cdf = np.cumsum(w / tot, axis=1)
            u = rng.random((ns, 1))
            nxt = np.minimum((cdf < u).sum(axis=1), m - 1)
            # guard against rounding picking a visited node
            bad = ~unvisited[rows, nxt]
            if bad.any():
                nxt[bad] = np.argmax(unvisited[bad], axis=1)
            tours[:, step] = nxt
            unvisited[rows, nxt] = False
            cur = nxt
        costs = d[tours[:, :-1], tours[:, 1:]].sum(axis=1) + d[tours[:, -1], 0]
        elite = np.argsort(costs, kind="stable")[:n_elite]
        gamma = float(costs[elite[-1]])
        if costs[elite[0]] < best_cost:
            best_cost = float(costs[elite[0]])
            best_tour = tours[elite[0]].copy()
        freq = np.zeros((m, m))
        et = tours[elite]
        np.add.at(freq, (et[:, :-1].ravel(), et[:, 1:].ravel()), 1.0)
        np.add.at(freq, (et[:, -1], np.zeros(n_elite, np.int64)), 1.0)
        freq /= n_elite
        p = cfg.ce_alpha * freq + (1.0 - cfg.ce_alpha) * p
        gamma_hist.append(gamma)
        if len(gamma_hist) > cfg.ce_patience and \
                min(gamma_hist[-cfg.ce_patience:]) >= min(gamma_hist[:-cfg.ce_patience]) - 1e-12:
            break
    assert best_tour is not None
    order = best_tour[1:] - 1
    return order.astype(np.int64), {"iterations": it, "objective": best_cost}


# ---------------------------------------------------------------------------------------
# preorder traversal baseline (thesis Fig 3.2)
# ---------------------------------------------------------------------------------------

def solve_preorder(plan: DrawingPlan, allow_reverse: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Depth-first traversal of the stroke graph from the top-left free end (thesis §3.1).

    From a root, draw a stroke; at its far node push the node to the head of the branch
    list and continue with an undrawn stroke there; when none is left, resume at the head of
    the branch list; when the list is empty, start again at the top-left undrawn stroke.
    """
    strokes = plan.strokes
    n = len(strokes)
    at: dict[int, list[tuple[int, str]]] = {}
    for k, s in enumerate(strokes):
        for which, nid in (("start", s.start_node), ("end", s.end_node)):
            if nid is not None:
                at.setdefault(nid, []).append((k, which))
    drawn = np.zeros(n, bool)
    order: list[int] = []
    flip: list[bool] = []

    def key(k: int) -> tuple[float, float]:
        s = strokes[k]
        p = s.start if not allow_reverse else min((s.start, s.end), key=lambda q: (q[1], q[0]))
        return (float(p[1]), float(p[0]))

    def draw(k: int, from_end: bool) -> int | None:
        drawn[k] = True
        order.append(k)
        flip.append(from_end)
        s = strokes[k]
        return s.start_node if from_end else s.end_node

    branch: list[int] = []
    while not drawn.all():
        left = [k for k in range(n) if not drawn[k]]
        root = min(left, key=key)
        s = strokes[root]
        from_end = allow_reverse and (s.end[1], s.end[0]) < (s.start[1], s.start[0])
        node = draw(root, from_end)
        while True:
            nxt = None
            if node is not None:
                branch.insert(0, node)
            while branch:
                head = branch[0]
                cands = [(k, w) for k, w in at.get(head, []) if not drawn[k]
                         and (allow_reverse or w == "start")]
                if cands:
                    nxt = min(cands, key=lambda kw: key(kw[0]))
                    break
                branch.pop(0)  # every way out of this node has been visited
            if nxt is None:
                break
            k, w = nxt
            node = draw(k, w == "end")
    return np.array(order, np.int64), np.array(flip, bool)


def _rotate_closed(strokes: list[Stroke]) -> list[Stroke]:
    """Start each closed stroke where it is nearest to the previous and next pen positions.

    A closed loop can be drawn from any of its points; the solvers saw its first point only.
    """
    out = list(strokes)
    for k, s in enumerate(out):
        if not s.closed or len(s.points) < 4 or not np.allclose(s.points[0], s.points[-1]):
            continue
        core = s.points[:-1]
        cost = np.zeros(len(core))
        if k > 0:
            cost += np.linalg.norm(core - out[k - 1].end, axis=1)
        if k + 1 < len(out):
            cost += np.linalg.norm(core - out[k + 1].start, axis=1)
        i = int(np.argmin(cost))
        if i == 0:
            continue

        def roll(a: np.ndarray | None, i: int = i) -> np.ndarray | None:
            if a is None:
                return None
            a = np.asarray(a)
            return np.concatenate([a[i:-1], a[:i + 1]])

        z = s.z_mm if np.isscalar(s.z_mm) else roll(np.asarray(s.z_mm))
        out[k] = Stroke(id=s.id, points=roll(s.points), z_mm=z, rotation_deg=roll(s.rotation_deg),
                        pitch_deg=roll(s.pitch_deg), start_node=s.start_node, end_node=s.end_node,
                        closed=True, width_px=s.width_px)
    return out


# ---------------------------------------------------------------------------------------
# public entry point
# ---------------------------------------------------------------------------------------

def order_strokes(plan: DrawingPlan, method: str = "best", allow_reverse: bool = True,
                  rng: np.random.Generator | None = None,
                  config: OrderConfig | None = None) -> DrawingPlan:
    """A new plan with the strokes in execution order (reversed ones via ``Stroke.reversed``).

    Node ``ends`` are rewritten so that each still names the stroke end that lies there.
    ``meta["order"]`` records the method, the pen-up travel before/after (px and mm) and time.
    """
    if method not in METHODS:
        raise ConfigError(f"order method: expected one of {list(METHODS)}, got {method!r}")
    cfg = config or OrderConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    t0 = time.perf_counter()
    strokes = plan.strokes
    starts, ends = _ends(strokes) if strokes else (np.zeros((0, 2)), np.zeros((0, 2)))
    info: dict[str, float | str | int] = {}
    if method == "preorder":
        order, flip = solve_preorder(plan, allow_reverse)
    elif method == "ce":
        order, ce_info = solve_ce(starts, ends, rng, cfg)
        info.update({f"ce_{k}": v for k, v in ce_info.items()})
        flip = _orient_dp(starts, ends, order) if allow_reverse else np.zeros(len(order), bool)
    else:
        st: dict[str, float | int | bool] = {}
        order, flip = solve_best(starts, ends, allow_reverse, rng, cfg, stats=st)
        info.update({"kicks": int(st.get("kicks", 0)), "kick_budget": int(st.get("kick_budget", 0))})
        if st.get("time_capped"):
            info["time_capped"] = 1
    new_strokes = [strokes[k].reversed() if f else strokes[k] for k, f in zip(order, flip)]
    new_strokes = _rotate_closed(new_strokes)
    flipped = {strokes[k].id for k, f in zip(order, flip) if f}
    out = plan.copy()
    out.strokes = [s for s in new_strokes]
    swap = {"start": "end", "end": "start"}
    for j in out.junctions:
        j.ends = [(sid, swap[w] if sid in flipped else w) for sid, w in j.ends]
    out.elongation_px = {(sid, swap[w] if sid in flipped else w): v
                         for (sid, w), v in plan.elongation_px.items()}
    before = plan.pen_up_px()
    after = out.pen_up_px()
    out.meta = dict(plan.meta)
    out.meta["order"] = {
        "method": method, "allow_reverse": allow_reverse, "reversed": len(flipped),
        "pen_up_px_before": round(before, 3), "pen_up_px": round(after, 3),
        "pen_up_mm": round(after / plan.px_per_mm, 3),
        "seconds": round(time.perf_counter() - t0, 4), **info,
    }
    return out
