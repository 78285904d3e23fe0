"""`fair`: the log, a callback that stops the flow early, energies that only go down, the
options reaching the flow, and FlowFailed carrying the last good state."""

from __future__ import annotations

import numpy as np
import pytest

import quadfit
from conftest import grid, icosphere

LOG_KEYS = ["step", "time", "area", "volume", "willmore_energy", "max_abs_h", "solver_iterations",
            "residual", "energy", "min_angle", "step_length", "redistributed"]


@pytest.fixture(scope="module")
def spot():
    from conftest import DATA

    return quadfit.read_mesh(DATA / "spot.obj")


def test_callback_returning_false_stops_the_flow(spot):
    V, F = spot
    seen = []

    def callback(step, positions, observation):
        seen.append((step, positions.copy(), dict(observation)))
        return step < 3

    V2, log = quadfit.fair(V, F, flow="willmore", steps=10, dt=1e-6, relative_dt=True,
                           callback=callback)
    assert [s for s, _, _ in seen] == [1, 2, 3]
    np.testing.assert_array_equal(log["step"], [0, 1, 2, 3])
    np.testing.assert_array_equal(V2, seen[-1][1])
    assert V2.shape == V.shape and V2.dtype == np.float64 and not np.array_equal(V2, V)
    for k, (_, _, observation) in enumerate(seen, start=1):
        assert list(observation) == LOG_KEYS
        for key, value in observation.items():
            assert log[key][k] == value, key
    # The input is not modified.
    np.testing.assert_array_equal(V, spot[0])


def test_callback_returning_none_or_true_runs_every_step(spot):
    V, F = spot
    calls = []
    _, log = quadfit.fair(V, F, steps=4, dt=1e-3, relative_dt=True,
                          callback=lambda s, v, o: calls.append(s))
    assert calls == [1, 2, 3, 4] and len(log["step"]) == 5
    _, log = quadfit.fair(V, F, steps=2, dt=1e-3, relative_dt=True, callback=lambda s, v, o: True)
    assert len(log["step"]) == 3


def test_an_exception_in_the_callback_propagates(spot):
    V, F = spot

    def callback(step, positions, observation):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        quadfit.fair(V, F, steps=3, dt=1e-3, callback=callback)


@pytest.mark.parametrize("flow", ["mcf", "surface-diffusion", "willmore", "helfrich", "total-curvature"])
def test_energy_steps_never_raise_the_energy(spot, flow):
    V, F = spot
    dt = 1e-3 if flow == "mcf" else 1e-6
    c = -1.0 if flow == "helfrich" else None
    V2, log = quadfit.fair(V, F, flow=flow, steps=4, dt=dt, relative_dt=True,
                           spontaneous_curvature=c)
    assert list(log) == LOG_KEYS
    assert all(len(v) == 5 for v in log.values())
    assert log["step"].dtype == np.int64 and log["redistributed"].dtype == np.bool_
    assert (np.diff(log["energy"]) <= 0).all() and log["energy"][-1] < log["energy"][0]
    assert (np.diff(log["time"]) > 0).all()
    assert all(np.isfinite(v).all() for v in log.values())
    assert np.isfinite(V2).all()
    if flow == "surface-diffusion":
        np.testing.assert_allclose(log["volume"], log["volume"][0], rtol=1e-9)


@pytest.mark.parametrize("scheme", ["cubic", "corrected"])
def test_willmore_energy_steps_with_the_cubic_schemes(spot, scheme):
    V, F = spot
    V2, log = quadfit.fair(V, F, flow="willmore", steps=3, dt=1e-6, relative_dt=True,
                           scheme=scheme)
    assert (np.diff(log["energy"]) <= 0).all() and log["energy"][-1] < log["energy"][0]
    assert np.isfinite(V2).all()


def test_roughness_penalty_enters_the_curvature_energy_and_rejects_bad_weights(spot):
    V, F = spot
    _, with_penalty = quadfit.fair(V, F, flow="willmore", steps=1, dt=1e-6, relative_dt=True)
    _, without = quadfit.fair(V, F, flow="willmore", steps=1, dt=1e-6, relative_dt=True,
                              roughness_penalty=0.0)
    # The flow's own energy is E_h + P: larger with the penalty, E_h alone without it.
    assert with_penalty["energy"][0] > without["energy"][0]
    assert without["energy"][0] == pytest.approx(without["willmore_energy"][0], rel=1e-12)
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="roughness_penalty"):
            quadfit.fair(V, F, flow="willmore", steps=1, dt=1e-6, roughness_penalty=bad)


def test_preconditioner_choices_give_the_same_curvature_energy_steps(spot):
    V, F = spot
    runs = {p: quadfit.fair(V, F, flow="willmore", steps=3, dt=1e-7, relative_dt=True,
                            preconditioner=p)[1] for p in ("model", "cotangent")}
    # Both solve the same model to PCG's tolerance; only the factor behind it differs.
    np.testing.assert_allclose(runs["cotangent"]["energy"], runs["model"]["energy"], rtol=1e-6)
    assert (runs["cotangent"]["solver_iterations"][1:] > 1).all()


def test_model_refresh_reuses_the_gauss_newton_matrix_and_keeps_the_energy_falling():
    # A bumped sphere, whose steps are full ones (α = 1 in the first round), so they may reuse.
    V, F = icosphere(3)
    V = V * (1 + 0.05 * np.sin(3 * V[:, :1]) * np.cos(2 * V[:, 1:2]))
    runs = {k: quadfit.fair(V, F, flow="willmore", steps=6, dt=1e-3, model_refresh=k)[1]
            for k in (1, 3)}
    every, third = runs[1]["energy"], runs[3]["energy"]
    assert (np.diff(third) <= 0).all()
    assert not np.array_equal(every, third)
    # The reused matrix changes the direction, not where the steps go to first order.
    assert abs(third[-1] - every[-1]) <= 0.02 * (every[0] - every[-1])


def test_relative_dt_scales_with_the_area():
    V, F = icosphere(3)
    _, log1 = quadfit.fair(V, F, steps=1, dt=1e-3, relative_dt=True)
    _, log2 = quadfit.fair(2 * V, F, steps=1, dt=1e-3, relative_dt=True)
    assert log2["time"][1] == pytest.approx(4 * log1["time"][1], rel=1e-9)
    _, log3 = quadfit.fair(2 * V, F, steps=1, dt=1e-3)
    assert log3["time"][1] == pytest.approx(1e-3)


def test_preserve_and_fixed_boundary():
    V, F = icosphere(3)
    _, log = quadfit.fair(V, F, steps=3, dt=1e-3, preserve="volume")
    np.testing.assert_allclose(log["volume"], log["volume"][0], rtol=1e-9)
    Vg, Fg = grid(10)
    V2, log = quadfit.fair(Vg, Fg, steps=3, dt=1e-3, fix_boundary="c0")
    assert "volume" not in log  # open mesh: no volume
    boundary = quadfit.curvature(Vg, Fg).boundary
    np.testing.assert_array_equal(V2[boundary], Vg[boundary])
    assert not np.array_equal(V2[~boundary], Vg[~boundary])


def test_zero_steps_and_redistribution_off(spot):
    V, F = spot
    V2, log = quadfit.fair(V, F, steps=0, dt=1e-3)
    np.testing.assert_array_equal(V2, V)
    assert len(log["step"]) == 1
    _, log = quadfit.fair(V, F, steps=2, dt=1e-3, relative_dt=True, redistribution=False)
    assert not log["redistributed"].any()


def test_a_failing_step_raises_flow_failed_with_the_last_good_state(spot):
    """A semi-implicit Willmore step at a huge τ diverges or is rejected."""
    V, F = spot
    with pytest.raises(quadfit.FlowFailed, match="step 1") as raised:
        quadfit.fair(V, F, flow="willmore", stepping="semi-implicit", steps=3, dt=10.0,
                     relative_dt=True, energy_tolerance=0.0)
    e = raised.value
    assert isinstance(e, RuntimeError)
    np.testing.assert_array_equal(e.V, V)
    np.testing.assert_array_equal(e.log["step"], [0])


def test_ctrl_c_stops_the_flow_between_steps():
    """SIGINT while the flow runs (no callback) raises KeyboardInterrupt after the current
    step instead of running all the steps. Python's own SIGINT handler is installed for the
    test: a process started in the background by a non-interactive shell (as CI may be)
    inherits SIGINT ignored."""
    import signal
    import threading
    import time

    V, F = icosphere(2)
    main = threading.get_ident()
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, lambda: signal.pthread_kill(main, signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            quadfit.fair(V, F, steps=20_000, dt=1e-6)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.perf_counter() - start < 10
