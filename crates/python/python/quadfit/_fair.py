"""Fairing flows: the flows of ``quadfit fair`` on arrays."""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _quadfit

#: ``callback(step, V, observation)``; returning ``False`` stops the flow.
Callback = Callable[[int, npt.NDArray[np.float64], Dict[str, Union[float, int, bool]]], Any]


class FlowFailed(RuntimeError):
    """A step of :func:`fair` failed (no step length lowers the energy without inverting a
    face, the solver failed, a semi-implicit step diverged or was rejected).

    ``V`` (float64 (N, 3)) and ``log`` hold the last good state and the log up to it, as
    :func:`fair` would have returned them; ``str(error)`` says which step failed and why.
    """

    def __init__(
        self, message: str, V: npt.NDArray[np.float64], log: Dict[str, npt.NDArray[Any]]
    ) -> None:
        super().__init__(message)
        self.V = V
        self.log = log


def fair(
    V: npt.NDArray[Any],
    F: npt.NDArray[Any],
    flow: str = "mcf",
    steps: int = 10,
    *,
    dt: float,
    relative_dt: bool = False,
    spontaneous_curvature: Optional[float] = None,
    stepping: str = "energy",
    redistribution: bool = True,
    fix_boundary: str = "none",
    preserve: Optional[str] = None,
    adaptive: bool = False,
    energy_tolerance: float = 1e-6,
    scheme: Optional[str] = None,
    roughness_penalty: Optional[float] = None,
    solver: str = "auto",
    preconditioner: str = "auto",
    model_refresh: int = 1,
    callback: Optional[Callback] = None,
) -> Tuple[npt.NDArray[np.float64], Dict[str, npt.NDArray[Any]]]:
    """Run ``steps`` steps of a geometric flow on the mesh ``V``, ``F``; the options are
    those of ``quadfit fair`` (``--flag-name`` is ``flag_name`` here).

    By default each step is an energy step: it minimises a quadratic model of
    ``E(x + s n) + ½|s|²/τ`` and backtracks on the true discrete energy, so an accepted step
    never raises it and never inverts a face; the vertices are then moved tangentially to
    keep the triangles shaped (``docs/design.md`` section 4).

    Arguments:

    * ``V``: float64/float32 (N, 3); ``F``: integer (M, 3), an oriented manifold without
      zero-area faces (the ``quadfit fair --repair`` of a file fixes such meshes).
    * ``flow``: ``"mcf"`` (mean curvature flow, lowers the area), ``"surface-diffusion"``
      (lowers the area, keeps the volume), ``"willmore"`` (lowers ∫H²), ``"helfrich"``
      (lowers ∫(H − C)², C = ``spontaneous_curvature``, required) or ``"total-curvature"``
      (lowers ∫(k1² + k2²)).
    * ``steps``: number of steps (≥ 0).
    * ``dt``: the time step τ (required); with ``relative_dt=True`` the scale-free τ̂:
      ``τ = τ̂ (A/4π)`` for mcf and ``τ̂ (A/4π)²`` for the fourth-order flows, ``A`` the
      input's area.
    * ``stepping``: ``"energy"`` or ``"semi-implicit"`` (the linear schemes; mcf,
      surface-diffusion and willmore only; unstable with the fitted operators on real meshes).
    * ``redistribution``: the tangential redistribution after each energy step (CLI:
      ``--no-redistribution`` turns it off).
    * ``fix_boundary``: ``"none"``, ``"c0"`` (boundary vertices fixed) or ``"c1"`` (and
      their neighbours).
    * ``preserve``: ``None``, ``"volume"`` (closed meshes) or ``"area"``: rescale after every
      step to keep it.
    * ``adaptive``: halve τ and retry when a step fails (down to τ/1024).
    * ``energy_tolerance``: largest relative energy increase a step may cause.
    * ``scheme``: fitting scheme, ``"paper"``, ``"adaptive"``, ``"cubic"`` or ``"corrected"``
      (2-ring stencils: each step's solve costs more). Default (``None``): ``"cubic"`` (its
      backfacing cull held at the first fit) for the curvature energies, ``"adaptive"`` for
      ``"mcf"`` and ``"surface-diffusion"``.
    * ``roughness_penalty``: weight β of the curvature energies' penalty ``β Σ A_i σ_i``,
      ``σ_i`` the mean squared residual of vertex i's cubic 2-ring fit over ρ⁴ (O(h⁴) on
      smooth surfaces): without it the flows roughen meshes where their fits do not see it
      (``docs/design.md`` 4.1). ``0`` turns it off; default (``None``): the library's, 30.
      Ignored by mcf and surface diffusion.
    * ``solver``: ``"auto"``, ``"lu"`` or ``"bicgstab"`` (the semi-implicit schemes).
    * ``preconditioner``: ``"auto"``, ``"model"`` or ``"cotangent"``: which Cholesky factor
      preconditions the curvature energies' steps (``docs/design.md`` 4.7). ``"model"``: an
      earlier step's model (fewest iterations, a 4-ring factor with the cubic fit);
      ``"cotangent"``: the 2-ring matrix ``A/τ + L diag(w) L`` (less memory); ``"auto"``:
      cotangent above 200 000 vertices. The steps agree to the solver's tolerance.
    * ``model_refresh``: the curvature energies' steps assemble their Gauss–Newton matrix
      every ``model_refresh`` steps and reuse it in between, after a full step
      (``docs/design.md`` 4.1); ``1`` (the default) assembles it every step. Every step keeps
      the exact gradient and never raises the energy. Reuse saves time on large smooth meshes;
      on the shared real meshes its steps backtrack and the runs take longer. Ignored by mcf
      and surface diffusion.
    * ``callback``: called after every step as ``callback(step, V, observation)``, ``V`` a
      fresh float64 (N, 3) copy of the positions and ``observation`` a dict of that step's
      log entries; returning ``False`` stops the flow (any other value continues).

    Returns ``(V, log)``: the new positions, float64 (N, 3), and the per-step log, a dict of
    1-d arrays with one entry per state (the input is entry 0, so ``len = steps + 1`` unless
    stopped): ``step`` (int64), ``time`` (absolute), ``area``, ``volume`` (only for closed
    meshes), ``willmore_energy``, ``max_abs_h``, ``solver_iterations`` (int64),
    ``residual``, ``energy`` (the flow's own), ``min_angle`` (degrees), ``step_length``
    (float64) and ``redistributed`` (bool): the columns of ``quadfit fair --log``.

    Raises ``TypeError``/``ValueError`` for bad arguments or a mesh the flow cannot start
    on, :class:`FlowFailed` (with the last good state) when a step fails, and
    ``KeyboardInterrupt`` on Ctrl-C between steps; an exception raised by ``callback``
    propagates.
    """
    V_new, log, failure = _quadfit.fair(
        V,
        F,
        steps,
        callback,
        flow,
        dt,
        relative_dt,
        spontaneous_curvature,
        stepping,
        redistribution,
        fix_boundary,
        preserve,
        adaptive,
        energy_tolerance,
        scheme,
        roughness_penalty,
        solver,
        preconditioner,
        model_refresh,
    )
    if failure is not None:
        raise FlowFailed(failure, V_new, log)
    return V_new, log
