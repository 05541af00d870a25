"""The thesis's baseline stroke order (Fig 3.2): a depth-first traversal of the stroke graph.

Roots are taken top→down, left→right; from each, the pen follows undrawn strokes through the
nodes they share, backtracking along a branch list.
"""

from __future__ import annotations

import numpy as np

from planners.types import DrawingPlan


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

