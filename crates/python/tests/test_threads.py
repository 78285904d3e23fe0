"""Two Python threads calling `curvature` at once get correct results, and the GIL is
released while the Rust core computes."""

from __future__ import annotations

import threading

import numpy as np

import quadfit
from conftest import icosphere


def test_two_threads_compute_curvature_at_once():
    meshes = [icosphere(5), icosphere(5, radius=2.0)]
    expected = [quadfit.curvature(V, F) for V, F in meshes]
    results = {}
    barrier = threading.Barrier(2)

    def work(k):
        V, F = meshes[k]
        barrier.wait()
        results[k] = [quadfit.curvature(V, F) for _ in range(3)]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        for c in results[k]:
            for got, want in zip(c, expected[k]):
                np.testing.assert_array_equal(got, want)
    np.testing.assert_allclose(expected[1].H, -0.5, atol=1e-3)


def test_the_gil_is_released_during_the_computation():
    """While one thread is inside one call, another runs Python code: ticks of the main
    thread fall in the middle half of the call (with the GIL held for the call, none could,
    whatever the switch interval)."""
    import time

    V, F = icosphere(6)  # 41k vertices: tens of milliseconds, many switch intervals
    quadfit.laplace_beltrami(V, F)  # warm up the thread pool
    window = []
    done = threading.Event()

    def compute():
        t0 = time.perf_counter()
        quadfit.laplace_beltrami(V, F)
        t1 = time.perf_counter()
        window.extend([t0, t1])
        done.set()

    ticks = []
    t = threading.Thread(target=compute)
    t.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
    t.join()
    t0, t1 = window
    assert t1 - t0 > 0.02, "the call is too short to tell"
    lo, hi = t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)
    inside = sum(lo <= x <= hi for x in ticks)
    assert inside > 100, f"{inside} ticks in the middle of a {t1 - t0:.3f} s call"
