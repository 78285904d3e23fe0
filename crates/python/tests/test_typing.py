"""The type information is right: the stub of the extension module matches what the module
defines (mypy's stubtest), and the package type-checks with `mypy --strict`."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

CONFIG = Path(__file__).resolve().parents[1] / "pyproject.toml"


def mypy(*args: str) -> None:
    done = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"{' '.join(args)}:\n{done.stdout}{done.stderr}")


def test_stub_matches_the_extension_module():
    mypy("mypy.stubtest", "quadfit._quadfit", "--mypy-config-file", str(CONFIG))


def test_package_type_checks_strictly():
    mypy("mypy", "--config-file", str(CONFIG), "-p", "quadfit")


def test_package_ships_py_typed_and_stubs():
    import quadfit

    root = Path(quadfit.__file__).parent
    assert (root / "py.typed").is_file()
    assert (root / "_quadfit.pyi").is_file()
