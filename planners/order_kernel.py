"""The ``best`` order solver's search, compiled: :mod:`planners.order_tour`'s moves in numba.

Why: the search is pure Python — about a million distance look-ups and move tries for a
page of strokes — and it is most of what planning a drawing costs (every env reset plans one).
This module runs the same search without leaving compiled code: the descent from the greedy
start, then the iterated local search with its kicks and restarts, Python entered once per
solve.

It is the same search, not a look-alike: the same moves tried in the same order on the same
candidate lists, the same gains summed in the same order (so the same floating-point values
and the same tie-breaks), the same don't-look queue, the same positions and "dirty" range
bookkeeping, and the same random numbers: kicks are drawn from the caller's
``numpy.random.Generator`` itself (its bit generator's 32-bit outputs, through numba's
``Generator.integers``), bounded as numpy bounds them (Lemire's rejection), and
``rng.choice(..., 3, replace=False)`` is replayed as numpy does it (Floyd's algorithm, then its
shuffle's two draws), so the generator leaves in the same state too.
:class:`planners.order_tour.Tour` and :func:`planners.order_best.solve_best`'s Python loop stay
the reference; ``tests/test_order_kernel.py`` checks orders, flips, costs and generator states
against them.

Arrays: ``M`` (2, 2, m, m) the travel of :func:`planners.order_tour.travel_matrices`, ``N``
(m, k) the candidate lists padded, ``nlen`` their lengths; a tour is ``tour`` (node at each
position), ``pos`` (position of each node), ``flip`` (0/1 per node) and ``dirty`` (the
[lo, hi) range of positions changed since the last reset, as ``Tour.dirty``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_GAIN = 1e-9  # a candidate edge must shorten the tour by more than this to be tried further
_MOVE = 1e-7  # a move is made when it gains more than this
_BETTER = 1e-9  # a kick's tour replaces the basin's best when shorter by more than this
_DESCEND, _REORIENTED, _RESTART, _KICK = 0, 1, 2, 3  # what the last local search followed


@njit(cache=True)
def _d(M: np.ndarray, flip: np.ndarray, a: int, b: int) -> float:
    """``Tour.d``: travel from the exit of a to the entry of b under the current flips."""
    return M[flip[a], flip[b], a, b]


@njit(cache=True)
def _wrap(i: int, m: int) -> int:
    """Python's ``i % m`` for ``-m <= i < 2m`` (positions one step off either end)."""
    if i < 0:
        return i + m
    if i >= m:
        return i - m
    return i


@njit(cache=True)
def _copy(dst: np.ndarray, src: np.ndarray) -> None:
    """``dst[:] = src`` as a loop: numba's slice assignment costs seconds of compile time."""
    for i in range(dst.shape[0]):
        dst[i] = src[i]


@njit(cache=True)
def _reindex(tour: np.ndarray, pos: np.ndarray, dirty: np.ndarray, lo: int, hi: int) -> None:
    """``Tour.reindex``: refresh the positions of tour[lo:hi] and widen the dirty range."""
    for i in range(lo, hi):
        pos[tour[i]] = i
    dirty[0] = min(dirty[0], lo)
    dirty[1] = max(dirty[1], hi)


@njit(cache=True)
def _restore(tour: np.ndarray, pos: np.ndarray, flip: np.ndarray, dirty: np.ndarray,
             ref_tour: np.ndarray, ref_flip: np.ndarray) -> None:
    """``Tour.restore``: back to a saved tour differing only in the dirty range."""
    m = tour.shape[0]
    _copy(tour, ref_tour)
    _copy(flip, ref_flip)
    for i in range(dirty[0], dirty[1]):
        pos[ref_tour[i]] = i
    dirty[0] = m
    dirty[1] = 0


@njit(cache=True)
def _path(M: np.ndarray, t: np.ndarray, fl: np.ndarray, i0: int, i1: int,
          allow_reverse: bool) -> float:
    """``Tour._path``: travel along t[i0] → … → t[i1], summed in tour order."""
    c = 0.0
    if not allow_reverse:
        for i in range(i0, i1):
            c += M[0, 0, t[i], t[i + 1]]
        return c
    for i in range(i0, i1):
        a, b = t[i], t[i + 1]
        c += M[fl[a], fl[b], a, b]
    return c


@njit(cache=True)
def _cost(M: np.ndarray, tour: np.ndarray, flip: np.ndarray, allow_reverse: bool) -> float:
    """``Tour.cost``: the whole tour's pen-up travel."""
    m = tour.shape[0]
    return _path(M, tour, flip, 0, m - 1, allow_reverse) + _d(M, flip, tour[m - 1], tour[0])


@njit(cache=True)
def _cost_against(M: np.ndarray, tour: np.ndarray, flip: np.ndarray, dirty: np.ndarray,
                  ref_tour: np.ndarray, ref_flip: np.ndarray, ref_cost: float,
                  allow_reverse: bool) -> float:
    """``Tour.cost_against``: the cost from a reference's when only the dirty range differs."""
    m = tour.shape[0]
    lo, hi = dirty[0], dirty[1]
    if not (lo > 0 and hi < m):
        return _cost(M, tour, flip, allow_reverse)
    c_new = _path(M, tour, flip, lo - 1, hi, allow_reverse)
    c_old = _path(M, ref_tour, ref_flip, lo - 1, hi, allow_reverse)
    return ref_cost + c_new - c_old


@njit(cache=True)
def _apply_or3(tour: np.ndarray, pos: np.ndarray, dirty: np.ndarray, buf: np.ndarray,
               touched: np.ndarray, mv: np.ndarray) -> int:
    """``Tour._apply_or3``: swap the segments a1..b and b1..c of the move ``mv``; 6 nodes
    touched."""
    m = tour.shape[0]
    a, a1, b, b1, c, c1, rb1, rc1 = mv[0], mv[1], mv[2], mv[3], mv[4], mv[5], mv[6], mv[7]
    i = pos[a]
    if i + rc1 <= m:  # in place: t[i+1:i+rc1] = t[i+rb1:i+rc1] + t[i+1:i+rb1]
        k = 0
        for j in range(i + rb1, i + rc1):
            buf[k] = tour[j]
            k += 1
        for j in range(i + 1, i + rb1):
            buf[k] = tour[j]
            k += 1
        for j in range(k):
            tour[i + 1 + j] = buf[j]
        _reindex(tour, pos, dirty, i + 1, i + rc1)
    else:  # rotated to start at a: [a] + t[rb1:rc1] + t[1:rb1] + t[rc1:]
        for j in range(m):
            buf[j] = tour[_wrap(i + j, m)]
        k = 0
        tour[k] = a
        k += 1
        for j in range(rb1, rc1):
            tour[k] = buf[j]
            k += 1
        for j in range(1, rb1):
            tour[k] = buf[j]
            k += 1
        for j in range(rc1, m):
            tour[k] = buf[j]
            k += 1
        _reindex(tour, pos, dirty, 0, m)
    touched[0], touched[1], touched[2] = a, a1, b
    touched[3], touched[4], touched[5] = b1, c, c1
    return 6


@njit(cache=True)
def _found(mv: np.ndarray, a: int, a1: int, b: int, b1: int, c: int, c1: int, rb1: int,
           rc1: int) -> bool:
    """Record an improving segment swap in ``mv`` for :func:`_apply_or3`."""
    mv[0], mv[1], mv[2], mv[3] = a, a1, b, b1
    mv[4], mv[5], mv[6], mv[7] = c, c1, rb1, rc1
    return True


@njit(cache=True)
def _try_or3_fixed(M: np.ndarray, N: np.ndarray, nlen: np.ndarray, tour: np.ndarray,
                   pos: np.ndarray, mv: np.ndarray, a: int) -> bool:
    """``Tour._try_or3_fixed``: segment insertion with fixed directions (sorted lists)."""
    m = tour.shape[0]
    pa = pos[a]
    a1 = tour[_wrap(pa + 1, m)]
    daa = M[0, 0, a, a1]
    for ii in range(nlen[a]):
        b1 = N[a, ii]
        g1 = daa - M[0, 0, a, b1]
        if g1 <= _GAIN:
            break
        if b1 in (a1, a):
            continue
        pb1 = pos[b1]
        b = tour[_wrap(pb1 - 1, m)]
        rb1 = _wrap(pb1 - pa, m)
        g1b = g1 + M[0, 0, b, b1]
        for jj in range(nlen[b]):
            c1 = N[b, jj]
            g2 = g1b - M[0, 0, b, c1]
            if g2 <= _GAIN:
                break
            rc1 = m if c1 == a else _wrap(pos[c1] - pa, m)
            if rc1 <= rb1:
                continue
            c = tour[_wrap(pos[c1] - 1, m)]
            if g2 + M[0, 0, c, c1] - M[0, 0, c, a1] > _MOVE:
                return _found(mv, a, a1, b, b1, c, c1, rb1, rc1)
    return False


@njit(cache=True)
def _try_or3(M: np.ndarray, N: np.ndarray, nlen: np.ndarray, tour: np.ndarray, pos: np.ndarray,
             flip: np.ndarray, mv: np.ndarray, a: int, allow_reverse: bool) -> bool:
    """``Tour._try_or3``: the first improving reversal-free 3-opt move from a, into ``mv``."""
    if not allow_reverse:
        return _try_or3_fixed(M, N, nlen, tour, pos, mv, a)
    m = tour.shape[0]
    pa = pos[a]
    a1 = tour[_wrap(pa + 1, m)]
    daa = _d(M, flip, a, a1)
    for ii in range(nlen[a]):
        b1 = N[a, ii]
        g1 = daa - _d(M, flip, a, b1)
        if g1 <= _GAIN or b1 in (a1, a):
            continue
        pb1 = pos[b1]
        b = tour[_wrap(pb1 - 1, m)]
        rb1 = _wrap(pb1 - pa, m)
        g1b = g1 + _d(M, flip, b, b1)
        for jj in range(nlen[b]):
            c1 = N[b, jj]
            g2 = g1b - _d(M, flip, b, c1)
            if g2 <= _GAIN:
                continue
            rc1 = m if c1 == a else _wrap(pos[c1] - pa, m)
            if rc1 <= rb1:
                continue
            c = tour[_wrap(pos[c1] - 1, m)]
            if g2 + _d(M, flip, c, c1) - _d(M, flip, c, a1) > _MOVE:
                return _found(mv, a, a1, b, b1, c, c1, rb1, rc1)
    return False


@njit(cache=True)
def _try_2opt(M: np.ndarray, N: np.ndarray, nlen: np.ndarray, tour: np.ndarray, pos: np.ndarray,
              flip: np.ndarray, dirty: np.ndarray, buf: np.ndarray, touched: np.ndarray,
              a: int) -> int:
    """``Tour._try_2opt``: reverse a1..b (flipping each stroke) where that is shorter."""
    m = tour.shape[0]
    pa = pos[a]
    a1 = tour[_wrap(pa + 1, m)]
    daa = _d(M, flip, a, a1)
    for ii in range(nlen[a]):
        b = N[a, ii]
        if b == a:
            continue
        rb = _wrap(pos[b] - pa, m)
        if rb < 1:
            continue
        b1 = tour[_wrap(pos[b] + 1, m)]
        if b1 == a:
            continue
        old = daa + _d(M, flip, b, b1)
        fb, fa1 = flip[b], flip[a1]
        flip[b] = 1 - fb
        new1 = _d(M, flip, a, b)
        flip[b] = fb
        flip[a1] = 1 - fa1
        new2 = _d(M, flip, a1, b1)
        flip[a1] = fa1
        if b == a1:
            flip[b] = 1 - fb
            new1 = _d(M, flip, a, b)
            new2 = _d(M, flip, b, b1)
            flip[b] = fb
        if old - new1 - new2 > _MOVE:
            for j in range(m):  # t = tour rotated to start at a
                buf[j] = tour[_wrap(pa + j, m)]
            tour[0] = a
            for j in range(rb):  # seg = t[1:rb+1] reversed, each stroke flipped
                x = buf[rb - j]
                flip[x] = 1 - flip[x]
                tour[1 + j] = x
            for j in range(rb + 1, m):
                tour[j] = buf[j]
            _reindex(tour, pos, dirty, 0, m)
            touched[0], touched[1], touched[2], touched[3] = a, a1, b, b1
            return 4
    return 0


@njit(cache=True)
def _local_search(M: np.ndarray, N: np.ndarray, nlen: np.ndarray, tour: np.ndarray,
                  pos: np.ndarray, flip: np.ndarray, dirty: np.ndarray, buf: np.ndarray,
                  queue: np.ndarray, nq: int, allow_reverse: bool) -> None:
    """``Tour.local_search`` from the first ``nq`` nodes of ``queue`` (the last one first).

    Each move function has one call site (the three tries are one loop): LLVM inlines every
    call, and one copy of each function keeps the compile time to seconds.
    """
    m = tour.shape[0]
    active = np.zeros(m, np.bool_)
    q = np.empty(m, np.int64)
    touched = np.empty(6, np.int64)
    mv = np.empty(8, np.int64)
    top = 0
    for i in range(nq):  # list(dict.fromkeys(queue)): first occurrences, in order
        x = queue[i]
        if not active[x]:
            active[x] = True
            q[top] = x
            top += 1
    while top > 0:
        top -= 1
        a = q[top]
        active[a] = False
        k = 0
        for step in range(3):  # segment swap from a, 2-opt from a, segment swap from pred(a)
            if step == 1:
                if allow_reverse:
                    k = _try_2opt(M, N, nlen, tour, pos, flip, dirty, buf, touched, a)
            else:
                x = a if step == 0 else tour[_wrap(pos[a] - 1, m)]
                if _try_or3(M, N, nlen, tour, pos, flip, mv, x, allow_reverse):
                    k = _apply_or3(tour, pos, dirty, buf, touched, mv)
            if k > 0:
                break
        if k > 0:
            for j in range(k):
                x = touched[j]
                if not active[x]:
                    active[x] = True
                    q[top] = x
                    top += 1
            if not active[a]:
                active[a] = True
                q[top] = a
                top += 1


@njit(cache=True)
def _next_uint32(rng: np.random.Generator) -> int:
    """The bit generator's next 32-bit output: what ``integers`` over 2^32 values returns
    (numpy and numba both take ``next_uint32`` as it is for that range)."""
    return rng.integers(0, 4294967296)


@njit(cache=True)
def _bounded(rng: np.random.Generator, r: int) -> int:
    """``rng.integers(0, r + 1)`` for 0 <= r < 2^31, drawn as numpy draws it (its
    ``random_bounded_uint64`` → Lemire's rejection on 32-bit outputs; none drawn for r = 0).
    One call site of numba's ``Generator.integers`` instead of one per draw: each costs seconds
    of compile time."""
    if r == 0:
        return 0
    excl = r + 1
    x = _next_uint32(rng) * excl
    left = x & 0xFFFFFFFF
    if left < excl:
        threshold = (0xFFFFFFFF - r) % excl
        while left < threshold:
            x = _next_uint32(rng) * excl
            left = x & 0xFFFFFFFF
    return x >> 32


@njit(cache=True)
def _choice3(rng: np.random.Generator, m: int) -> tuple[int, int, int]:
    """``sorted(rng.choice(np.arange(1, m), size=3, replace=False))`` drawn as numpy draws it:
    Floyd's algorithm (a repeat of j's draw takes j), then the shuffle's draws for 2 and 1."""
    pop = m - 1
    v = np.empty(3, np.int64)
    for k in range(3):
        j = pop - 3 + k
        x = _bounded(rng, j)
        for q in range(k):
            if v[q] == x:
                x = j
        v[k] = x
    for r in range(2, 0, -1):  # the shuffle of 3: a draw for 2, then for 1
        _bounded(rng, r)
    a, b, c = v[0], v[1], v[2]  # sorted by hand: numba's sort costs seconds to compile
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
    if a > b:
        a, b = b, a
    return a + 1, b + 1, c + 1


@njit(cache=True)
def _double_bridge(tour: np.ndarray, pos: np.ndarray, dirty: np.ndarray, buf: np.ndarray,
                   rng: np.random.Generator, span: int, kicked: np.ndarray) -> None:
    """``Tour.double_bridge``: A B C D → A C B D; ``kicked`` gets the 8 nodes to search from."""
    m = tour.shape[0]
    if m - 1 <= 3 * span:
        p1, p2, p3 = _choice3(rng, m)
    else:
        p1 = 1 + _bounded(rng, m - 4)  # rng.integers(1, m - 2)
        p2 = min(m - 2, p1 + 1 + _bounded(rng, span - 1))  # + rng.integers(1, span + 1)
        p3 = min(m - 1, p2 + 1 + _bounded(rng, span - 1))
        if not p1 < p2 < p3:
            p1, p2, p3 = m - 3, m - 2, m - 1
    _copy(buf, tour)
    k = p1
    for j in range(p2, p3):
        tour[k] = buf[j]
        k += 1
    for j in range(p1, p2):
        tour[k] = buf[j]
        k += 1
    _reindex(tour, pos, dirty, p1, p3)
    kicked[0], kicked[1], kicked[2], kicked[3] = buf[p1 - 1], buf[p1], buf[p2 - 1], buf[p2]
    kicked[4], kicked[5], kicked[6], kicked[7] = buf[p3 - 1], buf[p3 % m], buf[0], buf[m - 1]


@njit(cache=True)
def _orient(starts: np.ndarray, ends: np.ndarray, tour: np.ndarray, pos: np.ndarray,
            flip: np.ndarray, dirty: np.ndarray) -> None:
    """``Tour.set(order, orient_dp(starts, ends, order))`` for the tour's order read from the
    depot: the same 2-state dynamic programme, the same norms and first-minimum tie-breaks,
    the flips stored as :func:`_set` stores them."""
    m = tour.shape[0]
    n = m - 1
    i0 = pos[0]
    order = np.empty(n, np.int64)
    for j in range(n):
        order[j] = tour[_wrap(i0 + 1 + j, m)] - 1
    back = np.zeros((n, 2), np.int64)
    c0, c1 = 0.0, 0.0
    for k in range(1, n):
        p, q = order[k - 1], order[k]
        tot = np.empty((2, 2))
        for fa in range(2):  # exit of stroke p in state fa
            ex, ey = (ends[p, 0], ends[p, 1]) if fa == 0 else (starts[p, 0], starts[p, 1])
            ca = c0 if fa == 0 else c1
            for fb in range(2):  # entry of stroke q in state fb
                sx, sy = (starts[q, 0], starts[q, 1]) if fb == 0 else (ends[q, 0], ends[q, 1])
                dx, dy = ex - sx, ey - sy
                tot[fa, fb] = ca + np.sqrt(dx * dx + dy * dy)
        for fb in range(2):
            back[k, fb] = 1 if tot[1, fb] < tot[0, fb] else 0
        c0, c1 = min(tot[0, 0], tot[1, 0]), min(tot[0, 1], tot[1, 1])
    s = 1 if c1 < c0 else 0
    flip[0] = 0
    tour[0] = 0
    for k in range(n - 1, -1, -1):
        tour[k + 1] = order[k] + 1
        flip[k + 1] = s  # by position, as Tour.set stores it (see _set)
        s = back[k, s]
    _reindex(tour, pos, dirty, 0, m)


@njit(cache=True)
def _set(order: np.ndarray, order_flip: np.ndarray, tour: np.ndarray, pos: np.ndarray,
         flip: np.ndarray, dirty: np.ndarray) -> None:
    """``Tour.set``: a stroke order (0-based) and its flips; the depot goes first.

    As ``Tour.set`` does, the k-th flip goes to node k + 1 (stroke k), not to the node at
    position k + 1: the reference's behaviour, reproduced so that the searches stay identical.
    """
    m = tour.shape[0]
    tour[0] = 0
    flip[0] = 0
    for j in range(m - 1):
        tour[j + 1] = order[j] + 1
        flip[j + 1] = 1 if order_flip[j] else 0
    _reindex(tour, pos, dirty, 0, m)


@njit(cache=True)
def _greedy(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool,
            first: int) -> tuple[np.ndarray, np.ndarray]:
    """``order_travel.greedy_order``: nearest next start (or end, when strictly nearer)."""
    n = starts.shape[0]
    left = np.ones(n, np.bool_)
    order = np.empty(n, np.int64)
    flip = np.zeros(n, np.bool_)
    order[0] = first
    left[first] = False
    cx, cy = ends[first, 0], ends[first, 1]
    for k in range(1, n):
        js, ds, je, de = -1, np.inf, -1, np.inf  # first minima, as np.argmin
        for j in range(n):
            if not left[j]:
                continue
            dx, dy = starts[j, 0] - cx, starts[j, 1] - cy
            d = np.sqrt(dx * dx + dy * dy)
            if js < 0 or d < ds:
                js, ds = j, d
            if allow_reverse:
                dx, dy = ends[j, 0] - cx, ends[j, 1] - cy
                d = np.sqrt(dx * dx + dy * dy)
                if je < 0 or d < de:
                    je, de = j, d
        if allow_reverse and de < ds:
            j, f = je, True
        else:
            j, f = js, False
        order[k] = j
        flip[k] = f
        left[j] = False
        if f:
            cx, cy = starts[j, 0], starts[j, 1]
        else:
            cx, cy = ends[j, 0], ends[j, 1]
    return order, flip


def greedy_order(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool,
                 first: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`planners.order_travel.greedy_order` compiled: the same order and flips (the same
    norms, the first of equal minima)."""
    return _greedy(starts, ends, allow_reverse, first)


@njit(cache=True)
def solve(M: np.ndarray, N: np.ndarray, nlen: np.ndarray, starts: np.ndarray, ends: np.ndarray,
          order: np.ndarray, order_flip: np.ndarray, allow_reverse: bool, iterate: bool,
          budget: int, stall_limit: int, restarts_without_gain: int,
          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float, int]:
    """``solve_best`` from the greedy start to the overall best tour: the descent, then (when
    ``iterate``) the iterated local search; returns that tour, its flips (per node), its cost
    and the kicks made."""
    m = order.shape[0] + 1
    n = m - 1
    tour = np.zeros(m, np.int64)
    pos = np.zeros(m, np.int64)
    flip = np.zeros(m, np.int64)
    dirty = np.array([0, m], np.int64)
    buf = np.empty(m, np.int64)
    kicked = np.empty(8, np.int64)
    queue = np.arange(m)
    _set(order, order_flip, tour, pos, flip, dirty)  # _descend
    cost, glob_cost = 0.0, 0.0
    b_tour, b_flip = tour.copy(), flip.copy()  # the basin's best
    g_tour, g_flip = tour.copy(), flip.copy()  # the overall best
    stall, fruitless, kicks = 0, 0, 0
    phase = _DESCEND
    while True:  # one local-search call site for every phase (see _local_search)
        todo, nq = (kicked, 8) if phase == _KICK else (queue, m)
        _local_search(M, N, nlen, tour, pos, flip, dirty, buf, todo, nq, allow_reverse)
        if phase == _DESCEND and allow_reverse:
            _orient(starts, ends, tour, pos, flip, dirty)
            phase = _REORIENTED
            continue
        if phase in (_DESCEND, _REORIENTED):  # _Search.at
            cost = _cost(M, tour, flip, allow_reverse)
            _copy(b_tour, tour)
            _copy(b_flip, flip)
            glob_cost = cost
            _copy(g_tour, tour)
            _copy(g_flip, flip)
        elif phase == _RESTART:  # take_basin
            cost = _cost(M, tour, flip, allow_reverse)
            _copy(b_tour, tour)
            _copy(b_flip, flip)
            stall = 0
        else:  # the kick's verdict
            c = _cost_against(M, tour, flip, dirty, b_tour, b_flip, cost, allow_reverse)
            if c < cost - _BETTER:
                cost = _cost(M, tour, flip, allow_reverse)
                _copy(b_tour, tour)
                _copy(b_flip, flip)
                stall = 0
                if cost < glob_cost - _BETTER:
                    glob_cost = cost
                    _copy(g_tour, b_tour)
                    _copy(g_flip, b_flip)
                    fruitless = 0
            else:
                _restore(tour, pos, flip, dirty, b_tour, b_flip)
                stall += 1
        if not (iterate and kicks < budget):  # _iterated_local_search
            break
        kicks += 1
        if stall >= stall_limit:
            if fruitless >= restarts_without_gain:
                break
            fruitless += 1  # _restart: the overall best, shaken by global double bridges
            _restore(tour, pos, flip, dirty, g_tour, g_flip)
            _reindex(tour, pos, dirty, 0, m)
            bridges, span, phase = max(3, n // 20), m, _RESTART
        else:
            dirty[0], dirty[1] = m, 0  # _kick: one local double bridge
            bridges, span, phase = 1, 30, _KICK
        for _k in range(bridges):
            _double_bridge(tour, pos, dirty, buf, rng, span, kicked)
    return g_tour, g_flip, glob_cost, kicks
