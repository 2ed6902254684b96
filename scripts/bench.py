"""Benchmarks of ski_pin, as JSON on stdout.

Each figure comes with a baseline timed in the same run, and their ratio,
because the machines are shared and noisy:

- ``ik_paper_both_legs``: closed-form IK of the 20,001-sample ``paper``
  trajectory, both legs (target <= 5 ms). Baseline: one ``numpy.sin`` over
  the same (20001, 6) array.
- ``kinematic_state_per_leg_sample``: ``Leg.kinematic_state`` per sample
  (target <= 30 us). Baseline: one ``pinocchio.rnea`` call on the same leg.

Usage: ``python scripts/bench.py [--repeat N] [--out FILE]``.
"""

import argparse
import json
import platform
import sys
import time

import numpy as np
import pinocchio as pin

from ski_pin import Leg
from ski_pin.trajectory import Trajectory


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out", default=None, help="also write the JSON here")
    args = ap.parse_args(argv)
    left, right = Leg("left"), Leg("right")
    tl, tr = Trajectory.paper(), Trajectory.paper(side="right")
    results = {}

    t_ik = best_of(lambda: (left.inverse_kinematics(tl.pose), right.inverse_kinematics(tr.pose)),
                   args.repeat)
    t_sin = best_of(lambda: np.sin(tl.pose), args.repeat)
    results["ik_paper_both_legs"] = {
        "seconds": t_ik, "target_seconds": 5e-3, "baseline": "numpy.sin on (20001, 6)",
        "baseline_seconds": t_sin, "ratio_to_baseline": t_ik / t_sin,
        "meets_target": t_ik <= 5e-3}

    fast = Trajectory.paper(0.01, 1000.0)
    n = 500
    sub = Trajectory(fast.time[:n], fast.pose[:n], fast.twist[:n], fast.accel[:n])
    t_state = best_of(lambda: left.kinematic_state(sub), max(1, args.repeat // 2)) / n
    q = left.closed_configuration(fast.pose[0])
    v = np.zeros(left.model.nv)
    data = left.model.createData()
    reps = 2000
    t_rnea = best_of(lambda: [pin.rnea(left.model, data, q, v, v) for _ in range(reps)],
                     args.repeat) / reps
    results["kinematic_state_per_leg_sample"] = {
        "seconds": t_state, "target_seconds": 30e-6, "baseline": "pinocchio.rnea, one leg",
        "baseline_seconds": t_rnea, "ratio_to_baseline": t_state / t_rnea,
        "meets_target": t_state <= 30e-6}

    doc = {"python": sys.version.split()[0], "pinocchio": pin.__version__,
           "numpy": np.__version__, "machine": platform.machine(), "results": results}
    text = json.dumps(doc, indent=2)
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
