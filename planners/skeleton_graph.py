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
    id: int
    kind: str  # "end" (degree 1), "branch" (cluster of degree >= 3 pixels), "dot", "loop"
    pixels: np.ndarray  # (k, 2) row, col
    edges: list[int] = field(default_factory=list)

    @property
    def xy(self) -> np.ndarray:
        return self.pixels[:, ::-1].mean(axis=0).astype(np.float64)


@dataclass
class Edge:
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
    shape: tuple[int, int]
    nodes: list[Node]
    edges: list[Edge]

    def alive_edges(self) -> list[Edge]:
        return [e for e in self.edges if e.alive]

    def incident(self, nid: int) -> list[Edge]:
        return [self.edges[i] for i in self.nodes[nid].edges if self.edges[i].alive]

    def degree(self, nid: int) -> int:
        return sum(2 if e.u == e.v else 1 for e in self.incident(nid))


def build_graph(skel: np.ndarray) -> SkeletonGraph:
    """Trace an 8-connected skeleton (bool (H, W)) into a :class:`SkeletonGraph`."""
    h, w = skel.shape
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = skel
    wp = w + 2
    flat = np.flatnonzero(pad)
    n = len(flat)
    index = np.full(pad.size, -1, dtype=np.int64)
    index[flat] = np.arange(n)
    # CSR neighbour lists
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
    rows = flat // wp - 1
    cols = flat % wp - 1
    nbrs: list[list[int]] = [[] for _ in range(n)]
    dst_list = dst.tolist()
    ptr_list = ptr.tolist()
    for i in range(n):
        nbrs[i] = dst_list[ptr_list[i]:ptr_list[i + 1]]
    deg_list = deg.tolist()

    # node pixels: clusters of branch pixels, single end pixels, isolated dots
    node_of = np.full(n, -1, dtype=np.int64)
    nodes: list[Node] = []
    branch = np.zeros((h, w), dtype=bool)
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
    node_of_list = node_of.tolist()

    edges: list[Edge] = []
    visited = bytearray(n)  # interior (degree-2) pixels already on an edge
    done_steps: set[tuple[int, int]] = set()

    def add_edge(path: list[int], u: int, v: int, loop: bool = False) -> None:
        eid = len(edges)
        pix = np.stack([rows[path], cols[path]], axis=1)
        edges.append(Edge(eid, u, v, pix, loop=loop))
        nodes[u].edges.append(eid)
        if v != u:
            nodes[v].edges.append(eid)
        else:
            nodes[u].edges.append(eid)

    for node in list(nodes):
        if node.kind == "dot":
            continue
        members = [int(index[(r + 1) * wp + c + 1]) for r, c in node.pixels]
        for p in members:
            for q in nbrs[p]:
                if node_of_list[q] == node.id or (p, q) in done_steps:
                    continue
                path = [p, q]
                prev, cur = p, q
                while node_of_list[cur] < 0:
                    visited[cur] = 1
                    a, b = nbrs[cur]
                    nxt = b if a == prev else a
                    prev, cur = cur, nxt
                    path.append(cur)
                done_steps.add((cur, prev))
                done_steps.add((p, q))
                v = node_of_list[cur]
                if v == node.id and len(path) <= 4:
                    continue  # a pixel triangle hanging off a branch cluster, not a loop
                add_edge(path, node.id, v)
    # closed loops with no node on them
    for i in range(n):
        if deg_list[i] == 2 and not visited[i] and node_of_list[i] < 0:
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
            nodes.append(Node(nid, "loop", np.array([[rows[i], cols[i]]])))
            add_edge(path, nid, nid, loop=True)
    return SkeletonGraph((h, w), nodes, edges)
