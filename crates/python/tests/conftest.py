"""Shared fixtures of the Python suite: repository paths, the `quadfit` CLI binary built from
the same tree, and small generated meshes."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Tuple

import numpy as np
import pytest

from meshes import icosphere  # noqa: F401  (re-exported for the tests)

REPO = Path(__file__).resolve().parents[3]
DATA = REPO / "tests" / "data"
SHARED_MESHES = REPO.parent / "shared" / "data" / "meshes"


def _cli_binary() -> Path:
    """The CLI: $QUADFIT_BIN (what scripts/test-all sets), else target/release/quadfit of
    $CARGO_TARGET_DIR or the workspace."""
    if os.environ.get("QUADFIT_BIN"):
        return Path(os.environ["QUADFIT_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "quadfit"


@pytest.fixture(scope="session")
def quadfit_cli() -> Path:
    """Path of the `quadfit` binary; fails (never skips) when it is missing."""
    path = _cli_binary()
    if not path.is_file():
        pytest.fail(
            f"the quadfit CLI is not at {path}: build it with "
            "`cargo build --release -p quadfit-cli` or set QUADFIT_BIN"
        )
    return path


def run_cli(cli: Path, *args: str) -> str:
    """Runs the CLI, failing the test with its stderr when it fails; returns stdout."""
    done = subprocess.run([str(cli), *args], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"quadfit {' '.join(args)} failed ({done.returncode}): {done.stderr}")
    return done.stdout


def grid(n: int = 12) -> Tuple[np.ndarray, np.ndarray]:
    """An open (n+1)×(n+1) grid on the paraboloid z = (x² + y²)/2 over [-0.5, 0.5]², faces
    counter-clockwise seen from +z (int32)."""
    x, y = np.meshgrid(np.linspace(-0.5, 0.5, n + 1), np.linspace(-0.5, 0.5, n + 1))
    V = np.stack([x.ravel(), y.ravel(), 0.5 * (x.ravel() ** 2 + y.ravel() ** 2)], axis=1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int32)
    return V, F


@pytest.fixture(scope="session")
def sphere() -> Tuple[np.ndarray, np.ndarray]:
    """The unit icosphere of level 3 (642 vertices)."""
    return icosphere(3)


@pytest.fixture(scope="session")
def spot_path() -> Path:
    """Keenan Crane's Spot (closed, genus 0, 2930 vertices), bundled with the repository."""
    return DATA / "spot.obj"
