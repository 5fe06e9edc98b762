"""Connected components of an undirected graph given by its edge list, in numpy.

For :func:`pipeline.geom.meshcheck.mesh_report` (triangles joined through shared
edges), in place of ``scipy.sparse.csgraph.connected_components``, whose import (with
``scipy.sparse``) costs a cold build 0.4 s of CPU.

Hooking and pointer jumping: every round, each edge whose ends have different roots
hooks the larger root under the smaller (``np.minimum.at``), then every node jumps to
its root. Roots only ever point to smaller nodes, so no cycle forms and a component's
root is its smallest node; each round removes at least one root while any edge joins
two, and an edge whose ends share a root is dropped for good. A mesh takes a few
rounds of O(edges).
"""

from __future__ import annotations

import numpy as np


def connected_components(n: int, a, b) -> tuple[int, np.ndarray]:
    """``(count, labels)`` for nodes ``0 .. n − 1`` and edges ``(a[k], b[k])``: ``labels``
    (n,) int64 numbers the components 0, 1, … in the order of their smallest node."""
    parent = np.arange(n, dtype=np.int64)
    a = np.asarray(a, dtype=np.int64).reshape(-1)
    b = np.asarray(b, dtype=np.int64).reshape(-1)
    while len(a):
        ra, rb = parent[a], parent[b]
        live = ra != rb
        if not live.any():
            break
        a, b, ra, rb = a[live], b[live], ra[live], rb[live]
        np.minimum.at(parent, np.maximum(ra, rb), np.minimum(ra, rb))
        while True:
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped
    roots, labels = np.unique(parent, return_inverse=True)
    return len(roots), labels.astype(np.int64)
