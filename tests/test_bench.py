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
    ):
        assert math.isfinite(results[key]) and results[key] > 0, key
