"""Every bad input raises the documented exception, with a message naming the argument; the
accepted layouts (float32, Fortran order, any integer dtype) give the same results; a Rust
panic arrives as RuntimeError."""

from __future__ import annotations

import numpy as np
import pytest

import quadfit
from conftest import DATA, icosphere

V0, F0 = icosphere(1)


def with_v(v):
    return v, F0


def with_f(f):
    return V0, f


def nan_at(value, i=5, c=1):
    V = V0.copy()
    V[i, c] = value
    return V


def f_with(value, m=3, c=2):
    F = F0.copy()
    F[m, c] = value
    return F


def huge_u64():
    F = F0.astype(np.uint64)
    F[0, 0] = 2**63
    return F


# (case id, (V, F), exception, words the message must contain)
BAD = [
    ("V list", with_v(V0.tolist()), TypeError, ["V", "numpy.ndarray", "list"]),
    ("V int dtype", with_v(V0.astype(np.int64)), TypeError, ["V", "float64 or float32", "int64"]),
    ("V complex", with_v(V0.astype(complex)), TypeError, ["V", "complex128"]),
    ("V big-endian", with_v(V0.astype(">f8")), TypeError, ["V", "native byte order"]),
    ("V 1-d", with_v(V0.ravel()), ValueError, ["V", "shape (N, 3)", "(126,)"]),
    ("V (N, 2)", with_v(V0[:, :2]), ValueError, ["V", "shape (N, 3)", "(42, 2)"]),
    ("V (N, 3, 1)", with_v(V0[:, :, None]), ValueError, ["V", "shape (N, 3)"]),
    ("V nan", with_v(nan_at(np.nan)), ValueError, ["V[5, 1]", "nan", "finite"]),
    ("V inf", with_v(nan_at(np.inf)), ValueError, ["V[5, 1]", "inf", "finite"]),
    ("V -inf", with_v(nan_at(-np.inf, 0, 2)), ValueError, ["V[0, 2]", "-inf"]),
    ("V too few", (V0[:2], np.zeros((0, 3), dtype=np.int64)), ValueError, ["V", "2 vertices", "at least 3"]),
    ("V empty", (np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)), ValueError, ["V", "0 vertices"]),
    ("F None", with_f(None), TypeError, ["F", "numpy.ndarray", "NoneType"]),
    ("F float dtype", with_f(F0.astype(float)), TypeError, ["F", "integer dtype", "float64"]),
    ("F bool dtype", with_f(F0 > 3), TypeError, ["F", "integer dtype", "bool"]),
    ("F (M, 4)", with_f(np.zeros((3, 4), dtype=np.int64)), ValueError, ["F", "shape (M, 3)", "(3, 4)"]),
    ("F 1-d", with_f(F0.ravel()), ValueError, ["F", "shape (M, 3)"]),
    ("F negative", with_f(f_with(-1)), ValueError, ["F[3, 2]", "-1", "negative"]),
    ("F out of range", with_f(f_with(42)), ValueError, ["F[3, 2]", "42", "out of range", "42 vertices"]),
    ("F huge uint64", with_f(huge_u64()), ValueError, ["F[0, 0]", "9223372036854775808", "out of range"]),
    ("F repeated", with_f(np.array([[0, 1, 1]], dtype=np.int32)), ValueError, ["F[0]", "repeats vertex 1"]),
]

TAKING_MESH = [
    quadfit.curvature, quadfit.laplace_beltrami, quadfit.giaquinta_hildebrandt, quadfit.gradient,
    quadfit.diamond, quadfit.cotan_laplacian, quadfit.mixed_voronoi_areas, quadfit.info,
    lambda V, F: quadfit.fair(V, F, steps=1, dt=1e-3),
]
NAMES = ["curvature", "laplace_beltrami", "giaquinta_hildebrandt", "gradient", "diamond",
         "cotan_laplacian", "mixed_voronoi_areas", "info", "fair"]


@pytest.mark.parametrize("function", TAKING_MESH, ids=NAMES)
@pytest.mark.parametrize("case,args,error,words", BAD, ids=[b[0] for b in BAD])
def test_bad_mesh_argument(function, case, args, error, words):
    with pytest.raises(error) as raised:
        function(*args)
    assert type(raised.value) is error
    for word in words:
        assert word in str(raised.value), f"{case}: {word!r} not in {str(raised.value)!r}"


@pytest.mark.parametrize("dtype", [np.int8, np.uint8, np.int16, np.uint16, np.int32, np.uint32,
                                   np.int64, np.uint64, np.intp, np.longlong])
def test_every_integer_dtype_of_f_gives_the_same_result(dtype):
    ref = quadfit.curvature(V0, F0)
    c = quadfit.curvature(V0, F0.astype(dtype))
    np.testing.assert_array_equal(c.H, ref.H)


def test_layouts_of_v_give_the_same_result():
    V, F = icosphere(2)
    ref = quadfit.curvature(V, F)
    fortran = np.asfortranarray(V)
    assert not fortran.flags.c_contiguous
    np.testing.assert_array_equal(quadfit.curvature(fortran, F).H, ref.H)
    strided = np.zeros((len(V), 6))
    strided[:, ::2] = V
    np.testing.assert_array_equal(quadfit.curvature(strided[:, ::2], F).H, ref.H)
    np.testing.assert_array_equal(quadfit.curvature(V, np.asfortranarray(F)).H, ref.H)
    v32 = V.astype(np.float32)
    np.testing.assert_array_equal(quadfit.curvature(v32, F).H,
                                  quadfit.curvature(v32.astype(np.float64), F).H)
    readonly = V.copy()
    readonly.setflags(write=False)
    np.testing.assert_array_equal(quadfit.curvature(readonly, F).H, ref.H)


def test_topology_errors_are_value_errors_with_the_repair_hint():
    V, F = quadfit.read_mesh(DATA / "topology" / "nonmanifold_edge.obj")
    for f in (quadfit.curvature, quadfit.laplace_beltrami, quadfit.gradient):
        with pytest.raises(ValueError, match=r"V, F: cannot build connectivity.*--repair` would"):
            f(V, F)
    assert quadfit.info(V, F)["connectivity"]["built"] is False
    V, F = quadfit.read_mesh(DATA / "topology" / "mobius.obj")
    with pytest.raises(ValueError, match="no repair can fix it"):
        quadfit.curvature(V, F)


@pytest.mark.parametrize("function", [quadfit.curvature, quadfit.laplace_beltrami,
                                      quadfit.giaquinta_hildebrandt, quadfit.gradient, quadfit.diamond])
def test_unknown_scheme(function):
    with pytest.raises(ValueError, match=r'scheme must be one of "adaptive", "paper", "cubic", "corrected"; got "quartic"'):
        function(V0, F0, scheme="quartic")
    with pytest.raises(TypeError):
        function(V0, F0, scheme=3)


BAD_FAIR = [
    (dict(dt=0.0), ValueError, "dt must be a positive finite number"),
    (dict(dt=-1e-3), ValueError, "dt must be a positive finite number"),
    (dict(dt=float("nan")), ValueError, "dt must be a positive finite number"),
    (dict(dt=1e-3, steps=-1), ValueError, "steps must be a non-negative integer"),
    (dict(dt=1e-3, steps=2.5), TypeError, "steps"),
    (dict(dt=1e-3, flow="ricci"), ValueError, 'flow must be one of "mcf"'),
    (dict(dt=1e-3, flow="helfrich"), ValueError, "needs a finite spontaneous_curvature"),
    (dict(dt=1e-3, flow="helfrich", spontaneous_curvature=float("inf")), ValueError, "finite spontaneous_curvature"),
    (dict(dt=1e-3, spontaneous_curvature=1.0), ValueError, 'spontaneous_curvature is for flow="helfrich"'),
    (dict(dt=1e-3, stepping="explicit"), ValueError, 'stepping must be one of "energy", "semi-implicit"'),
    (dict(dt=1e-3, fix_boundary="c2"), ValueError, 'fix_boundary must be one of "none", "c0", "c1"'),
    (dict(dt=1e-3, preserve="mass"), ValueError, 'preserve must be one of "volume", "area"'),
    (dict(dt=1e-3, solver="cg"), ValueError, 'solver must be one of "auto", "lu", "bicgstab"'),
    (dict(dt=1e-3, preconditioner="ilu"), ValueError,
     'preconditioner must be one of "auto", "model", "cotangent"'),
    (dict(dt=1e-3, model_refresh=0), ValueError, "model_refresh must be a positive integer"),
    (dict(dt=1e-3, scheme="x"), ValueError, "scheme must be one of"),
    (dict(dt=1e-3, energy_tolerance=-1.0), ValueError, "energy_tolerance must be a non-negative number"),
    (dict(dt=1e-3, preserve="volume", fix_boundary="c0"), ValueError, "cannot be combined with fixed boundary"),
    (dict(dt=1e-3, callback=3), TypeError, "not callable"),
]


@pytest.mark.parametrize("kwargs,error,message", BAD_FAIR, ids=[str(b[0]) for b in BAD_FAIR])
def test_bad_fair_options(kwargs, error, message):
    with pytest.raises(error, match=message):
        quadfit.fair(V0, F0, **kwargs)


def test_fair_needs_dt():
    with pytest.raises(TypeError, match="dt"):
        quadfit.fair(V0, F0)  # type: ignore[call-arg]


def test_fair_refuses_zero_area_faces_and_open_volume():
    V = V0.copy()
    V[F0[0, 1]] = V[F0[0, 0]]  # a face with two coincident corners
    with pytest.raises(ValueError, match="zero-area faces"):
        quadfit.fair(V, F0, dt=1e-3)
    from conftest import grid

    Vg, Fg = grid(6)
    with pytest.raises(ValueError, match="preserving the volume needs a closed mesh"):
        quadfit.fair(Vg, Fg, dt=1e-3, preserve="volume")


def test_read_mesh_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.obj"):
        quadfit.read_mesh(tmp_path / "nope.obj")
    with pytest.raises(ValueError, match=r"nan_coordinate.obj"):
        quadfit.read_mesh(DATA / "bad" / "nan_coordinate.obj")
    with pytest.raises(ValueError, match=r"index_out_of_range.ply"):
        quadfit.read_mesh(DATA / "bad" / "index_out_of_range.ply")
    with pytest.raises(ValueError, match="unknown mesh format"):
        quadfit.read_mesh(DATA / "bad" / "garbage.bin")
    with pytest.raises(TypeError):
        quadfit.read_mesh(3)  # type: ignore[arg-type]


def test_a_rust_panic_arrives_as_runtime_error():
    with pytest.raises(RuntimeError, match=r"quadfit internal error \(a bug.*\): boom") as raised:
        quadfit._quadfit._panic_for_test("boom")
    assert type(raised.value) is RuntimeError
    # The interpreter and the module still work.
    assert quadfit.curvature(V0, F0).H.shape == (len(V0),)
