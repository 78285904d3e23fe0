"""The package computes what the `quadfit` command writes, to the last bit: curvature CSV,
Matrix Market operators, `info --json`, and `fair` (positions and log); and `fair` offers
every option of `quadfit fair`."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import quadfit
from conftest import DATA, SHARED_MESHES, grid, run_cli

MESHES = ["spot", "open-grid"]
SHARED = sorted(SHARED_MESHES.glob("*.obj")) if SHARED_MESHES.is_dir() else []


def bits(a: np.ndarray) -> np.ndarray:
    """The float64 values as their 64-bit patterns (so that -0.0 != 0.0 and NaN == NaN)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def read_csv(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    return {name: values[:, k] for k, name in enumerate(header)}


def write_obj(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    """An OBJ with the exact decimal form of every coordinate (repr round-trips)."""
    with open(path, "w") as f:
        f.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in V.tolist())
        f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F.tolist())


def mesh_file(name: str, tmp_path: Path) -> Path:
    """Spot (closed), or an open jittered grid on a paraboloid written as OBJ."""
    if name == "spot":
        return DATA / "spot.obj"
    V, F = grid(16)
    V[:, :2] += np.random.default_rng(1).uniform(-0.01, 0.01, (len(V), 2))
    path = tmp_path / "grid.obj"
    write_obj(path, V, F)
    return path


@pytest.mark.parametrize("name", MESHES)
def test_default_schemes_agree_with_the_cli(quadfit_cli, tmp_path, name):
    """``quadfit curvature`` and ``quadfit.curvature`` share their default scheme (corrected)."""
    mesh = mesh_file(name, tmp_path)
    out = tmp_path / "c.csv"
    run_cli(quadfit_cli, "curvature", str(mesh), "-o", str(out), "--format", "csv")
    cli = read_csv(out)
    V, F = quadfit.read_mesh(mesh)
    for c in (quadfit.curvature(V, F), quadfit.curvature(V, F, scheme="corrected")):
        np.testing.assert_array_equal(bits(c.H), bits(cli["H"]))
        np.testing.assert_array_equal(bits(c.K), bits(cli["K"]))


@pytest.mark.parametrize("scheme", ["adaptive", "paper", "cubic", "corrected"])
@pytest.mark.parametrize("name", MESHES)
def test_curvature_matches_cli_csv_bit_for_bit(quadfit_cli, tmp_path, name, scheme):
    mesh = mesh_file(name, tmp_path)
    out = tmp_path / "c.csv"
    run_cli(quadfit_cli, "curvature", str(mesh), "-o", str(out), "--format", "csv", "--scheme", scheme)
    cli = read_csv(out)
    V, F = quadfit.read_mesh(mesh)
    c = quadfit.curvature(V, F, scheme=scheme)
    assert c.boundary.any() == (name == "open-grid")
    ours = {"H": c.H, "K": c.K, "k1": c.k1, "k2": c.k2,
            "nx": c.normals[:, 0], "ny": c.normals[:, 1], "nz": c.normals[:, 2]}
    assert list(cli) == list(ours)
    for name, values in ours.items():
        assert values.shape == (len(V),)
        np.testing.assert_array_equal(bits(values), bits(cli[name]), err_msg=name)


@pytest.mark.skipif(not SHARED, reason=f"no shared meshes at {SHARED_MESHES}")
def test_curvature_matches_cli_on_the_shared_meshes(quadfit_cli, tmp_path):
    """Every shared mesh that needs no repair (the others are refused alike by both)."""
    compared = 0
    for mesh in SHARED:
        V, F = quadfit.read_mesh(mesh)
        try:
            c = quadfit.curvature(V, F)
        except ValueError as e:
            assert "cannot build connectivity" in str(e)
            continue
        out = tmp_path / f"{mesh.stem}.csv"
        run_cli(quadfit_cli, "curvature", str(mesh), "-o", str(out))
        cli = read_csv(out)
        np.testing.assert_array_equal(bits(c.H), bits(cli["H"]), err_msg=mesh.name)
        np.testing.assert_array_equal(bits(c.K), bits(cli["K"]), err_msg=mesh.name)
        compared += 1
    assert compared >= 3


@pytest.mark.parametrize(
    "op,function",
    [("laplace", quadfit.laplace_beltrami), ("gh", quadfit.giaquinta_hildebrandt),
     ("grad", quadfit.gradient), ("diamond", quadfit.diamond), ("cotan", quadfit.cotan_laplacian)],
)
def test_operators_match_cli_matrix_market(quadfit_cli, tmp_path, spot_path, op, function):
    out = tmp_path / f"{op}.mtx"
    run_cli(quadfit_cli, "assemble", str(spot_path), "--op", op, "-o", str(out))
    cli = scipy.sparse.csr_matrix(scipy.io.mmread(str(out)))
    cli.sort_indices()
    V, F = quadfit.read_mesh(spot_path)
    ours = function(V, F)
    assert ours.shape == cli.shape
    np.testing.assert_array_equal(ours.indptr, cli.indptr)
    np.testing.assert_array_equal(ours.indices, cli.indices)
    np.testing.assert_array_equal(bits(ours.data), bits(cli.data))


@pytest.mark.parametrize(
    "mesh", [DATA / "spot.obj", DATA / "topology" / "nonmanifold_edge.obj", DATA / "topology" / "flipped_face.obj",
     DATA / "topology" / "mobius.obj"],
    ids=lambda p: p.stem,
)
def test_info_matches_cli_json(quadfit_cli, mesh):
    if not mesh.is_file():
        pytest.fail(f"missing fixture {mesh}")
    cli = json.loads(run_cli(quadfit_cli, "info", str(mesh), "--json"))
    V, F = quadfit.read_mesh(mesh)
    ours = quadfit.info(V, F)
    for key in ("path", "format", "read_report"):
        assert ours.pop(key) is None
        cli.pop(key)
    assert ours == cli


def test_read_report_matches_cli_json(quadfit_cli):
    mesh = DATA / "tristrips_be.ply"
    cli = json.loads(run_cli(quadfit_cli, "info", str(mesh), "--json"))
    V, F, report = quadfit.read_mesh(mesh, report=True)
    assert report.pop("format") == cli["format"] == "PLY"
    assert report == cli["read_report"]
    assert report["triangles_from_strips"] > 0
    assert (len(V), len(F)) == (cli["vertices"], cli["faces"])


def fair_cli_options(cli: Path) -> set:
    """The long options of `quadfit fair --help`."""
    text = run_cli(cli, "fair", "--help")
    return set(re.findall(r"--([a-z][a-z0-9-]*)", text))


def test_fair_offers_every_option_of_the_cli(quadfit_cli):
    """Kept in step: every `quadfit fair` option is a keyword of `quadfit.fair`, except those
    about files, replaced by the return value and the callback, and --repair and --weld, which
    change the vertex count (an array API returns positions on the faces it was given)."""
    import inspect

    not_for_arrays = {"output", "log", "every", "frames", "force", "repair", "weld", "help"}
    keywords = set(inspect.signature(quadfit.fair).parameters)
    cli = fair_cli_options(quadfit_cli)
    assert "spontaneous-curvature" in cli
    flags = {"no-redistribution": "redistribution"}
    missing = {o for o in cli - not_for_arrays if flags.get(o, o.replace("-", "_")) not in keywords}
    assert not missing, f"quadfit fair options that quadfit.fair lacks: {sorted(missing)}"
    help_text = run_cli(quadfit_cli, "fair", "--help")
    for flow in ("mcf", "surface-diffusion", "willmore", "helfrich", "total-curvature"):
        assert flow in help_text
        quadfit.fair(*quadfit.read_mesh(DATA / "spot.obj"), flow=flow, steps=0, dt=1e-6,
                     spontaneous_curvature=-1.0 if flow == "helfrich" else None)


@pytest.mark.parametrize(
    "flow,dt,extra",
    [("mcf", "1e-3", ["--preserve", "volume"]), ("willmore", "1e-6", []),
     ("helfrich", "1e-6", ["--spontaneous-curvature", "-1", "--no-redistribution"])],
)
def test_fair_matches_cli_bit_for_bit(quadfit_cli, tmp_path, spot_path, flow, dt, extra):
    out, log = tmp_path / "out.ply", tmp_path / "log.csv"
    run_cli(quadfit_cli, "fair", str(spot_path), "-o", str(out), "--flow", flow, "--steps", "3",
            "--dt", dt, "--relative-dt", "--log", str(log), *extra)
    V, F = quadfit.read_mesh(spot_path)
    kwargs = dict(flow=flow, steps=3, dt=float(dt), relative_dt=True)
    if "--preserve" in extra:
        kwargs["preserve"] = "volume"
    if "--spontaneous-curvature" in extra:
        kwargs["spontaneous_curvature"] = -1.0
        kwargs["redistribution"] = False
    V2, ours = quadfit.fair(V, F, **kwargs)
    Vc, Fc = quadfit.read_mesh(out)
    np.testing.assert_array_equal(Fc, F)
    np.testing.assert_array_equal(bits(V2), bits(Vc))
    cli = read_csv(log)
    assert set(ours) == set(cli)
    for name, values in ours.items():
        np.testing.assert_array_equal(bits(values.astype(np.float64)), bits(cli[name]), err_msg=name)
