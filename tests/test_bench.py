import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_quick_mode_gives_positive_finite_figures(tmp_path):
    # Timings are never asserted; this only keeps the benchmark from rotting.
    out = tmp_path / "bench.json"
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "bench.py"),
            "--quick",
            "--json",
            str(out),
        ],
        check=True,
        capture_output=True,
        timeout=600,
    )
    doc = json.loads(out.read_text())
    assert doc["quick"] is True
    # The targets are for one core: one BLAS thread unless the caller chose.
    assert doc["blas_threads"] == os.environ.get("OPENBLAS_NUM_THREADS", "1")
    results = doc["results"]
    for key in (
        "ik_paper_both_legs_s",
        "kinematic_state_per_leg_sample_s",
        "rigid_id_machine_single_call_s",
        "rigid_id_machine_batch_per_sample_s",
        "rigid_id_machine_long_batch_per_sample_s",
        "floor_per_sample_s",
        "mujoco_id_machine_per_sample_s",
        "mujoco_step_machine_s",
        "compliant_id_machine_per_sample_s",
        "study_designs_per_s_serial",
        "rt_machine_call_s",
        "rt_machine_over_floor",
        "control_loop_call_p99_s",
        "study_designs_per_s_dask_2_workers",
        "dask_per_task_overhead_s",
        "study_dask_2_workers_over_serial",
        "compliant_geometric_machine_per_sample_s",
        "forward_simulation_real_time_factor",
        "forward_simulation_midpoint_real_time_factor",
        "forward_simulation_euler_real_time_factor",
        "midpoint_plate_deviation_from_rk4_m",
        "euler_plate_deviation_from_rk4_m",
        "rk4_plate_tracking_error_m",
        "rigid_batch_over_floor",
        "rigid_batch_over_mujoco",
        "rigid_batch_bytes_per_sample",
        "generic_delta_task_id_per_sample_s",
        "generic_delta_over_its_floor",
    ):
        assert math.isfinite(results[key]) and results[key] > 0, key
    # The accuracy figures are physics, not timings, so they are bounded.
    # Over the quick run (a shorter stretch of the 1 kHz carving step) the
    # measured deviations from RK4 are ~3e-8 m (midpoint) and ~2e-6 m
    # (Euler); the full run's are 0.56 um and 76 um (README). The bounds
    # leave a factor of 30 and keep the order of the methods.
    mid = results["midpoint_plate_deviation_from_rk4_m"]
    euler = results["euler_plate_deviation_from_rk4_m"]
    assert mid < 1e-6
    assert euler < 1e-4
    assert mid < 0.1 * euler  # second order beats first order at the same step
    # RK4 with the inverse-dynamics forces and the PD tracks the plate to
    # well under a micrometre (8e-10 m measured).
    assert results["rk4_plate_tracking_error_m"] < 1e-6
