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

    t_ik = best_of(
        lambda: (left.inverse_kinematics(tl.pose), right.inverse_kinematics(tr.pose)),
        args.repeat,
    )
    t_sin = best_of(lambda: np.sin(tl.pose), args.repeat)
    results["ik_paper_both_legs"] = {
        "seconds": t_ik,
        "target_seconds": 5e-3,
        "baseline": "numpy.sin on (20001, 6)",
        "baseline_seconds": t_sin,
        "ratio_to_baseline": t_ik / t_sin,
        "meets_target": t_ik <= 5e-3,
    }

    fast = Trajectory.paper(0.01, 1000.0)
    n = 500
    sub = Trajectory(fast.time[:n], fast.pose[:n], fast.twist[:n], fast.accel[:n])
    t_state = best_of(lambda: left.kinematic_state(sub), max(1, args.repeat // 2)) / n
    q = left.closed_configuration(fast.pose[0])
    v = np.zeros(left.model.nv)
    data = left.model.createData()
    reps = 2000
    t_rnea = (
        best_of(
            lambda: [pin.rnea(left.model, data, q, v, v) for _ in range(reps)],
            args.repeat,
        )
        / reps
    )
    results["kinematic_state_per_leg_sample"] = {
        "seconds": t_state,
        "target_seconds": 30e-6,
        "baseline": "pinocchio.rnea, one leg",
        "baseline_seconds": t_rnea,
        "ratio_to_baseline": t_state / t_rnea,
        "meets_target": t_state <= 30e-6,
    }

    # Inverse dynamics of the 12-DOF machine (both legs, forces + all reactions).
    from ski_pin import SkiSimulator
    from ski_pin.dynamics import tracking_controller

    sim = SkiSimulator()
    fl, fr = (
        Trajectory.paper(0.01, 1000.0),
        Trajectory.paper(0.01, 1000.0, side="right"),
    )
    m = 200
    bl = Trajectory(fl.time[:m], fl.pose[:m], fl.twist[:m], fl.accel[:m])
    br = Trajectory(fr.time[:m], fr.pose[:m], fr.twist[:m], fr.accel[:m])
    t_batch = (
        best_of(lambda: sim.inverse_dynamics(bl, br), max(1, args.repeat // 2)) / m
    )
    one_l = fl.pose[0], fl.twist[0], fl.accel[0]
    one_r = fr.pose[0], fr.twist[0], fr.accel[0]
    t_single = (
        best_of(
            lambda: [
                (sim.left.inverse_dynamics(*one_l), sim.right.inverse_dynamics(*one_r))
                for _ in range(20)
            ],
            args.repeat,
        )
        / 20
    )
    comb = sim.combined()
    cdata = comb.model.createData()
    qc = sim.closed_configuration(fl.pose[0], fr.pose[0])
    vc = np.zeros(comb.model.nv)
    cms = comb.constraint_models
    cds = [cm.createData() for cm in cms]

    def floor():
        pin.rnea(comb.model, cdata, qc, vc, vc)
        pin.computeJointJacobians(comb.model, cdata, qc)
        for cm, cd in zip(cms, cds):
            cm.calc(comb.model, cdata, cd)
            pin.getConstraintJacobian(comb.model, cdata, cm, cd)

    t_floor = best_of(lambda: [floor() for _ in range(reps)], args.repeat) / reps
    for key, t, target in (
        ("inverse_dynamics_machine_single_call", t_single, 60e-6),
        ("inverse_dynamics_machine_batch_per_sample", t_batch, 25e-6),
    ):
        results[key] = {
            "seconds": t,
            "target_seconds": target,
            "baseline": "pin rnea + computeJointJacobians + constraint Jacobians",
            "baseline_seconds": t_floor,
            "ratio_to_baseline": t / t_floor,
            "target_ratio": 2.5,
            "meets_target": t <= target,
        }

    # Forward simulation, both legs, 1 kHz, 0.5 s of the dynamic paper motion.
    k = 501
    sl = Trajectory(fl.time[:k], fl.pose[:k], fl.twist[:k], fl.accel[:k])
    sr = Trajectory(fr.time[:k], fr.pose[:k], fr.twist[:k], fr.accel[:k])
    refs = sim.inverse_dynamics(sl, sr)

    def run_sim():
        for leg, tr in ((sim.left, sl), (sim.right, sr)):
            leg.simulate(tr, tracking_controller(leg, refs[leg.side]))

    t_sim = best_of(run_sim, 1)
    results["forward_simulation_machine_1khz"] = {
        "seconds": t_sim,
        "simulated_seconds": sl.duration,
        "real_time_factor": sl.duration / t_sim,
        "target_real_time_factor": 10.0,
        "meets_target": sl.duration / t_sim >= 10.0,
    }

    doc = {
        "python": sys.version.split()[0],
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "machine": platform.machine(),
        "results": results,
    }
    text = json.dumps(doc, indent=2)
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
