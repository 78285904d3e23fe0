"""Generated test meshes, shared by the test suite and the benchmark (bench/)."""

from __future__ import annotations

from typing import Tuple

import numpy as np


def icosphere(level: int, radius: float = 1.0) -> Tuple[np.ndarray, np.ndarray]:
    """The icosahedron subdivided `level` times, projected to the sphere of `radius`:
    10·4^level + 2 vertices, faces counter-clockwise seen from outside (int64)."""
    t = (1.0 + 5.0**0.5) / 2.0
    V = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
        dtype=np.float64,
    )
    F = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]],
        dtype=np.int64,
    )
    V /= np.linalg.norm(V, axis=1)[:, None]
    for _ in range(level):
        edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = V[unique[:, 0]] + V[unique[:, 1]]
        mid /= np.linalg.norm(mid, axis=1)[:, None]
        m = len(F)
        a, b, c = F[:, 0], F[:, 1], F[:, 2]
        inverse = inverse.reshape(-1) + len(V)
        ab, bc, ca = inverse[:m], inverse[m : 2 * m], inverse[2 * m :]
        V = np.concatenate([V, mid])
        F = np.concatenate(
            [np.stack(x, axis=1) for x in ([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca])]
        )
    return V * radius, F
