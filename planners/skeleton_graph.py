"""The skeleton as a graph: nodes are free ends and branch-pixel clusters, edges pixel chains.

Built directly on an 8-connected one-pixel skeleton (no ``skan`` dependency). Adjacent branch
pixels (degree ≥ 3) form one node, which also absorbs the little pixel triangles that
8-connected thinning leaves at corners. Closed skeleton loops without any node become
edges from a node to itself, marked ``loop``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

_OFFSETS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


@dataclass
class Node:
    """A free end, a branch-pixel cluster, an isolated dot, or the seam of a free loop
    (extraction relabels the nodes it merges away)."""

    id: int
    kind: str  # "end" (degree 1), "branch" (cluster of degree >= 3 pixels), "dot", "loop"
    pixels: np.ndarray  # (k, 2) row, col
    edges: list[int] = field(default_factory=list)

    @property
    def xy(self) -> np.ndarray:
        return self.pixels[:, ::-1].mean(axis=0).astype(np.float64)


@dataclass
class Edge:
    """A pixel chain between two nodes; pruning marks it dead rather than deleting it, so
    edge ids stay list indices."""

    id: int
    u: int
    v: int
    pixels: np.ndarray  # (m, 2) row, col, from node u to node v (node pixels included)
    loop: bool = False  # a closed skeleton loop with no node on it
    alive: bool = True

    @property
    def length(self) -> float:
        if len(self.pixels) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(self.pixels, axis=0), axis=1).sum())


@dataclass
class SkeletonGraph:
    """Nodes and edges of one skeleton; only alive edges count as incident."""

    shape: tuple[int, int]
    nodes: list[Node]
    edges: list[Edge]

    def alive_edges(self) -> list[Edge]:
        return [e for e in self.edges if e.alive]

    def incident(self, nid: int) -> list[Edge]:
        return [self.edges[i] for i in self.nodes[nid].edges if self.edges[i].alive]

    def degree(self, nid: int) -> int:
        return sum(2 if e.u == e.v else 1 for e in self.incident(nid))


@dataclass
class _Pixels:
    """The skeleton's pixels, numbered 0..n-1 in raster order, with their 8-neighbours."""

    rows: np.ndarray
    cols: np.ndarray
    index: np.ndarray
    """Flat position in the 1-px padded image → pixel number (-1 off the skeleton)."""
    padded_width: int
    nbrs: list[list[int]]
    deg: np.ndarray

    def number(self, r: int, c: int) -> int:
        """Pixel number of (row, col)."""
        return int(self.index[(r + 1) * self.padded_width + c + 1])


def _pixels(skel: np.ndarray) -> _Pixels:
    """Number the skeleton pixels and list their neighbours (CSR, then per-pixel lists)."""
    h, w = skel.shape
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = skel
    wp = w + 2
    flat = np.flatnonzero(pad)
    n = len(flat)
    index = np.full(pad.size, -1, dtype=np.int64)
    index[flat] = np.arange(n)
    src_l, dst_l = [], []
    for dr, dc in _OFFSETS:
        nb = flat + dr * wp + dc
        ok = pad.ravel()[nb]
        src_l.append(np.nonzero(ok)[0])
        dst_l.append(index[nb[ok]])
    src = np.concatenate(src_l) if src_l else np.zeros(0, np.int64)
    dst = np.concatenate(dst_l) if dst_l else np.zeros(0, np.int64)
    order = np.argsort(src, kind="stable")
    src, dst = src[order], dst[order]
    deg = np.bincount(src, minlength=n)
    ptr = np.concatenate([[0], np.cumsum(deg)])
    nbrs: list[list[int]] = [[] for _ in range(n)]
    dst_list = dst.tolist()
    ptr_list = ptr.tolist()
    for i in range(n):
        nbrs[i] = dst_list[ptr_list[i]:ptr_list[i + 1]]
    return _Pixels(flat // wp - 1, flat % wp - 1, index, wp, nbrs, deg)


def _nodes(px: _Pixels, shape: tuple[int, int]) -> tuple[list[Node], list[int]]:
    """Nodes: clusters of branch pixels, then single end pixels and isolated dots; and the node
    of every pixel (-1 for the interior pixels of edges)."""
    rows, cols, deg = px.rows, px.cols, px.deg
    node_of = np.full(len(deg), -1, dtype=np.int64)
    nodes: list[Node] = []
    branch = np.zeros(shape, dtype=bool)
    bidx = np.nonzero(deg >= 3)[0]
    branch[rows[bidx], cols[bidx]] = True
    lab, nlab = ndimage.label(branch, structure=np.ones((3, 3), dtype=bool))
    if nlab:
        lab_of = lab[rows[bidx], cols[bidx]] - 1
        groups = np.argsort(lab_of, kind="stable")
        counts = np.bincount(lab_of, minlength=nlab)
        starts = np.concatenate([[0], np.cumsum(counts)])
        for k in range(nlab):
            members = bidx[groups[starts[k]:starts[k + 1]]]
            nid = len(nodes)
            node_of[members] = nid
            nodes.append(Node(nid, "branch", np.stack([rows[members], cols[members]], axis=1)))
    for i in np.nonzero(deg <= 1)[0]:
        nid = len(nodes)
        node_of[i] = nid
        nodes.append(Node(nid, "end" if deg[i] == 1 else "dot", np.array([[rows[i], cols[i]]])))
    return nodes, node_of.tolist()


def _add_edge(nodes: list[Node], edges: list[Edge], px: _Pixels, path: list[int], u: int,
              v: int, loop: bool = False) -> None:
    """Append the edge along ``path`` (pixel numbers) and list it at both its nodes."""
    eid = len(edges)
    pix = np.stack([px.rows[path], px.cols[path]], axis=1)
    edges.append(Edge(eid, u, v, pix, loop=loop))
    nodes[u].edges.append(eid)
    if v != u:
        nodes[v].edges.append(eid)
    else:
        nodes[u].edges.append(eid)


def _trace_node_edges(px: _Pixels, nodes: list[Node], node_of: list[int],
                      edges: list[Edge]) -> bytearray:
    """Walk out of every node along each neighbour to the next node; each chain once.

    Returns the interior (degree-2) pixels that now lie on an edge.
    """
    nbrs = px.nbrs
    visited = bytearray(len(nbrs))
    done_steps: set[tuple[int, int]] = set()
    for node in list(nodes):
        if node.kind == "dot":
            continue
        members = [px.number(r, c) for r, c in node.pixels]
        for p in members:
            for q in nbrs[p]:
                if node_of[q] == node.id or (p, q) in done_steps:
                    continue
                path = [p, q]
                prev, cur = p, q
                while node_of[cur] < 0:
                    visited[cur] = 1
                    a, b = nbrs[cur]
                    nxt = b if a == prev else a
                    prev, cur = cur, nxt
                    path.append(cur)
                done_steps.add((cur, prev))
                done_steps.add((p, q))
                v = node_of[cur]
                if v == node.id and len(path) <= 4:
                    continue  # a pixel triangle hanging off a branch cluster, not a loop
                _add_edge(nodes, edges, px, path, node.id, v)
    return visited


def _trace_free_loops(px: _Pixels, nodes: list[Node], node_of: list[int], edges: list[Edge],
                      visited: bytearray) -> None:
    """Closed loops with no node on them: each gets a ``loop`` node and an edge to itself."""
    nbrs = px.nbrs
    deg_list = px.deg.tolist()
    for i in range(len(nbrs)):
        if deg_list[i] == 2 and not visited[i] and node_of[i] < 0:
            path = [i]
            visited[i] = 1
            prev, cur = i, nbrs[i][0]
            while cur != i:
                visited[cur] = 1
                path.append(cur)
                a, b = nbrs[cur]
                nxt = b if a == prev else a
                prev, cur = cur, nxt
            path.append(i)
            nid = len(nodes)
            nodes.append(Node(nid, "loop", np.array([[px.rows[i], px.cols[i]]])))
            _add_edge(nodes, edges, px, path, nid, nid, loop=True)


def build_graph(skel: np.ndarray) -> SkeletonGraph:
    """Trace an 8-connected skeleton (bool (H, W)) into a :class:`SkeletonGraph`."""
    h, w = skel.shape
    px = _pixels(skel)
    nodes, node_of = _nodes(px, (h, w))
    edges: list[Edge] = []
    visited = _trace_node_edges(px, nodes, node_of, edges)
    _trace_free_loops(px, nodes, node_of, edges, visited)
    return SkeletonGraph((h, w), nodes, edges)
