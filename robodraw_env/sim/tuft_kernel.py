"""The tuft's pymunk space, compiled: Chipmunk's solver for the tuft's three joints in numba.

Why: stepping the tuft through pymunk costs about five times more in Python around each
``cpSpaceStep`` (reading and writing every body's velocity for the paper drag, one call per
sub-step) than in the step itself, and the tuft is most of an execution of the camera envs.
This module runs the same space without leaving compiled code.

It is the same simulation, not a look-alike: the formulas and their order are Chipmunk's
(Munk2D, the engine of pymunk 7: ``cpSpaceStep``, ``cpDampedSpring``, ``cpPivotJoint``,
``cpSlideJoint``), step for step —

1. every body's position moves by its velocity (``cpBodyUpdatePosition``);
2. every constraint is pre-stepped in the space's array order: a spring applies its force
   as an impulse and fixes its damping coefficient, a slide joint finds whether it is taut;
3. the warm start: joints re-apply their accumulated impulse (scaled by dt / previous dt, 0 on
   the first step of a space);
4. ``iterations`` passes of sequential impulses over the array: spring damping, friction
   (a pivot to the paper whose accumulated impulse is clamped to ``max_force · dt``), the bend
   limit;

and the array order after a finished stroke leaves the space is Chipmunk's too (a removed
constraint's slot takes the array's last one), since the order of a Gauss–Seidel sweep changes
its result. Velocity integration is left out: with no gravity, no forces and the space's
damping of 1 it leaves every velocity as it is. Nodes have an infinite moment, anchors are at
the bodies' centres, so no rotational term is non-zero. ``tests/test_sim_tuft_kernel.py``
checks node paths against pymunk's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_DBL_MIN = 2.2250738585072014e-308  # CPFLOAT_MIN: cpvnormalize's guard against 0-length


@njit(cache=True)
def _delete(order: np.ndarray, num: int, cid: int) -> int:
    """``cpArrayDeleteObj``: the last element takes the deleted one's slot."""
    for i in range(num):
        if order[i] == cid:
            num -= 1
            order[i] = order[num]
            return num
    return num


@njit(cache=True)
def _run(H: np.ndarray, VF: np.ndarray, DRAG: np.ndarray, FR: np.ndarray, ends: np.ndarray,
         k_sec: np.ndarray, v_coef: np.ndarray, m_node: float, substeps: int, h_dt: float,
         bend_max: float, slide_coef: float, iterations: int, rtol: float) -> np.ndarray:
    T, S = H.shape[0], H.shape[1]
    n = k_sec.shape[0]
    per = 2 * n + 1  # constraint ids of stroke s: spring i = s·per + 2i, friction +1, limit 2n
    minv = 1.0 / m_node
    fp = np.empty((S, 2))  # ferrules (kinematic)
    fv = np.zeros((S, 2))
    npos = np.empty((S, n, 2))  # bristle nodes
    nv = np.zeros((S, n, 2))
    out = np.empty((T, S, n, 2))
    for s in range(S):
        fp[s, 0] = H[0, s, 0]
        fp[s, 1] = H[0, s, 1]
        for i in range(n):
            npos[s, i, 0] = H[0, s, 0]
            npos[s, i, 1] = H[0, s, 1]
            out[0, s, i, 0] = H[0, s, 0]
            out[0, s, i, 1] = H[0, s, 1]
    C = S * per
    cnx = np.zeros(C)  # spring / slide normal
    cny = np.zeros(C)
    jx = np.zeros(C)  # accumulated impulse (pivot: a vector; spring, slide: jx only)
    jy = np.zeros(C)
    nmass = np.zeros(C)
    tvrn = np.zeros(C)
    bias = np.zeros(C)
    maxf = np.zeros(C)
    order = np.empty(C, np.int64)
    num = 0
    for s in range(S):  # space.add(node, spring, friction) per node, the limit after node 0's
        for i in range(n):
            order[num] = s * per + 2 * i
            order[num + 1] = s * per + 2 * i + 1
            num += 2
            if i == 0 and bend_max > 0:
                order[num] = s * per + 2 * n
                num += 1
    # the pivot's inverse mass tensor (static body and one node, r = 0): k_tensor
    m_sum = 0.0 + minv
    ka = m_sum * (1.0 / (m_sum * m_sum - 0.0 * 0.0))
    n_mass_slide = 1.0 / (0.0 + minv)
    active = np.ones(S, np.bool_)
    n_active = S
    cur = np.zeros((S, n))
    prev_dt = 0.0
    for t in range(1, T):
        for s in range(S):
            if active[s] and ends[s] <= t:  # the stroke's tuft leaves the space
                for u in range(t, T):
                    out[u, s] = out[t - 1, s]
                if bend_max > 0:
                    num = _delete(order, num, s * per + 2 * n)
                for i in range(n):
                    num = _delete(order, num, s * per + 2 * i)
                    num = _delete(order, num, s * per + 2 * i + 1)
                active[s] = False
                n_active -= 1
        if n_active == 0:
            break
        for s in range(S):  # friction limits, re-set only when they moved noticeably
            if active[s]:
                for i in range(n):
                    ft = FR[t, s, i]
                    c = cur[s, i]
                    if abs(ft - c) > rtol * max(c, ft) + 1e-9:
                        maxf[s * per + 2 * i + 1] = ft
                        cur[s, i] = ft
        for _ in range(substeps):
            for s in range(S):  # the ferrule driven, the nodes' paper drag
                if active[s]:
                    fv[s, 0] = VF[t, s, 0]
                    fv[s, 1] = VF[t, s, 1]
                    for i in range(n):
                        nv[s, i, 0] = nv[s, i, 0] * DRAG[t, s, i]
                        nv[s, i, 1] = nv[s, i, 1] * DRAG[t, s, i]
            # 1. positions
            for s in range(S):
                if active[s]:
                    fp[s, 0] = fp[s, 0] + fv[s, 0] * h_dt
                    fp[s, 1] = fp[s, 1] + fv[s, 1] * h_dt
                    for i in range(n):
                        npos[s, i, 0] = npos[s, i, 0] + nv[s, i, 0] * h_dt
                        npos[s, i, 1] = npos[s, i, 1] + nv[s, i, 1] * h_dt
            # 2. pre-step
            for k in range(num):
                cid = order[k]
                s = cid // per
                r = cid - s * per
                if r == 2 * n:  # slide joint: ferrule → node 0
                    dx = npos[s, 0, 0] - fp[s, 0]
                    dy = npos[s, 0, 1] - fp[s, 1]
                    dist = math.sqrt(dx * dx + dy * dy)
                    if dist > bend_max:
                        pdist = dist - bend_max
                        inv = 1.0 / (dist + _DBL_MIN)
                        cnx[cid] = dx * inv
                        cny[cid] = dy * inv
                    else:
                        pdist = 0.0
                        cnx[cid] = 0.0
                        cny[cid] = 0.0
                        jx[cid] = 0.0
                    nmass[cid] = n_mass_slide
                    bias[cid] = -slide_coef * pdist / h_dt
                elif r % 2 == 0:  # damped spring: (ferrule | node i-1) → node i
                    i = r // 2
                    if i == 0:
                        ax, ay = fp[s, 0], fp[s, 1]
                        m_a = 0.0
                    else:
                        ax, ay = npos[s, i - 1, 0], npos[s, i - 1, 1]
                        m_a = minv
                    dx = npos[s, i, 0] - ax
                    dy = npos[s, i, 1] - ay
                    dist = math.sqrt(dx * dx + dy * dy)
                    inv = 1.0 / (dist if dist != 0.0 else np.inf)
                    nx = dx * inv
                    ny = dy * inv
                    cnx[cid] = nx
                    cny[cid] = ny
                    nmass[cid] = 1.0 / (m_a + minv)
                    tvrn[cid] = 0.0
                    j = ((0.0 - dist) * k_sec[i]) * h_dt
                    jx[cid] = j
                    if i > 0:
                        nv[s, i - 1, 0] = nv[s, i - 1, 0] + (-(nx * j)) * minv
                        nv[s, i - 1, 1] = nv[s, i - 1, 1] + (-(ny * j)) * minv
                    nv[s, i, 0] = nv[s, i, 0] + (nx * j) * minv
                    nv[s, i, 1] = nv[s, i, 1] + (ny * j) * minv
            # 3. warm start
            dt_coef = 0.0 if prev_dt == 0.0 else h_dt / prev_dt
            for k in range(num):
                cid = order[k]
                s = cid // per
                r = cid - s * per
                if r == 2 * n:
                    j = jx[cid] * dt_coef
                    nv[s, 0, 0] = nv[s, 0, 0] + (cnx[cid] * j) * minv
                    nv[s, 0, 1] = nv[s, 0, 1] + (cny[cid] * j) * minv
                elif r % 2 == 1:
                    i = r // 2
                    nv[s, i, 0] = nv[s, i, 0] + (jx[cid] * dt_coef) * minv
                    nv[s, i, 1] = nv[s, i, 1] + (jy[cid] * dt_coef) * minv
            # 4. sequential impulses
            for _it in range(iterations):
                for k in range(num):
                    cid = order[k]
                    s = cid // per
                    r = cid - s * per
                    if r == 2 * n:  # bend limit
                        nx = cnx[cid]
                        ny = cny[cid]
                        if nx == 0.0 and ny == 0.0:
                            continue
                        vrn = (nv[s, 0, 0] - fv[s, 0]) * nx + (nv[s, 0, 1] - fv[s, 1]) * ny
                        jn = (bias[cid] - vrn) * nmass[cid]
                        old = jx[cid]
                        a = old + jn
                        a = a if a > -np.inf else -np.inf
                        a = a if a < 0.0 else 0.0
                        jx[cid] = a
                        jn = a - old
                        nv[s, 0, 0] = nv[s, 0, 0] + (nx * jn) * minv
                        nv[s, 0, 1] = nv[s, 0, 1] + (ny * jn) * minv
                    elif r % 2 == 0:  # spring damping
                        i = r // 2
                        nx = cnx[cid]
                        ny = cny[cid]
                        if i == 0:
                            vax, vay = fv[s, 0], fv[s, 1]
                        else:
                            vax, vay = nv[s, i - 1, 0], nv[s, i - 1, 1]
                        vrn = (nv[s, i, 0] - vax) * nx + (nv[s, i, 1] - vay) * ny
                        v_damp = (tvrn[cid] - vrn) * v_coef[i]
                        tvrn[cid] = vrn + v_damp
                        j_damp = v_damp * nmass[cid]
                        acc = jx[cid] + j_damp  # clamped to ±max_force·dt = ±inf
                        j_damp = acc - jx[cid]
                        jx[cid] = jx[cid] + j_damp
                        if i > 0:
                            nv[s, i - 1, 0] = nv[s, i - 1, 0] + (-(nx * j_damp)) * minv
                            nv[s, i - 1, 1] = nv[s, i - 1, 1] + (-(ny * j_damp)) * minv
                        nv[s, i, 0] = nv[s, i, 0] + (nx * j_damp) * minv
                        nv[s, i, 1] = nv[s, i, 1] + (ny * j_damp) * minv
                    else:  # friction: a pivot to the paper, max_bias 0
                        i = r // 2
                        gx = (0.0 - nv[s, i, 0]) * ka
                        gy = (0.0 - nv[s, i, 1]) * ka
                        ox = jx[cid]
                        oy = jy[cid]
                        ax_ = ox + gx
                        ay_ = oy + gy
                        lim = maxf[cid] * h_dt
                        if ax_ * ax_ + ay_ * ay_ > lim * lim:
                            inv = 1.0 / (math.sqrt(ax_ * ax_ + ay_ * ay_) + _DBL_MIN)
                            ax_ = (ax_ * inv) * lim
                            ay_ = (ay_ * inv) * lim
                        jx[cid] = ax_
                        jy[cid] = ay_
                        nv[s, i, 0] = nv[s, i, 0] + (ax_ - ox) * minv
                        nv[s, i, 1] = nv[s, i, 1] + (ay_ - oy) * minv
            prev_dt = h_dt
        for s in range(S):
            if active[s]:
                for i in range(n):
                    out[t, s, i, 0] = npos[s, i, 0]
                    out[t, s, i, 1] = npos[s, i, 1]
    return out


def slide_bias_coef(h_dt: float) -> float:
    """Chipmunk's ``bias_coef`` at the joints' default error bias (0.9^60 in single precision,
    as ``cpConstraintInit`` writes it), read from pymunk when it is there."""
    try:
        import pymunk

        error_bias = pymunk.SlideJoint(pymunk.Body(), pymunk.Body(), (0, 0), (0, 0), 0, 1).error_bias
    except ImportError:  # pragma: no cover - pymunk is a dependency
        error_bias = float(np.float32(1.0) - np.float32(0.1)) ** 60.0
    return 1.0 - math.pow(error_bias, h_dt)


def run_tuft(H: np.ndarray, drag_coef: np.ndarray, friction: np.ndarray, ends: np.ndarray,
             k_sec: np.ndarray, c_sec: np.ndarray, m_node: float, substeps: int, dt: float,
             bend_max_mm: float, iterations: int, rtol: float) -> np.ndarray:
    """Node positions (T, S, n, 2) of every stroke's tuft: ``H`` (T, S, 2) the ferrule paths,
    ``drag_coef`` (T, S, n) the paper drag coefficient, ``friction`` (T, S, n) the friction
    limits, ``ends`` (S,) the samples of each stroke. Inputs as ``tuft.simulate_tuft`` builds
    them for pymunk, and the same arithmetic on them."""
    h_dt = dt / substeps
    VF = np.zeros_like(H)
    VF[1:] = (H[1:] - H[:-1]) / dt
    DRAG = 1.0 / (1.0 + h_dt * drag_coef / m_node)
    n = len(k_sec)
    k_node = np.array([(0.0 if i == 0 else 1.0 / m_node) + 1.0 / m_node for i in range(n)])
    v_coef = np.array([1.0 - math.exp(-float(c_sec[i]) * h_dt * float(k_node[i]))
                       for i in range(n)])
    return _run(np.ascontiguousarray(H, float), VF, np.ascontiguousarray(DRAG, float),
                np.ascontiguousarray(friction, float), np.asarray(ends, np.int64),
                np.asarray(k_sec, float), v_coef, float(m_node), int(substeps), h_dt,
                float(bend_max_mm), slide_bias_coef(h_dt), int(iterations), float(rtol))
