"""quadfit: consistent quadratic-fitting curvature and differential operators on triangle meshes.

Arrays in, arrays and ``scipy.sparse`` out, libigl-style:

* ``V``: vertex positions, ``numpy.ndarray`` of shape ``(N, 3)``, dtype float64 or float32,
  C or Fortran order (copied once into float64).
* ``F``: faces, ``numpy.ndarray`` of shape ``(M, 3)``, any integer dtype, indices
  ``0 … N-1``, counter-clockwise seen from outside (so normals point outward).

Every function checks its arguments and raises ``TypeError`` (not an array, wrong dtype) or
``ValueError`` (wrong shape, NaN or inf, negative or out-of-range index, a face repeating a
vertex, fewer than 3 vertices, a mesh that is not an oriented manifold where one is needed,
an unknown option) with a message naming the argument. An internal error in the Rust core
arrives as ``RuntimeError``; it never aborts the interpreter. Computations release the GIL,
so several Python threads can run them at once.

Conventions (as the ``quadfit`` command's): outward normals, ``H = (k1 + k2) / 2``,
``Δx = 2 H n`` and ``□x = 2 K n``, so a sphere of radius ``r`` has ``H = -1/r`` and
``K = 1/r²``; ``k1 ≥ k2``. Row ``i`` of every operator holds vertex ``i``'s weights.
"""

from ._curvature import STATUS_NAMES, Curvature, curvature
from ._fair import FlowFailed, fair
from ._mesh import info, read_mesh
from ._operators import (
    cotan_laplacian,
    diamond,
    giaquinta_hildebrandt,
    gradient,
    laplace_beltrami,
    mixed_voronoi_areas,
)

__version__ = "0.1.0"

__all__ = [
    "STATUS_NAMES",
    "Curvature",
    "FlowFailed",
    "cotan_laplacian",
    "curvature",
    "diamond",
    "fair",
    "giaquinta_hildebrandt",
    "gradient",
    "info",
    "laplace_beltrami",
    "mixed_voronoi_areas",
    "read_mesh",
]
