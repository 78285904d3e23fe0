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
    """While one thread computes, another runs Python code: with the GIL held for the whole
    call it could not run at all."""
    V, F = icosphere(6)  # 41k vertices, tens of milliseconds
    started, done = threading.Event(), threading.Event()
    ticks = 0

    def compute():
        started.set()
        for _ in range(5):
            quadfit.laplace_beltrami(V, F)
        done.set()

    t = threading.Thread(target=compute)
    t.start()
    started.wait()
    while not done.is_set():
        ticks += 1
    t.join()
    assert ticks > 1000
