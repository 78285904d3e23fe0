# Type stubs of the Rust extension module (crates/python/src). The public, documented API is
# the pure-Python layer of the package (quadfit/__init__.py and its modules).
from os import PathLike
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__all__ = ["_panic_for_test", "curvature", "fair", "info", "operator", "read_mesh"]

_F64 = npt.NDArray[np.float64]
_CsrParts = Tuple[_F64, npt.NDArray[Any], npt.NDArray[Any], Tuple[int, int]]

def read_mesh(
    path: Union[str, PathLike[str]],
) -> Tuple[_F64, npt.NDArray[np.int64], str, str]: ...
def info(v: npt.NDArray[Any], f: npt.NDArray[Any]) -> str: ...
def curvature(
    v: npt.NDArray[Any], f: npt.NDArray[Any], scheme: str
) -> Tuple[
    _F64,
    _F64,
    _F64,
    _F64,
    _F64,
    _F64,
    _F64,
    npt.NDArray[np.uint8],
    npt.NDArray[np.bool_],
    npt.NDArray[np.bool_],
]: ...
def operator(
    v: npt.NDArray[Any], f: npt.NDArray[Any], name: str, scheme: Optional[str] = None
) -> _CsrParts: ...
def fair(
    v: npt.NDArray[Any],
    f: npt.NDArray[Any],
    steps: int,
    args_callback: Optional[Any],
    flow: str,
    dt: float,
    relative_dt: bool,
    spontaneous_curvature: Optional[float],
    stepping: str,
    redistribution: bool,
    fix_boundary: str,
    preserve: Optional[str],
    adaptive: bool,
    energy_tolerance: float,
    scheme: Optional[str],
    roughness_penalty: Optional[float],
    solver: str,
    preconditioner: str,
    model_refresh: int,
) -> Tuple[_F64, Dict[str, npt.NDArray[Any]], Optional[str]]: ...
def _panic_for_test(message: str) -> None: ...
