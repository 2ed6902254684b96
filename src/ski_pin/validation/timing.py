"""Timings of this run: the dataclass call and the real-time call (not benchmarks).

``scripts/bench.py`` is the benchmark; these figures go into the report's
10 kHz row, timed on the machine that wrote it.
"""

from __future__ import annotations

import time as _time

import numpy as np

__all__ = ["realtime_rate", "single_call_rate"]


def single_call_rate(legs) -> float:
    """One 12-DOF inverse-dynamics call (both legs, one pose each) per second.

    The dataclass API, every joint reaction included; best of 20 after a
    warm-up (a timing of this run, not a benchmark).
    """
    poses = {
        side: np.array([0.0, 0.32 if side == "left" else -0.32, 0.92, 0, 0.05, 0.1])
        for side in legs
    }
    for side, leg in legs.items():
        leg.inverse_dynamics(poses[side])
    best = np.inf
    for _ in range(20):
        t0 = _time.perf_counter()
        for side, leg in legs.items():
            leg.inverse_dynamics(poses[side])
        best = min(best, _time.perf_counter() - t0)
    return float((len(legs) / 2) / best)


def realtime_rate(legs) -> dict:
    """The real-time call (both legs, one sample each) per second, and its route.

    Walks 500 samples of the 1 kHz ``paper`` s = 0.01 motion, as a control
    loop would (best of 3; a timing of this run, not a benchmark).
    """
    from ski_pin.engine.backend import kernel_info
    from ski_pin.engine.realtime import realtime
    from ski_pin.machines.ski.motions import paper

    chains = list(legs.values())
    trajs = [paper(0.01, 1000.0, side=leg.side) for leg in chains]
    n = 500
    P = np.ascontiguousarray(np.stack([t.pose[:n] for t in trajs], axis=1))
    T = np.ascontiguousarray(np.stack([t.twist[:n] for t in trajs], axis=1))
    A = np.ascontiguousarray(np.stack([t.accel[:n] for t in trajs], axis=1))
    rt = realtime(chains, squeeze=False)
    rt.inverse_dynamics(P[0], T[0], A[0])
    best = np.inf
    calls = np.zeros((3, n))
    clock = _time.perf_counter_ns
    for r in range(3):
        t0 = _time.perf_counter()
        for i in range(n):
            c0 = clock()
            rt.inverse_dynamics(P[i], T[i], A[i])
            calls[r, i] = (clock() - c0) * 1e-9
        best = min(best, (_time.perf_counter() - t0) / n)
    return {
        "realtime_call_machine_hz": float((len(chains) / 2) / best),
        # Each call timed alone, over the 3 x 500 calls [s]: a control tick
        # must hold the worst ones, not the mean.
        "realtime_call_p99_s": float(np.percentile(calls, 99)),
        "realtime_call_max_s": float(calls.max()),
        "route": kernel_info()["route"],
    }
