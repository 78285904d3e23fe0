"""The fitted operators and the cotangent baselines as ``scipy.sparse.csr_matrix``."""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np
import numpy.typing as npt
import scipy.sparse

from . import _quadfit


def _csr(
    parts: Tuple[npt.NDArray[np.float64], npt.NDArray[Any], npt.NDArray[Any], Tuple[int, int]],
) -> scipy.sparse.csr_matrix:
    """The matrix of the CSR arrays the extension wrote (no copy: scipy keeps the arrays)."""
    data, indices, indptr, shape = parts
    return scipy.sparse.csr_matrix((data, indices, indptr), shape=shape, copy=False)


def laplace_beltrami(
    V: npt.NDArray[Any], F: npt.NDArray[Any], scheme: str = "adaptive"
) -> scipy.sparse.csr_matrix:
    """The Laplace–Beltrami operator Δ of the quadratic fit, shape (N, N): ``(L @ f)[i]``
    approximates ``Δf(x_i)``; ``L @ V`` gives ``2 H n`` per vertex. Rows sum to zero; not
    symmetric. ``V``: float64/float32 (N, 3); ``F``: integer (M, 3), an oriented manifold;
    ``scheme``: ``"adaptive"`` (default: the narrowest stencils), ``"paper"``, ``"cubic"`` or
    ``"corrected"`` (see :func:`curvature`; the last two have 2-ring stencils, about 19 entries
    a row).

    Returns a ``scipy.sparse.csr_matrix`` of float64 with sorted column indices (int32 when
    the matrix fits, else int64), written straight from the assembly's arrays. Raises
    ``TypeError``/``ValueError`` for bad arguments (see the package docstring)."""
    return _csr(_quadfit.operator(V, F, "laplace", scheme))


def giaquinta_hildebrandt(
    V: npt.NDArray[Any], F: npt.NDArray[Any], scheme: str = "adaptive"
) -> scipy.sparse.csr_matrix:
    """The Giaquinta–Hildebrandt operator □ of the quadratic fit, shape (N, N): ``B @ V``
    gives ``2 K n`` per vertex. Rows sum to zero. Arguments as for
    :func:`laplace_beltrami`.

    Returns a ``scipy.sparse.csr_matrix`` of float64 with sorted column indices (int32 when
    the matrix fits, else int64), written straight from the assembly's arrays. Raises
    ``TypeError``/``ValueError`` for bad arguments (see the package docstring)."""
    return _csr(_quadfit.operator(V, F, "gh", scheme))


def gradient(
    V: npt.NDArray[Any], F: npt.NDArray[Any], scheme: str = "adaptive"
) -> scipy.sparse.csr_matrix:
    """The tangential gradient ∇ of the quadratic fit, shape (3N, N), stacked
    ``[G_x; G_y; G_z]``: row ``c*N + i`` gives component ``c`` of ``∇f(x_i)``, so
    ``(G @ f).reshape(3, N).T`` is the (N, 3) gradient field. Arguments as for
    :func:`laplace_beltrami`.

    Returns a ``scipy.sparse.csr_matrix`` of float64 with sorted column indices (int32 when
    the matrix fits, else int64), written straight from the assembly's arrays. Raises
    ``TypeError``/``ValueError`` for bad arguments (see the package docstring)."""
    return _csr(_quadfit.operator(V, F, "grad", scheme))


def diamond(
    V: npt.NDArray[Any], F: npt.NDArray[Any], scheme: str = "adaptive"
) -> scipy.sparse.csr_matrix:
    """The second tangential operator ◇ of the quadratic fit, shape (3N, N), stacked
    ``[D_x; D_y; D_z]`` like :func:`gradient`. Arguments as for
    :func:`laplace_beltrami`.

    Returns a ``scipy.sparse.csr_matrix`` of float64 with sorted column indices (int32 when
    the matrix fits, else int64), written straight from the assembly's arrays. Raises
    ``TypeError``/``ValueError`` for bad arguments (see the package docstring)."""
    return _csr(_quadfit.operator(V, F, "diamond", scheme))


def cotan_laplacian(V: npt.NDArray[Any], F: npt.NDArray[Any]) -> scipy.sparse.csr_matrix:
    """The classical cotangent Laplacian ``L`` (baseline), shape (N, N): symmetric, negative
    semi-definite, rows summing to zero, ``L_ij = ½ (cot α_ij + cot β_ij)``; ``L @ f``
    approximates ``A_i Δf`` with the areas of :func:`mixed_voronoi_areas` (libigl's
    ``cotmatrix``). Needs no manifold: ``V`` float64/float32 (N, 3), ``F`` integer (M, 3).

    Returns a ``scipy.sparse.csr_matrix`` of float64 with sorted column indices (int32 when
    the matrix fits, else int64), written straight from the assembly's arrays. Raises
    ``TypeError``/``ValueError`` for bad arguments (see the package docstring)."""
    return _csr(_quadfit.operator(V, F, "cotan"))


def mixed_voronoi_areas(V: npt.NDArray[Any], F: npt.NDArray[Any]) -> scipy.sparse.csr_matrix:
    """The diagonal mass matrix ``M`` of the mixed Voronoi areas (Meyer et al. 2003; libigl's
    ``massmatrix`` with ``MASSMATRIX_TYPE_VORONOI``), shape (N, N); its diagonal sums to the
    area of the faces. Arguments as for :func:`cotan_laplacian`.

    Returns a ``scipy.sparse.csr_matrix`` of float64 with sorted column indices (int32 when
    the matrix fits, else int64), written straight from the assembly's arrays. Raises
    ``TypeError``/``ValueError`` for bad arguments (see the package docstring)."""
    return _csr(_quadfit.operator(V, F, "mass"))
