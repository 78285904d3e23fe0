"""The operators as scipy.sparse matrices: the identities of the fit (Δx = 2Hn, □x = 2Kn,
∇x = I − nnᵀ, zero row sums), the layout (CSR, int32, sorted, shapes), the baselines, and
scipy.sparse.linalg solving (I − τL)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg

import quadfit
from conftest import grid, icosphere

OPERATORS = [quadfit.laplace_beltrami, quadfit.giaquinta_hildebrandt, quadfit.gradient,
             quadfit.diamond, quadfit.cotan_laplacian, quadfit.mixed_voronoi_areas]


@pytest.mark.parametrize("op", OPERATORS, ids=lambda f: f.__name__)
def test_layout_is_csr_with_int32_sorted_indices(sphere, op):
    V, F = sphere
    A = op(V, F)
    n = len(V)
    assert isinstance(A, scipy.sparse.csr_matrix)
    assert A.shape == ((3 * n, n) if op in (quadfit.gradient, quadfit.diamond) else (n, n))
    assert A.dtype == np.float64
    assert A.indices.dtype == np.int32 and A.indptr.dtype == np.int32
    assert A.has_sorted_indices
    A.check_format(full_check=True)
    assert np.isfinite(A.data).all()


@pytest.mark.parametrize("scheme", ["adaptive", "paper", "cubic", "corrected"])
def test_laplace_of_positions_is_twice_h_times_normal(spot_path, scheme):
    V, F = quadfit.read_mesh(spot_path)
    c = quadfit.curvature(V, F, scheme=scheme)
    L = quadfit.laplace_beltrami(V, F, scheme=scheme)
    B = quadfit.giaquinta_hildebrandt(V, F, scheme=scheme)
    scale_h = np.abs(c.H).max()
    np.testing.assert_allclose(L @ V, 2 * c.H[:, None] * c.normals, rtol=0, atol=1e-9 * scale_h)
    np.testing.assert_allclose(B @ V, 2 * c.K[:, None] * c.normals, rtol=0,
                               atol=1e-9 * np.abs(c.K).max())
    ones = np.ones(len(V))
    assert np.abs(L @ ones).max() < 1e-9 * scale_h
    assert np.abs(B @ ones).max() < 1e-9 * np.abs(c.K).max()


def test_sphere_curvature_is_minus_one_and_one():
    V, F = icosphere(4)
    c = quadfit.curvature(V, F)
    np.testing.assert_allclose(c.H, -1.0, atol=2e-3)
    np.testing.assert_allclose(c.K, 1.0, atol=4e-3)
    # The default (corrected) scheme's normal is third order: 2.9e-5 at this level.
    np.testing.assert_allclose(c.normals, V, atol=1e-4)
    np.testing.assert_allclose(quadfit.curvature(V, F, scheme="adaptive").normals, V, atol=1e-6)
    assert (c.k1 >= c.k2).all()
    np.testing.assert_allclose(c.H, (c.k1 + c.k2) / 2, atol=1e-12)
    L = quadfit.laplace_beltrami(V, F)
    np.testing.assert_allclose(L @ V, -2 * V, atol=5e-3)


def test_gradient_of_positions_is_the_tangent_projector(spot_path):
    V, F = quadfit.read_mesh(spot_path)
    n = len(V)
    G = quadfit.gradient(V, F)
    normals = quadfit.curvature(V, F, scheme="adaptive").normals  # the operators' scheme
    # grad[c, i, d] = component c of ∇ x_d at vertex i.
    grad = (G @ V).reshape(3, n, 3)
    expected = np.eye(3)[:, None, :] - normals.T[:, :, None] * normals[None, :, :]
    np.testing.assert_allclose(grad, expected, atol=1e-9)
    assert np.abs(G @ np.ones(n)).max() < 1e-9 * np.abs(G.data).max()


def test_diamond_is_stacked_like_the_gradient_and_kills_constants(spot_path):
    V, F = quadfit.read_mesh(spot_path)
    n = len(V)
    D, G = quadfit.diamond(V, F), quadfit.gradient(V, F)
    assert D.shape == G.shape == (3 * n, n)
    np.testing.assert_array_equal(D.indptr, G.indptr)
    np.testing.assert_array_equal(D.indices, G.indices)
    assert np.abs(D @ np.ones(n)).max() < 1e-9 * np.abs(D.data).max()
    assert not np.allclose(D.data, G.data)


def test_cotan_baselines():
    V, F = icosphere(4)
    L, M = quadfit.cotan_laplacian(V, F), quadfit.mixed_voronoi_areas(V, F)
    assert abs(L - L.T).max() == 0
    assert np.abs(L @ np.ones(len(V))).max() < 1e-12
    assert (M.diagonal() > 0).all() and M.nnz == len(V)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    assert M.diagonal().sum() == pytest.approx(area, rel=1e-12)
    # M⁻¹ L x ≈ Δx = −2x on the unit sphere.
    np.testing.assert_allclose((L @ V) / M.diagonal()[:, None], -2 * V, atol=2e-2)


def test_cotan_needs_no_manifold():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])  # three faces on edge 0-1
    with pytest.raises(ValueError, match="cannot build connectivity"):
        quadfit.laplace_beltrami(V, F)
    L = quadfit.cotan_laplacian(V, F)
    assert L.shape == (5, 5) and np.abs(L @ np.ones(5)).max() < 1e-12


def test_scipy_solves_implicit_mean_curvature_step():
    """(I − τL) x' = x, one implicit mean curvature flow step, with SciPy's direct and
    iterative solvers: the sphere shrinks by the expected factor (x_t = 2Hn = −2x)."""
    V, F = icosphere(4)
    L = quadfit.laplace_beltrami(V, F)
    tau = 1e-3
    A = (scipy.sparse.identity(len(V), format="csr") - tau * L).tocsc()
    X = scipy.sparse.linalg.spsolve(A, V)
    assert np.isfinite(X).all()
    np.testing.assert_allclose(A @ X, V, atol=1e-10)
    radius = np.linalg.norm(X, axis=1)
    np.testing.assert_allclose(radius, 1 / (1 + 2 * tau), rtol=2e-4)
    x, info = scipy.sparse.linalg.bicgstab(A, V[:, 2], rtol=1e-12, atol=0)
    assert info == 0
    np.testing.assert_allclose(x, X[:, 2], atol=1e-9)


def test_open_mesh_operators_and_boundary_flags():
    V, F = grid(12)
    c = quadfit.curvature(V, F, scheme="adaptive")  # the operators' default scheme
    boundary = (np.abs(V[:, 0]) == 0.5) | (np.abs(V[:, 1]) == 0.5)
    np.testing.assert_array_equal(c.boundary, boundary)
    # z = (x² + y²)/2: H = 1 (upward normal), K = 1 at the apex.
    apex = np.argmin(np.linalg.norm(V[:, :2], axis=1))
    assert c.H[apex] == pytest.approx(1.0, abs=2e-3) and c.K[apex] == pytest.approx(1.0, abs=2e-3)
    L = quadfit.laplace_beltrami(V, F)
    np.testing.assert_allclose(L @ V, 2 * c.H[:, None] * c.normals, atol=1e-9)
