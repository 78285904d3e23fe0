"""Per-vertex curvature from the quadratic fit."""

from __future__ import annotations

from typing import Any, NamedTuple, Tuple

import numpy as np
import numpy.typing as npt

from . import _quadfit

#: Names of the codes in ``Curvature.status``: ``status[i] == 0`` is ``"one_ring"`` (the
#: paper's fit of the one-ring), 1 ``"extended"`` (adaptive scheme: 2-ring added), 2
#: ``"cubic"`` (cubic and corrected schemes), 3 ``"unfittable"`` (no fit possible: zeros), 4 ``"isolated"``
#: (in no face: zeros).
STATUS_NAMES: Tuple[str, ...] = ("one_ring", "extended", "cubic", "unfittable", "isolated")


class Curvature(NamedTuple):
    """Per-vertex results of :func:`curvature`, each an array with one row per vertex of
    ``V`` (N vertices), in input order. Unfittable and isolated vertices get zeros, never
    NaN."""

    #: float64 (N,): mean curvature ``H = (k1 + k2) / 2`` (``-1/r`` on a sphere of radius r).
    H: npt.NDArray[np.float64]
    #: float64 (N,): Gaussian curvature ``K = k1 k2``.
    K: npt.NDArray[np.float64]
    #: float64 (N,): larger principal curvature.
    k1: npt.NDArray[np.float64]
    #: float64 (N,): smaller principal curvature (``k1 >= k2``).
    k2: npt.NDArray[np.float64]
    #: float64 (N, 3): unit outward normals (zero for isolated vertices).
    normals: npt.NDArray[np.float64]
    #: float64 (N, 3): unit principal direction of ``k1``.
    d1: npt.NDArray[np.float64]
    #: float64 (N, 3): unit principal direction of ``k2``.
    d2: npt.NDArray[np.float64]
    #: uint8 (N,): how each vertex was fitted, a code into :data:`STATUS_NAMES`.
    status: npt.NDArray[np.uint8]
    #: bool (N,): the fit is the minimum-norm solution of a rank-deficient system (flagged,
    #: not accurate; the paper scheme at valence 3 and 4).
    rank_deficient: npt.NDArray[np.bool_]
    #: bool (N,): the vertex lies on the boundary (open fan).
    boundary: npt.NDArray[np.bool_]


def curvature(
    V: npt.NDArray[Any], F: npt.NDArray[Any], scheme: str = "corrected"
) -> Curvature:
    """Mean, Gaussian and principal curvatures, normals and principal directions of every
    vertex, from the quadratic fit of its neighbourhood (what ``quadfit curvature`` writes,
    bit for bit).

    ``V``: float64/float32 array (N, 3); ``F``: integer array (M, 3); the mesh must be an
    oriented manifold (with or without boundary). ``scheme``: ``"corrected"`` (default, as
    ``quadfit curvature``: the one-ring quadratic fit corrected for the cubic terms by the cubic
    fit of the 2-ring; second-order H and K on regular, jittered, valence-irregular and random
    meshes, about 3x the adaptive scheme's time), ``"adaptive"`` (the paper's one-ring fit,
    plus the 2-ring where that is rank deficient or ill-conditioned; first order on jittered
    non-spherical meshes), ``"paper"`` (Algorithm 3.1 exactly) or ``"cubic"`` (weighted cubic
    fit of the 2-ring: second order everywhere, a larger error than ``"corrected"``).

    Returns a :class:`Curvature` (H, K, k1, k2 float64 (N,); normals, d1, d2 float64 (N, 3);
    status uint8 (N,); rank_deficient, boundary bool (N,)).

    Raises ``TypeError``/``ValueError`` for bad arguments (see the package docstring),
    ``ValueError`` when the mesh is not an oriented manifold.
    """
    return Curvature(*_quadfit.curvature(V, F, scheme))
