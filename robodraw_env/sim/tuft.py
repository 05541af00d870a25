"""The brush as a pymunk tuft: a kinematic ferrule and a chain of bristle sections (thesis §5.1).

Seen from above (the paper plane), an upright round brush is a point; dragged across the paper
its bristles bend back and their contact with the paper trails the ferrule. The tuft here is
that picture in bodies:

- the **ferrule** is a kinematic body driven by the plan (plus the rest lean of the hairs, a
  small offset set by the holder's pitch and rotation and by the brush's own curvature);
- ``segments`` **bristle nodes** hang from it in a chain of zero-rest-length ``DampedSpring`` s:
  the lateral bending stiffness of each section, stiffest at the root (a tapered cantilever),
  with internal damping; node 1 is next to the ferrule, node n is the tip;
- a node touches the paper once the depth exceeds its height above the tip (the tip first; the
  belly lays down as the brush is pressed, ``contact_span_mm`` deep for the root-most node);
  each touching node has Coulomb friction with stick — a ``PivotJoint`` to the paper with
  ``max_bias = 0`` and ``max_force = μ (N₀ + k_n q)``, q its own depth — and viscous paper
  drag ``c_v q``.

Nothing is added per stroke: the offset effect (ink stops short of a stroke end, more so when
pressed harder, because friction grows and the compliant sections load in series), corner
cutting (the trailing chain lies inside a bend), the lag behind the holder and the footprint's
length along the drag (the touching nodes spread behind the ferrule) come out of the chain.

Speed: every stroke of a plan lives in one space and is stepped together (strokes do not
interact); the ferrules are driven and the drag applied through pymunk's batch API (two C calls
per sub-step for all bodies), and a friction joint's ``max_force`` is touched only when its
depth changes by more than a few percent — no Python callback per body per step. Even so most
of a pymunk run is Python around each step, so by default the same space is stepped by
``tuft_kernel``: Chipmunk's solver for these joints compiled with numba, which gives the same
node paths bit for bit (``tests/test_sim_tuft_kernel.py``) about ten times faster; pymunk stays
the reference and the fallback where numba is not installed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robodraw_env.sim.brush import BrushParams, _pad

_FORCE_RTOL = 0.04  # re-set a friction joint's max_force when it moves by more than this
_ITERATIONS = 8  # the solver's passes per sub-step


@dataclass(frozen=True)
class TuftResult:
    """Per stroke: node paths (T, n, 2) mm, node contact depths (T, n) mm (≤ 0: in the air)."""

    nodes: list[np.ndarray]
    contact: list[np.ndarray]

    @property
    def tips(self) -> list[np.ndarray]:
        return [n[:, -1] for n in self.nodes]


def section_stiffness(params: BrushParams) -> np.ndarray:
    """Lateral stiffness (internal units) of each section, root first.

    The root section is the free bristle between the ferrule and the belly: a cantilever's
    deflection grows with the cube of its length, so it holds ``root_compliance`` of the
    brush's compliance; the short sections below it share the rest. In series they give
    the brush's overall lateral stiffness ``stiffness_N_m``.
    """
    n = params.segments
    if n == 1:
        return np.array([params.k])
    share = np.full(n, (1.0 - params.root_compliance) / (n - 1))
    share[0] = params.root_compliance
    return params.k / share


def contact_depths(params: BrushParams) -> np.ndarray:
    """Depth (mm) at which each node (root first) reaches the paper: 0 for the tip,
    ``contact_span_mm`` for the second node; the root node is the upper bristle next to the
    ferrule and never lays down (inf)."""
    n = params.segments
    if n == 1:
        return np.zeros(1)
    if n == 2:
        return np.array([np.inf, 0.0])
    d = params.contact_span_mm * (n - 1 - np.arange(n)) / (n - 2)
    d[0] = np.inf
    return d


def node_contact(params: BrushParams, depth: np.ndarray) -> np.ndarray:
    """(…, n) depth of each node below the paper for brush depth ``depth`` (…)."""
    return np.asarray(depth, float)[..., None] - contact_depths(params)


def tuft_friction(params: BrushParams, q: np.ndarray) -> np.ndarray:
    """Friction limit (internal units) of each node at node depths ``q`` (…, n).

    The brush presses on the paper with N₀ + k_n p (p the tip's depth, the brush's own):
    the hair tips' preload N₀ on the tip node, k_n p shared by the touching nodes in
    proportion to how deep each is, times the paper friction coefficient μ.
    """
    q = np.maximum(np.asarray(q, float), 0.0)
    p = q[..., -1:]
    share = q / np.maximum(q.sum(axis=-1, keepdims=True), 1e-12)
    f = params.friction_per_mm * p * share
    f[..., -1] += np.where(q[..., -1] > 0, params.friction_preload, 0.0)
    return np.where(q > 0, f, 0.0)


def contact_points(params: BrushParams, nodes: np.ndarray, depth: np.ndarray, k: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``k`` points along the part of the chain that touches the paper, tip first, and the
    ink radius (mm) at each: (…, k, 2), (…, k).

    The contact runs from the tip up the chain to where the local depth reaches 0 (linear in
    depth between the nodes' laying-down depths), so it grows continuously as the brush is
    pressed; the ink radius follows the local depth (the calibration curve, Fig 4.14), widest
    at the tip and tapering to nothing where the hairs just touch.
    """
    n = params.segments
    d = contact_depths(params)[::-1]  # tip first: 0, …, span, inf
    pts = nodes[..., ::-1, :]  # tip first
    p = np.asarray(depth, float)
    finite = d[np.isfinite(d)]
    # contact front in node-index units from the tip
    u_front = np.interp(np.maximum(p, 0.0), finite, np.arange(len(finite)), right=len(finite) - 1)
    u = u_front[..., None] * np.linspace(0.0, 1.0, k)  # (…, k)
    i0 = np.clip(np.floor(u).astype(int), 0, n - 2) if n > 1 else np.zeros_like(u, int)
    f = (u - i0)[..., None]
    a = np.take_along_axis(pts, i0[..., None].repeat(2, -1), axis=-2)
    b = np.take_along_axis(pts, np.minimum(i0 + 1, n - 1)[..., None].repeat(2, -1), axis=-2)
    xy = a + f * (b - a)
    q = p[..., None] - np.interp(u, np.arange(len(finite)), finite)
    r = np.where(q > 0, 0.5 * params.width_mm(np.maximum(q, 1e-9)), 0.0)
    r = np.where(p[..., None] > 0, r, 0.0)
    return xy, r


def disc_shapes(params: BrushParams, radius_mm: np.ndarray, rotation_deg: np.ndarray | None,
                pitch_deg: np.ndarray | None) -> np.ndarray:
    """Shape matrices (N, 2, 2) mm² of the contact points' ink: discs of ``radius_mm``, made
    elliptic along the holder's heading by a flat tuft (``tuft_aspect``) and by the pitch
    (a leaned brush lays its hairs 1/cos(pitch) longer)."""
    n = len(radius_mm)
    S = (np.asarray(radius_mm, float) ** 2)[:, None, None] * np.eye(2)[None]
    s_rot = np.full(n, params.tuft_aspect)
    if pitch_deg is not None:
        s_rot = s_rot / np.maximum(np.cos(np.radians(np.clip(pitch_deg, -80, 80))), 0.17)
    if np.all(s_rot == 1.0):
        return S
    from robodraw_env.sim.footprint import _stretch

    rot = np.zeros(n) if rotation_deg is None else np.radians(rotation_deg)
    return _stretch(S, np.stack([np.cos(rot), np.sin(rot)], axis=1), s_rot)


@dataclass(frozen=True)
class _Drive:
    """Every stroke's inputs padded to the common length ``T`` (strokes along axis 1)."""

    holder: np.ndarray  # (T, S, 2) ferrule positions mm (holder + rest lean)
    node_depth: np.ndarray  # (T, S, n) depth of each node below the paper (≤ 0: in the air)
    friction: np.ndarray  # (T, S, n) friction limit of each node, 0 where not touching
    drag: np.ndarray  # (T, S, n) paper drag coefficient of each node
    ends: np.ndarray  # (S,) samples of each stroke, its dwell included


def _drive(holders: list[np.ndarray], depths: list[np.ndarray], params: BrushParams,
           settle_steps: int, lean_mm: list[np.ndarray] | None) -> _Drive:
    """Ferrule paths and per-node contact of all strokes; a stroke's brush is lifted after
    its end and dwell, so the padded samples neither ink nor drag."""
    lens = np.array([len(h) for h in holders])
    T = int(lens.max()) + settle_steps
    Hm = _pad(holders, T)  # (T, S, 2)
    if lean_mm is not None:
        Hm = Hm + _pad(lean_mm, T)
    P = np.maximum(_pad([d[:, None] for d in depths], T)[..., 0], -1.0)  # (T, S)
    t_idx = np.arange(T)[:, None]
    P = np.where(t_idx < (lens + settle_steps)[None, :], P, -1.0)
    Q = node_contact(params, P)  # (T, S, n)
    return _Drive(holder=Hm, node_depth=Q, friction=tuft_friction(params, Q),
                  drag=params.cv * np.maximum(Q, 0.0), ends=lens + settle_steps)


def _sections(params: BrushParams, dt: float, substeps: int | None
              ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Stiffness and damping of each section, node mass, and the sub-steps per sample.

    The springs are explicit: the sub-step stays well inside the stability limit of the
    stiffest node and resolves the springs' damping (pymunk applies it per spring, not
    jointly).
    """
    n_nodes = params.segments
    k_sec = section_stiffness(params)
    c_sec = params.c * k_sec / params.k  # the same settling time for every section
    m_node = params.mass_g / n_nodes
    if substeps is None:
        w = np.sqrt((k_sec[0] + (k_sec[1] if n_nodes > 1 else 0.0)) / m_node)
        rate = 2.0 * float(c_sec.max()) / m_node
        substeps = max(1, int(np.ceil(dt * max(w, rate))))
    return k_sec, c_sec, m_node, substeps


class _TuftSpace:
    """One pymunk space holding every stroke's ferrule and bristle chain."""

    def __init__(self, start: np.ndarray, params: BrushParams, k_sec: np.ndarray,
                 c_sec: np.ndarray, m_node: float) -> None:
        import pymunk

        self.n_nodes = params.segments
        self.space = space = pymunk.Space()
        space.iterations = _ITERATIONS
        self.ferrules: list = []
        self.nodes: list[list] = []
        self.fricts: list[list] = []
        self.parts: list[list] = []  # each stroke's bodies and constraints (removed when it ends)
        for x, y in start:
            fb = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            fb.position = (float(x), float(y))
            space.add(fb)
            row, frow, extra = self._chain(fb, params, k_sec, c_sec, m_node)
            self.ferrules.append(fb)
            self.nodes.append(row)
            self.fricts.append(frow)
            self.parts.append([fb, *row, *extra])

    def _chain(self, fb, params: BrushParams, k_sec: np.ndarray, c_sec: np.ndarray,
               m_node: float) -> tuple[list, list, list]:
        """The bristle nodes hanging from ferrule ``fb``: springs, friction joints, bend limit."""
        import pymunk

        space = self.space
        prev = fb
        row, frow, extra = [], [], []
        for i in range(self.n_nodes):
            nb = pymunk.Body(m_node, float("inf"))
            nb.position = fb.position
            spring = pymunk.DampedSpring(prev, nb, (0, 0), (0, 0), 0.0, float(k_sec[i]),
                                         float(c_sec[i]))
            fr = pymunk.PivotJoint(space.static_body, nb, (0, 0), (0, 0))
            fr.max_bias = 0.0
            fr.max_force = 0.0
            space.add(nb, spring, fr)
            if i == 0 and params.bend_max_mm > 0:
                # the free bristle cannot bend back further than its length allows
                lim = pymunk.SlideJoint(fb, nb, (0, 0), (0, 0), 0.0, params.bend_max_mm)
                space.add(lim)
                extra.append(lim)
            extra += [spring, fr]
            row.append(nb)
            frow.append(fr)
            prev = nb
        return row, frow, extra

    def rows(self, active: np.ndarray):
        """pymunk's native body order → rows of the active strokes' ferrules and nodes, and a
        velocity write buffer bound to pymunk once (rebuilt only when a stroke leaves)."""
        import pymunk.batch as batch

        buf = batch.Buffer()
        batch.get_space_bodies(self.space, batch.BodyFields.BODY_ID, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.int64)
        pos_of = {int(b): k for k, b in enumerate(ids)}
        act = np.flatnonzero(active)
        f_idx = np.array([pos_of[int(self.ferrules[j].id)] for j in act], dtype=np.intp)
        n_idx = np.array([[pos_of[int(nb.id)] for nb in self.nodes[j]] for j in act],
                         dtype=np.intp).reshape(len(act), self.n_nodes)
        vset = np.zeros(2 * len(ids))
        sbuf = batch.Buffer()
        sbuf.set_float_buf(vset)
        return act, f_idx, n_idx, vset, sbuf, len(ids)

    def set_friction(self, Ft: np.ndarray, cur_force: np.ndarray, active: np.ndarray) -> None:
        """Re-set only the friction joints whose limit moved noticeably (``cur_force`` is
        updated in place): touching a joint costs a Python call."""
        changed = (np.abs(Ft - cur_force) > _FORCE_RTOL * np.maximum(cur_force, Ft) + 1e-9)
        changed &= active[:, None]
        if changed.any():
            fricts = self.fricts
            for j, i in zip(*np.nonzero(changed)):
                fricts[j][i].max_force = float(Ft[j, i])
            cur_force[changed] = Ft[changed]


def _advance(space, vf: np.ndarray, drag: np.ndarray, f_idx: np.ndarray, n_idx: np.ndarray,
             vset: np.ndarray, sbuf, nb_total: int, substeps: int, h_dt: float, vbuf,
             pbuf) -> np.ndarray:
    """One sample: ``substeps`` pymunk steps with the ferrules driven at ``vf`` and the nodes'
    paper drag applied (two batch calls per sub-step); the bodies' positions after it."""
    import pymunk.batch as batch

    vel_field = batch.BodyFields.VELOCITY
    v = vset.reshape(nb_total, 2)
    for _ in range(substeps):
        vbuf.clear()
        batch.get_space_bodies(space, vel_field, vbuf)
        vset[:] = np.frombuffer(vbuf.float_buf(), dtype=np.float64)
        v[f_idx] = vf
        v[n_idx] *= drag[..., None]
        batch.set_space_bodies(space, vel_field, sbuf)
        space.step(h_dt)
    pbuf.clear()
    batch.get_space_bodies(space, batch.BodyFields.POSITION, pbuf)
    return np.frombuffer(pbuf.float_buf(), dtype=np.float64).reshape(nb_total, 2)


def tuft_engine(engine: str = "auto") -> str:
    """The engine that steps the tuft: ``"compiled"`` (``tuft_kernel``, pymunk's solver in
    numba, the same node paths bit for bit) or ``"pymunk"``; ``"auto"``: compiled where numba
    imports, else pymunk. ``ROBODRAW_TUFT_ENGINE`` overrides ``"auto"``."""
    from robodraw_core.engines import pick_engine

    return pick_engine(engine, "ROBODRAW_TUFT_ENGINE", "pymunk", "tuft engine")


def simulate_tuft(holders: list[np.ndarray], depths: list[np.ndarray], params: BrushParams,
                  dt: float, settle_steps: int, lean_mm: list[np.ndarray] | None = None,
                  substeps: int | None = None, engine: str = "auto") -> TuftResult:
    """Step every stroke's tuft together in one pymunk space.

    ``holders[i]`` (Ni, 2) mm sampled every ``dt`` s, ``depths[i]`` (Ni,) the brush depth
    below the local paper surface; ``lean_mm[i]`` (Ni, 2) the rest offset of the hairs from the
    ferrule axis (pitch and rotation of the holder; ``None``: upright). After the last sample
    the ferrule dwells ``settle_steps`` samples, still pressed. Each stroke starts with the
    tuft at rest under the ferrule. ``engine``: see ``tuft_engine`` (both give the same paths).
    """
    import pymunk.batch as batch

    if not holders:
        return TuftResult([], [])
    drv = _drive(holders, depths, params, settle_steps, lean_mm)
    Hm, ends = drv.holder, drv.ends
    T, S, n_nodes = drv.node_depth.shape
    k_sec, c_sec, m_node, substeps = _sections(params, dt, substeps)
    h_dt = dt / substeps
    Q = drv.node_depth
    if tuft_engine(engine) == "compiled":
        from robodraw_env.sim.tuft_kernel import run_tuft

        out = run_tuft(Hm, drv.drag, drv.friction, ends, k_sec, c_sec, m_node, substeps, dt,
                       params.bend_max_mm, _ITERATIONS, _FORCE_RTOL)
        return TuftResult([out[: ends[j], j].copy() for j in range(S)],
                          [Q[: ends[j], j].copy() for j in range(S)])
    tuft = _TuftSpace(Hm[0], params, k_sec, c_sec, m_node)
    space = tuft.space

    active = np.ones(S, bool)
    cur_force = np.zeros((S, n_nodes))
    out = np.empty((T, S, n_nodes, 2))
    out[0] = Hm[0][:, None, :]
    vbuf = batch.Buffer()  # read buffers, reused
    pbuf = batch.Buffer()
    act, f_idx, n_idx, vset, sbuf, nb_total = tuft.rows(active)
    for t in range(1, T):
        done = active & (ends <= t)
        if done.any():  # a finished stroke's tuft leaves the space: the rest step faster
            for j in np.flatnonzero(done):
                out[t:, j] = out[t - 1, j]
                space.remove(*tuft.parts[j])
            active &= ~done
            if not active.any():
                break
            act, f_idx, n_idx, vset, sbuf, nb_total = tuft.rows(active)
        tuft.set_friction(drv.friction[t], cur_force, active)
        vf = (Hm[t, act] - Hm[t - 1, act]) / dt  # ferrule velocity over this sample
        drag = 1.0 / (1.0 + h_dt * drv.drag[t, act] / m_node)  # implicit viscous drag per sub-step
        pos = _advance(space, vf, drag, f_idx, n_idx, vset, sbuf, nb_total, substeps, h_dt,
                       vbuf, pbuf)
        out[t, act] = pos[n_idx]
    return TuftResult([out[: ends[j], j].copy() for j in range(S)],
                      [Q[: ends[j], j].copy() for j in range(S)])
