"""Benchmarks of ski_pin: JSON plus a readable table.

Every figure is the median of repeated runs after a warm-up, and comes with
the baselines timed in the same process, because the machines are shared and
noisy:

- the floor: the bare Pinocchio calls one sample needs (``rnea``,
  ``computeJointJacobians`` and the constraint Jacobians) on the 12-DOF model;
- the peer: the same inverse dynamics done by MuJoCo (``mj_fullM``,
  ``qfrc_bias``, ``efc_J`` and the projection), and ``mj_step``.

Usage::

    python scripts/bench.py [--quick] [--repeat N] [--json PATH] [--memory]

``--quick`` runs every benchmark on a few samples (CI checks the figures are
positive and finite; timings are never asserted). ``--memory`` also measures
the peak RSS of ``ski-pin validate`` on the defaults (about a minute).

The targets are for one core: BLAS threads are pinned to one before numpy
loads (override with ``OPENBLAS_NUM_THREADS``).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from ski_pin import SkiSimulator, Trajectory, kernel_info  # noqa: E402
from ski_pin.engine.simulation import tracking_controller  # noqa: E402
from ski_pin.machines.ski.motions import carving, carving_skier, paper  # noqa: E402
from ski_pin.validation.mujoco import (  # noqa: E402
    build_mujoco_model,
    mujoco_inverse_dynamics,
)

TARGETS = {
    # The identification issue: 10,000 samples of one leg in under 10 s.
    "identification_10k_samples_s": 10.0,
    # The controllability issue: the default table on one core in 2 minutes.
    "controllability_default_table_s": 120.0,
    "rt_machine_call_s": 25e-6,
    "rt_machine_over_floor": 2.2,
    "control_loop_call_p99_s": 50e-6,
    "rigid_id_machine_single_call_s": 150e-6,
    "ik_paper_both_legs_s": 5e-3,
    "kinematic_state_per_leg_sample_s": 30e-6,
    "rigid_id_machine_batch_per_sample_s": 12e-6,
    "rigid_batch_over_floor": 1.0,
    "rigid_batch_over_mujoco": 1.0,
    "compliant_id_machine_per_sample_s": 60e-6,
    "compliant_geometric_machine_per_sample_s": 5e-3,
    "forward_simulation_real_time_factor": 30.0,
    "forward_simulation_midpoint_real_time_factor": 10.0,
    "forward_simulation_euler_real_time_factor": 10.0,
}


def machine_description() -> str:
    """CPU model, cores and architecture, for the JSON."""
    model = platform.processor() or "cpu"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.machine()}"


def median_time(fn, repeat: int, warmup: int = 1) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def head(traj: Trajectory, n: int) -> Trajectory:
    return Trajectory(
        traj.time[:n], traj.pose[:n], traj.twist[:n], traj.accel[:n], name=traj.name
    )


def run(quick: bool, repeat: int, memory: bool) -> dict:
    sim = SkiSimulator()
    left, right = sim.left, sim.right
    n_batch = 40 if quick else 2001
    n_comp = 5 if quick else 501
    n_sim = 20 if quick else 501
    paper_l, paper_r = paper(), paper(side="right")
    if quick:
        paper_l, paper_r = head(paper_l, 200), head(paper_r, 200)
    fast_l = paper(0.01, 1000.0)
    fast_r = paper(0.01, 1000.0, side="right")
    r = {}

    # Closed-form IK, both legs, the whole paper trajectory.
    r["ik_paper_both_legs_s"] = median_time(
        lambda: (
            left.inverse_kinematics(paper_l.pose),
            right.inverse_kinematics(paper_r.pose),
        ),
        repeat,
    )
    r["ik_samples"] = len(paper_l)

    # Kinematic state per leg-sample.
    bl, br = head(fast_l, n_batch), head(fast_r, n_batch)
    r["kinematic_state_per_leg_sample_s"] = (
        median_time(lambda: left.kinematic_state(bl), max(1, repeat // 2)) / n_batch
    )

    # Rigid inverse dynamics of the machine: single call and batch.
    one_l = (fast_l.pose[0], fast_l.twist[0], fast_l.accel[0])
    one_r = (fast_r.pose[0], fast_r.twist[0], fast_r.accel[0])
    r["rigid_id_machine_single_call_s"] = median_time(
        lambda: (left.inverse_dynamics(*one_l), right.inverse_dynamics(*one_r)), repeat
    )
    r["rigid_id_machine_batch_per_sample_s"] = (
        median_time(lambda: sim.inverse_dynamics(bl, br), max(1, repeat // 2)) / n_batch
    )
    # The same over the whole paper trajectory (20,001 samples, cut in chunks).
    r["rigid_id_machine_long_batch_per_sample_s"] = median_time(
        lambda: sim.inverse_dynamics(paper_l, paper_r), 3
    ) / len(paper_l)

    # The floor: bare Pinocchio calls of one 12-DOF sample.
    comb = sim.combined()
    cdata = comb.model.createData()
    qc = sim.closed_configuration(fast_l.pose[0], fast_r.pose[0])
    vc = np.zeros(comb.model.nv)
    cms = comb.constraint_models
    cds = [cm.createData() for cm in cms]

    def floor():
        pin.rnea(comb.model, cdata, qc, vc, vc)
        pin.computeJointJacobians(comb.model, cdata, qc)
        for cm, cd in zip(cms, cds):
            cm.calc(comb.model, cdata, cd)
            pin.getConstraintJacobian(comb.model, cdata, cm, cd)

    reps = 200 if quick else 2000
    r["floor_per_sample_s"] = (
        median_time(lambda: [floor() for _ in range(reps)], repeat) / reps
    )

    # The peer: MuJoCo's projected inverse dynamics of both legs, and mj_step.
    import mujoco

    mj_l, mj_r = build_mujoco_model(side="left"), build_mujoco_model(side="right")
    st_l, st_r = left.kinematic_state(bl), right.kinematic_state(br)

    def peer():
        mujoco_inverse_dynamics(mj_l, bl, leg=left, state=st_l)
        mujoco_inverse_dynamics(mj_r, br, leg=right, state=st_r)

    r["mujoco_id_machine_per_sample_s"] = (
        median_time(peer, max(1, repeat // 2)) / n_batch
    )
    both = build_mujoco_model(side="both")
    d = mujoco.MjData(both)
    steps = 200 if quick else 2000
    r["mujoco_step_machine_s"] = (
        median_time(lambda: [mujoco.mj_step(both, d) for _ in range(steps)], repeat)
        / steps
    )

    # Compliant inverse dynamics per machine sample, with and without iteration.
    cl = carving(1000.0)
    cr = carving(1000.0, side="right")
    cl, cr = head(cl, n_comp), head(cr, n_comp)
    loads = (carving_skier(cl), carving_skier(cr))
    r["compliant_id_machine_per_sample_s"] = (
        median_time(
            lambda: [
                leg.inverse_dynamics(t, load=ld, reaction_split="compliant")
                for leg, t, ld in zip(sim.legs, (cl, cr), loads)
            ],
            3,
        )
        / n_comp
    )
    r["compliant_geometric_machine_per_sample_s"] = (
        median_time(
            lambda: [
                leg.inverse_dynamics(
                    t, load=ld, reaction_split="compliant", geometric_correction=True
                )
                for leg, t, ld in zip(sim.legs, (cl, cr), loads)
            ],
            1,
        )
        / n_comp
    )

    # Forward simulation of the machine at 1 kHz: RK4 (the accurate default)
    # and semi-implicit Euler (MuJoCo's default scheme), both legs.
    sl, sr = head(fast_l, n_sim), head(fast_r, n_sim)
    refs = sim.inverse_dynamics(sl, sr)
    runs = {}

    def simulate(integrator):
        for leg, tr in ((left, sl), (right, sr)):
            runs[integrator, leg.side] = leg.simulate(
                tr, tracking_controller(leg, refs[leg.side]), integrator=integrator
            )

    for integrator, key in (
        ("rk4", "forward_simulation_real_time_factor"),
        ("midpoint", "forward_simulation_midpoint_real_time_factor"),
        ("euler", "forward_simulation_euler_real_time_factor"),
    ):
        t_sim = median_time(lambda: simulate(integrator), 3, warmup=1)
        r[key] = sl.duration / t_sim
    # Accuracy: plate-position deviation from RK4's run, left leg [m].
    poses = {
        i: np.array([left.end_effector_pose(q) for q in runs[i, "left"].q])
        for i in ("rk4", "midpoint", "euler")
    }
    for i in ("midpoint", "euler"):
        r[f"{i}_plate_deviation_from_rk4_m"] = float(
            np.abs(poses[i] - poses["rk4"])[:, :3].max()
        )
    r["rk4_plate_tracking_error_m"] = float(np.abs(poses["rk4"] - sl.pose)[:, :3].max())

    r.update(kernel_rows(quick, repeat, sim, fast_l, fast_r, bl, br, r))

    # Ratios.
    r["rigid_batch_over_floor"] = (
        r["rigid_id_machine_batch_per_sample_s"] / r["floor_per_sample_s"]
    )
    r["rigid_batch_over_mujoco"] = (
        r["rigid_id_machine_batch_per_sample_s"] / r["mujoco_id_machine_per_sample_s"]
    )
    # Simulation steps (12-DOF, 1 kHz) over MuJoCo's mj_step of the same machine.
    for i, key in (
        ("rk4", "forward_simulation_real_time_factor"),
        ("midpoint", "forward_simulation_midpoint_real_time_factor"),
        ("euler", "forward_simulation_euler_real_time_factor"),
    ):
        r[f"{i}_step_over_mj_step"] = (1e-3 / r[key]) / r["mujoco_step_machine_s"]
    r["rigid_single_over_floor"] = (
        r["rigid_id_machine_single_call_s"] / r["floor_per_sample_s"]
    )

    # Memory of the batch path: bytes per sample (tracemalloc peak / samples).
    tracemalloc.start()
    sim.inverse_dynamics(bl, br)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    r["rigid_batch_bytes_per_sample"] = peak / n_batch
    r.update(generic_rows(quick, repeat))
    r.update(study_rows(quick))
    r.update(controllability_rows(quick))
    r.update(identification_rows(quick))
    if memory:
        code = (
            "import resource, sys; from ski_pin.cli import main; "
            "main(['validate', '--no-progress', '--out', 'out/bench_validation']); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
        r["validate_peak_rss_bytes"] = int(out.stdout.strip().splitlines()[-1]) * 1024
    return r


def kernel_rows(quick, repeat, sim, fast_l, fast_r, bl, br, r) -> dict:
    """The compiled kernel: the real-time call, the C++ step alone, the numpy route.

    The rt call walks the 1 kHz ``paper`` s = 0.01 motion sample by sample (the
    warm-started Newton sees a control loop's steps); the numpy route's batch
    is timed in the same run for the ratio.
    """
    from ski_pin.engine import backend, kernel

    out: dict = {}
    rt = sim.realtime()
    n = 100 if quick else 2000
    P = np.ascontiguousarray(np.stack([fast_l.pose[:n], fast_r.pose[:n]], axis=1))
    T = np.ascontiguousarray(np.stack([fast_l.twist[:n], fast_r.twist[:n]], axis=1))
    A = np.ascontiguousarray(np.stack([fast_l.accel[:n], fast_r.accel[:n]], axis=1))

    def walk():
        for i in range(n):
            rt.inverse_dynamics(P[i], T[i], A[i])

    out["rt_machine_call_s"] = median_time(walk, repeat) / n
    out["rt_machine_over_floor"] = out["rt_machine_call_s"] / r["floor_per_sample_s"]
    if sim.left.backend == "compiled":
        module = backend.compiled_module()
        k = kernel.chain_kernel(sim.left)
        k.seed(sim.left.closed_configuration(fast_l.pose[0]))
        out["kernel_step_per_leg_s"] = min(
            module._time_steps(
                k, np.ascontiguousarray(fast_l.pose[:n]),
                np.ascontiguousarray(fast_l.twist[:n]),
                np.ascontiguousarray(fast_l.accel[:n]), 3,
            )
            for _ in range(3)
        )  # fmt: skip
        # Two threads, each with its own chain data, batch at once (the GIL
        # is released in a batch call): their speed-up over one after the other.
        out.update(thread_rows(module, sim, fast_l, n, repeat))
        # The numpy route in the same run (the reference and the fallback):
        # a machine whose legs' data were made on it.
        with backend.numpy_route():
            ref = SkiSimulator(sim.params)
        out["numpy_rigid_id_machine_batch_per_sample_s"] = median_time(
            lambda: ref.inverse_dynamics(bl, br), max(1, repeat // 2)
        ) / len(bl.time)
        one_l = (fast_l.pose[0], fast_l.twist[0], fast_l.accel[0])
        one_r = (fast_r.pose[0], fast_r.twist[0], fast_r.accel[0])
        out["numpy_rigid_id_machine_single_call_s"] = median_time(
            lambda: (
                ref.left.inverse_dynamics(*one_l),
                ref.right.inverse_dynamics(*one_r),
            ),
            repeat,
        )
    # The control loop's tick distribution (10 s at 1 kHz; 0.5 s when quick).
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import control_loop

    loop = control_loop.run(0.5 if quick else 10.0)
    out["control_loop_call_p50_s"] = loop["feedforward_call_us"]["p50"] * 1e-6
    out["control_loop_call_p99_s"] = loop["feedforward_call_us"]["p99"] * 1e-6
    out["control_loop_tracking_error_max_m"] = (
        loop["plate_tracking_error_max_mm"] * 1e-3
    )
    return out


def thread_rows(module, sim, traj, n: int, repeat: int) -> dict:
    """Two batch calls one after the other, then in two threads at once."""
    from concurrent.futures import ThreadPoolExecutor

    from ski_pin.engine import kernel

    legs = [sim.left.replace(), sim.left.replace()]  # one data each
    q = np.atleast_2d(sim.left.closed_configuration(traj.pose[:n]))
    rest = [np.ascontiguousarray(a[:n]) for a in (traj.pose, traj.twist, traj.accel)]
    calls = [(kernel.chain_kernel(leg), q, *rest, np.zeros((0, 6))) for leg in legs]

    def serial():
        for c in calls:
            module.batch(*c)

    pool = ThreadPoolExecutor(max_workers=2)

    def threaded():
        list(pool.map(lambda c: module.batch(*c), calls))

    one_after_other = median_time(serial, repeat)
    at_once = median_time(threaded, repeat)
    pool.shutdown()
    return {
        "batch_two_calls_serial_s": one_after_other,
        "batch_two_calls_two_threads_s": at_once,
        "batch_two_threads_speedup": one_after_other / at_once,
    }


def generic_rows(quick: bool, repeat: int) -> dict:
    """A machine from another description: the MJCF Delta, six idle rod spins.

    Driven by its platform's position (``task="xyz"``) on the numpy
    reference (open freedoms leave the kernel), per sample, against that
    model's own floor (rnea, the joint Jacobians and the closure Jacobian).
    """
    from ski_pin import Mechanism

    delta = Mechanism.from_mjcf(
        Path(__file__).resolve().parents[1] / "tests" / "data" / "mjcf" / "delta.xml",
        end_effector="platform",
    )
    n = 10 if quick else 200
    t = np.linspace(0.0, 1.0, n)
    amp, w = np.array([0.05, -0.04, 0.03]), 2 * np.pi
    s, c = np.sin(w * t)[:, None], np.cos(w * t)[:, None]
    motion = (np.array([0.0, 0.0, -0.45]) + amp * s, amp * w * c, -amp * w * w * s)
    per_sample = (
        median_time(
            lambda: delta.inverse_dynamics(*motion, task="xyz"), max(1, repeat // 2)
        )
        / n
    )
    q = delta.neutral()
    v = np.zeros(delta.model.nv)
    data = delta.model.createData()

    def floor():
        pin.rnea(delta.model, data, q, v, v)
        pin.computeJointJacobians(delta.model, data, q)
        delta.closure_jacobian(q)

    floor_s = median_time(lambda: [floor() for _ in range(100)], repeat) / 100
    return {
        "generic_delta_task_id_per_sample_s": per_sample,
        "generic_delta_floor_per_sample_s": floor_s,
        "generic_delta_over_its_floor": per_sample / floor_s,
    }


def identification_rows(quick: bool) -> dict:
    """Identification of one leg (regressor in batch, WLS, physical fit)."""
    from ski_pin.identification import Measurements, excitation, identify
    from ski_pin.validation.plants import plant_forces

    leg = SkiSimulator().left
    duration = 5.0 if quick else 10.0  # 10,001 samples at 1 kHz
    traj = excitation(leg, duration=duration, evaluations=0, seed=0)
    noisy, _ = plant_forces(traj)
    m = Measurements.from_arrays(
        traj.time, traj.pose, noisy, leg.actuator_names, smoothing=None
    )
    t0 = time.perf_counter()
    identify(leg, m)
    seconds = time.perf_counter() - t0
    key = "identification_5k_samples_s" if quick else "identification_10k_samples_s"
    return {key: seconds, "identification_per_sample_s": seconds / len(m)}


def controllability_rows(quick: bool) -> dict:
    """The closed-loop table: the default one (quick: one short run), and per tick."""
    from ski_pin.validation.controllability import degradation

    t0 = time.perf_counter()
    if quick:
        table = degradation(time_scales=(0.01,), models=("full",), window=(120, 121))
    else:
        table = degradation()
    seconds = time.perf_counter() - t0
    key = "controllability_quick_run_s" if quick else "controllability_default_table_s"
    return {key: seconds, "controllability_per_tick_s": seconds / table["ticks"].sum()}


def _noop(x):
    return x


def study_rows(quick: bool) -> dict:
    """Design studies: designs/s serially and on 2 Dask workers, task overhead.

    The designs are those of the README's study (workspace, dynamics and
    compliance metrics, 1 s of carving with the skier load); the cluster's
    start-up is timed apart from the run.
    """
    from ski_pin.studies import Study, local_cluster

    study = Study(
        {"geometry.rod_length": (0.72, 0.9), "geometry.rail_height": (0.2, 0.3)},
        metrics=["coverage", "worst_condition", "peak_force_N", "peak_power_W",
                 "compliance_max_um_per_N", "first_frequency_hz",
                 "peak_deflection_mm"],
        duration_s=1.0,
    )  # fmt: skip
    designs = study.latin_hypercube(4 if quick else 16, seed=0)
    study.run(designs[:1], progress=False)  # warm-up
    t0 = time.perf_counter()
    serial = study.run(designs, progress=False)
    t_serial = time.perf_counter() - t0
    out = {"study_designs_per_s_serial": len(designs) / t_serial}
    for group in ("workspace", "dynamics", "compliance"):
        out[f"study_{group}_per_design_s"] = float(serial[f"seconds_{group}"].mean())
    t0 = time.perf_counter()
    with local_cluster(workers=2) as client:
        out["dask_cluster_start_s"] = time.perf_counter() - t0
        study.run(designs[:2], executor=client, progress=False)  # warm the workers
        t0 = time.perf_counter()
        study.run(designs, executor=client, progress=False)
        out["study_designs_per_s_dask_2_workers"] = len(designs) / (
            time.perf_counter() - t0
        )
        n = 50 if quick else 400
        t0 = time.perf_counter()
        client.gather([client.submit(_noop, i, pure=False) for i in range(n)])
        out["dask_per_task_overhead_s"] = (time.perf_counter() - t0) / n
    out["study_dask_2_workers_over_serial"] = (
        out["study_designs_per_s_dask_2_workers"] / out["study_designs_per_s_serial"]
    )
    return out


def table(r: dict) -> str:
    lines = [f"{'measurement':<46}{'value':>14}{'target':>14}  met"]
    for key, value in r.items():
        target = TARGETS.get(key)
        if key.endswith("_m"):
            lines.append(f"{key:<46}{value * 1e6:>11.3g} um")
            continue
        if key.endswith("_s"):
            val = f"{value:.3g} s" if value >= 1 else f"{value * 1e6:.1f} us"
            tgt = (
                ""
                if target is None
                else (f"{target:g} s" if target >= 1 else f"{target * 1e6:.0f} us")
            )
            met = "" if target is None else ("yes" if value <= target else "no")
        else:
            val = f"{value:.4g}"
            tgt = (
                ""
                if target is None
                else (f">= {target:g}" if "factor" in key else f"<= {target:g}")
            )
            met = (
                ""
                if target is None
                else (
                    "yes"
                    if (value >= target if "factor" in key else value <= target)
                    else "no"
                )
            )
        lines.append(f"{key:<46}{val:>14}{tgt:>14}  {met}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="a few samples (CI smoke run)")
    ap.add_argument("--repeat", type=int, default=7, help="runs per median")
    ap.add_argument("--json", default=None, help="also write the JSON to this file")
    ap.add_argument(
        "--memory",
        action="store_true",
        help="also measure the peak RSS of ski-pin validate",
    )
    args = ap.parse_args(argv)
    results = run(args.quick, 3 if args.quick else args.repeat, args.memory)
    doc = {
        "date": time.strftime("%Y-%m-%d"),
        "python": sys.version.split()[0],
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "machine": machine_description(),
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "kernel": kernel_info(),
        "quick": args.quick,
        "results": results,
        "targets": TARGETS,
    }
    text = json.dumps(doc, indent=2)
    print(text)
    print(table(results), file=sys.stderr)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
