"""The 12-DOF machine tracking `carving` with the skier load, MuJoCo as the plant.

A control loop at 1 kHz: each tick reads the plant's actuator coordinates
and rates, calls ski_pin's real-time inverse dynamics at the reference
(computed-torque feedforward, every joint reaction included) and adds a PD on
the actuator errors; MuJoCo (built independently from the same parameters,
RK4, 1 ms step) integrates the machine under those forces and the skier's
load. It prints the plate's tracking error and the distribution of the
feedforward call's cost per tick (p50, p99, max).

Usage::

    python scripts/control_loop.py [--duration 10] [--json PATH]

On the numpy route (no compiled kernel, or SKI_PIN_KERNEL=0) the loop is the
same, only slower; the output names the route.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ski_pin import SkiSimulator, carving, carving_skier, kernel_info  # noqa: E402
from ski_pin.validation.mujoco import build_mujoco_model, joint_map  # noqa: E402

#: PD on the actuator errors, L1-L4 [N/m, N s/m] then pitch, steer [N m/rad,
#: N m s/rad]. The rotary gains are lower: held over a 1 ms tick, a damping
#: gain must stay below about 2 I / dt for the joint's small inertia I.
KP = np.array([2.0e4, 2.0e4, 2.0e4, 2.0e4, 500.0, 500.0])
KD = np.array([300.0, 300.0, 300.0, 300.0, 5.0, 5.0])
RATE_HZ = 1000.0
#: Plant steps per control tick: MuJoCo integrates at 2 kHz (the step of the
#: validation's MuJoCo model, which its stiff welds need), the controller
#: runs at 1 kHz and holds its forces over a tick.
SUBSTEPS = 2


def run(duration: float) -> dict:
    import mujoco

    sim = SkiSimulator()
    legs = sim.legs
    trajs = [carving(RATE_HZ, side=leg.side) for leg in legs]
    loads = [carving_skier(t, sim.params.gravity) for t in trajs]
    n_cycle = len(trajs[0].time) - 1  # periodic: the last sample is the first
    states = [leg.kinematic_state(t) for leg, t in zip(legs, trajs)]
    model = build_mujoco_model(sim.params, "both", timestep=1.0 / (RATE_HZ * SUBSTEPS))
    data = mujoco.MjData(model)
    maps, sites, bodies = [], [], []
    for leg, st in zip(legs, states):
        names = [f"{leg.side}_{n}" for n in leg.joint_names]
        jm = joint_map(model, names, [f"{leg.side}_{n}" for n in leg.actuated_joints])
        maps.append(jm)
        our_q = [leg.q_index(n) for n in leg.joint_names]
        our_v = [leg.v_index(n) for n in leg.joint_names]
        data.qpos[jm.qpos] = st.q[0, our_q]
        data.qvel[jm.dof] = st.v[0, our_v]
        s = mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_SITE, f"{leg.side}_ski_plate_E"
        )
        sites.append(s)
        bodies.append(model.site_bodyid[s])
    mujoco.mj_forward(model, data)
    rt = sim.realtime()
    forces = [np.hstack(ld.samples(n_cycle + 1)) for ld in loads]
    P = np.zeros((2, 6))
    T = np.zeros((2, 6))
    A = np.zeros((2, 6))
    W = np.zeros((2, 6))
    steps = int(round(duration * RATE_HZ))
    cost = np.zeros(steps)
    err = np.zeros((steps, 2))
    for k in range(steps):
        i = k % n_cycle
        for j in range(2):
            P[j], T[j], A[j], W[j] = (
                trajs[j].pose[i],
                trajs[j].twist[i],
                trajs[j].accel[i],
                forces[j][i],
            )
        t0 = time.perf_counter_ns()
        u_ff = rt.inverse_dynamics(P, T, A, W)
        cost[k] = (time.perf_counter_ns() - t0) * 1e-9
        data.qfrc_applied[:] = 0.0
        for j, (leg, st, jm) in enumerate(zip(legs, states, maps)):
            q_act = data.qpos[jm.qpos][leg.actuated_q]
            v_act = data.qvel[jm.dof][leg.actuated_v]
            u = (
                u_ff[j]
                + KP * (st.actuators[i] - q_act)
                + KD * (st.actuator_velocities[i] - v_act)
            )
            data.qfrc_applied[jm.actuated_dof] += u
            err[k, j] = np.linalg.norm(data.site_xpos[sites[j]] - P[j, :3])
            mujoco.mj_applyFT(
                model, data, W[j, :3], W[j, 3:], data.site_xpos[sites[j]], bodies[j],
                data.qfrc_applied,
            )  # fmt: skip
        for _ in range(SUBSTEPS):
            mujoco.mj_step(model, data)
        if not np.all(np.isfinite(err[k])) or err[k].max() > 0.05:
            raise SystemExit(
                f"the plant diverged at t = {k / RATE_HZ:.3f} s (plate error "
                f"{1e3 * err[k].max():.3g} mm)"
            )
    us = cost * 1e6
    return {
        "route": kernel_info()["route"],
        "duration_s": duration,
        "ticks": steps,
        "plate_tracking_error_max_mm": float(1e3 * err.max()),
        "plate_tracking_error_rms_mm": float(1e3 * np.sqrt(np.mean(err**2))),
        "feedforward_call_us": {
            "p50": float(np.percentile(us, 50)),
            "p99": float(np.percentile(us, 99)),
            "max": float(us.max()),
        },
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--duration", type=float, default=10.0, help="seconds of control [s]"
    )
    ap.add_argument("--json", default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    r = run(args.duration)
    c = r["feedforward_call_us"]
    print(
        f"{r['ticks']} ticks at 1 kHz on the {r['route']} route: plate tracking error "
        f"max {r['plate_tracking_error_max_mm']:.3g} mm, RMS "
        f"{r['plate_tracking_error_rms_mm']:.3g} mm; feedforward call (12 DOF, all "
        f"reactions) p50 {c['p50']:.1f} us, p99 {c['p99']:.1f} us, "
        f"max {c['max']:.1f} us"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(r, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
