"""Reading meshes, and the report of ``quadfit info --json``."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _quadfit


def read_mesh(
    path: Union[str, "os.PathLike[str]"], report: bool = False
) -> Union[
    Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]],
    Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], Dict[str, Any]],
]:
    """Read a triangle mesh from an OBJ, PLY (ASCII or binary, with triangle strips), OFF or
    STL file (format from the extension, else from the content).

    Polygons are fan-triangulated, faces that repeat a vertex are dropped and STL corners at
    identical positions are welded; nothing is lost silently: with ``report=True`` the reader
    says what it did.

    Returns ``(V, F)``, or ``(V, F, report)`` with ``report=True``:

    * ``V``: float64 array of shape (N, 3), the vertex positions;
    * ``F``: int64 array of shape (M, 3), the triangles;
    * ``report``: dict with ``format`` ("OBJ", "PLY", "OFF" or "STL") and the keys of
      ``quadfit info --json``'s ``read_report``: ``polygons_triangulated``,
      ``triangles_from_polygons``, ``triangles_from_strips``, ``dropped_faces``,
      ``dropped_face_locations`` (list of str), ``welded_vertices``, ``ignored``
      (dict: record kind -> count).

    Raises ``FileNotFoundError``/``PermissionError``/``OSError`` when the file cannot be
    read, ``ValueError`` (naming the file, and the line or byte offset) when it is not a
    valid mesh.
    """
    V, F, fmt, summary = _quadfit.read_mesh(path)
    if not report:
        return V, F
    return V, F, {"format": fmt, **json.loads(summary)}


def info(V: npt.NDArray[Any], F: npt.NDArray[Any]) -> Dict[str, Any]:
    """Counts, topology, statistics and validation problems of the mesh ``V``, ``F``: what
    ``quadfit info --json`` prints, as a dict with the same keys.

    ``V``: float64/float32 array (N, 3); ``F``: integer array (M, 3). ``path``,
    ``format`` and ``read_report`` are ``None`` (they describe a file; see
    ``read_mesh(path, report=True)``). The mesh need not be manifold: ``connectivity``
    says whether one-rings could be built, and topology then comes from the repaired copy
    (``connectivity["topology_from"] == "repaired"``). Keys: ``vertices``, ``faces``,
    ``edges``, ``components``, ``component_details``, ``isolated_vertices``,
    ``boundary_edges``, ``boundary_loops``, ``boundary_loop_lengths``,
    ``euler_characteristic``, ``genus``, ``connectivity``, ``valence_histogram`` (valence as
    a decimal string -> count), ``edge_length`` and ``angle_degrees`` (``{min, mean, max}``),
    ``area``, ``bounding_box`` (``{min: [x, y, z], max: [x, y, z]}``), ``problem_counts``,
    ``problems`` (list of ``{kind, message}``); the table in ``crates/cli/src/info.rs``
    documents each.
    """
    result: Dict[str, Any] = json.loads(_quadfit.info(V, F))
    return result
