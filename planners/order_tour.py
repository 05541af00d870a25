"""The ``best`` solver's tour and its moves: local search over an open path of strokes.

The open path is kept as a cycle through a depot node (pen off the sheet) whose distances are
zero, so the first and last stroke are free. Moves are found from nearest-neighbour candidate
lists with don't-look bits and applied in place, tracking which positions changed so that a
rejected kick can be undone without copying the whole tour.
"""

from __future__ import annotations

import numpy as np

from planners.order_travel import pairwise_distances


def travel_matrices(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(2, 2, n+1, n+1) travel ``M[flip_a, flip_b, a, b]`` from the exit of node a to the entry
    of node b; node 0 is the depot (all zeros). Shared by :class:`Tour` and the compiled solver
    (:mod:`planners.order_kernel`) so that both read the very same distances."""
    n = len(starts)
    out = np.zeros((2, 2, n + 1, n + 1))
    out[0, 0, 1:, 1:] = pairwise_distances(ends, starts)
    out[0, 1, 1:, 1:] = pairwise_distances(ends, ends)
    out[1, 0, 1:, 1:] = pairwise_distances(starts, starts)
    out[1, 1, 1:, 1:] = pairwise_distances(starts, ends)
    return out


def candidate_lists(M: np.ndarray, allow_reverse: bool, k: int) -> list[list[int]]:
    """Each node's candidate successors: the depot and the ``k`` nearest strokes (in their best
    orientation where reversal is allowed); the depot's: the strokes hardest to arrive at.
    ``M``: :func:`travel_matrices`."""
    n = M.shape[2] - 1
    base = M[0, 0, 1:, 1:].copy()
    if allow_reverse:
        base = np.minimum.reduce([base, M[0, 1, 1:, 1:], M[1, 0, 1:, 1:], M[1, 1, 1:, 1:]])
    np.fill_diagonal(base, np.inf)
    kk = min(k, n - 1)
    nb = np.argsort(base, axis=1)[:, :kk] + 1
    cand: list[list[int]] = [[]] + [[0] + row.tolist() for row in nb]
    # first-stroke candidates: strokes whose start is far from every other stroke's end
    inc = base.min(axis=0) if n > 1 else np.zeros(n)
    cand[0] = (np.argsort(-inc)[:kk] + 1).tolist()
    return cand


class Tour:
    """A cyclic tour over node 0 (the depot: pen off the sheet, free start and end) and the
    strokes 1..n, each with a flip bit. Local search by reversal-free 3-opt "segment
    insertion" (which contains Or-opt) from neighbour lists with don't-look bits; with
    reversal allowed also 2-opt segment reversal and single-stroke flips.
    """

    def __init__(self, starts: np.ndarray, ends: np.ndarray, allow_reverse: bool, k: int) -> None:
        n = len(starts)
        self.n, self.m = n, n + 1
        self.allow_reverse = allow_reverse
        # d(a, b) = M[flip_a][flip_b][a][b]: from the exit of a to the entry of b
        travel = travel_matrices(starts, ends)
        self.M: list[list[list[list[float]]]] = travel.tolist()
        self.N: list[list[int]] = candidate_lists(travel, allow_reverse, k)
        self.tour: list[int] = []
        self.pos: list[int] = []
        self.flip: list[bool] = [False] * (n + 1)
        self.dirty = (0, n + 1)

    def set(self, order: np.ndarray, flip: np.ndarray) -> None:
        """Take a stroke order (0-based) and its flips; the depot goes first.

        Note: ``flip`` is stored by stroke (node k + 1 gets ``flip[k]``) though it is given by
        position in ``order``; the search starts from those flips. Kept as it is so that orders
        stay as recorded (``planners.order_kernel`` reproduces it).
        """
        self.tour = [0] + [int(x) + 1 for x in order]
        self.flip = [False] + [bool(x) for x in flip]
        self.reindex()

    def reindex(self, lo: int = 0, hi: int | None = None) -> None:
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

    def mark_clean(self) -> None:
        """Start tracking changes afresh: the next move's dirty range is all that changed."""
        self.dirty = (self.m, 0)

    def load(self, tour: list[int], flip: list[bool]) -> None:
        """Take a saved tour (node order incl. the depot) and flips as they are."""
        self.tour, self.flip = tour, flip
        self.reindex()

    def cost_against(self, ref_tour: list[int], ref_flip: list[bool], ref_cost: float) -> float:
        """The tour's cost, from a reference tour's cost when only the dirty range differs.

        Comparing the edges of the dirty range alone keeps a kick's evaluation local.
        """
        lo, hi = self.dirty
        if not (lo > 0 and hi < self.m):
            return self.cost()
        a0, a1 = lo - 1, hi
        c_new = self._path(self.tour, self.flip, a0, a1)
        c_old = self._path(ref_tour, ref_flip, a0, a1)
        return ref_cost + c_new - c_old

    def _path(self, t: list[int], fl: list[bool], i0: int, i1: int) -> float:
        """Travel along t[i0] → … → t[i1] under flips ``fl``, summed in tour order (the same
        additions, in the same order, as :meth:`d` edge by edge: results are bit-identical)."""
        M = self.M
        c = 0
        if not self.allow_reverse:  # fixed directions: one matrix (as _try_or3_fixed assumes)
            D = M[0][0]
            for i in range(i0, i1):
                c += D[t[i]][t[i + 1]]
            return c
        for i in range(i0, i1):
            a, b = t[i], t[i + 1]
            c += M[fl[a]][fl[b]][a][b]
        return c

    def d(self, a: int, b: int) -> float:
        """Travel from the exit of node a to the entry of node b under the current flips."""
        return self.M[self.flip[a]][self.flip[b]][a][b]

    def cost(self) -> float:
        """Pen-up travel of the whole tour (the depot's edges cost nothing)."""
        t = self.tour
        return self._path(t, self.flip, 0, self.m - 1) + self.d(t[-1], t[0])

    def succ(self, x: int) -> int:
        return self.tour[(self.pos[x] + 1) % self.m]

    def pred(self, x: int) -> int:
        return self.tour[self.pos[x] - 1]

    def rel(self, a: int, x: int) -> int:
        """How many steps after a the node x comes."""
        return (self.pos[x] - self.pos[a]) % self.m

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """Stroke order (0-based, read from the depot on) and flips."""
        i = self.pos[0]
        t = self.tour[i + 1:] + self.tour[:i]
        return np.array([x - 1 for x in t], np.int64), np.array([self.flip[x] for x in t], bool)

    # --- moves --------------------------------------------------------------------------
    def _try_or3(self, a: int) -> list[int] | None:
        """Reversal-free 3-opt: a→a1 … b→b1 … c→c1 becomes a→b1 … c→a1 … b→c1.

        With reversal allowed each distance depends on the flips, so the candidate lists
        (sorted by the best orientation) cannot end the scan early.
        """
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
        """Swap the segments a1..b and b1..c; returns the nodes whose edges changed."""
        i = self.pos[a]
        if i + rc1 <= self.m:  # both segments lie inside the array: swap them in place
            t = self.tour
            t[i + 1:i + rc1] = t[i + rb1:i + rc1] + t[i + 1:i + rb1]
            self.reindex(i + 1, i + rc1)
        else:
            t = self.tour[i:] + self.tour[:i]
            self.tour = [a] + t[rb1:rc1] + t[1:rb1] + t[rc1:]
            self.reindex()
        return [a, a1, b, b1, c, c1]

    def _try_2opt(self, a: int) -> list[int] | None:
        """Reverse a1..b (flipping each stroke) where a→b and a1→b1 is shorter."""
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
                self.reindex()
                return [a, a1, b, b1]
        return None

    def local_search(self, queue: list[int]) -> None:
        """Improve until no move from an active node helps; nodes a move touched wake up."""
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
            picks = rng.choice(np.arange(1, m), size=3, replace=False)
            p1, p2, p3 = (int(x) for x in np.sort(picks))
        else:
            p1 = int(rng.integers(1, m - 2))
            p2 = min(m - 2, p1 + int(rng.integers(1, span + 1)))
            p3 = min(m - 1, p2 + int(rng.integers(1, span + 1)))
            if not p1 < p2 < p3:
                p1, p2, p3 = m - 3, m - 2, m - 1
        t = list(self.tour)
        self.tour[p1:p3] = t[p2:p3] + t[p1:p2]
        self.reindex(p1, p3)
        return [t[p1 - 1], t[p1], t[p2 - 1], t[p2], t[p3 - 1], t[p3 % m], t[0], t[-1]]
