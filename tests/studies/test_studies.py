"""Design studies: designs that follow their keys, executors that agree, resume,
errors as rows, the tolerance Monte Carlo against first order, optimisation and
Sobol indices against known answers, and a local cluster that cleans up."""

import os
import socket
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ski_pin import Leg
from ski_pin.exceptions import InputError, ParameterError
from ski_pin.machines.ski.parameters import MechanismParameters
from ski_pin.machines.ski.variation import vary
from ski_pin.studies import (
    Study,
    local_cluster,
    optimise,
    sobol_indices,
    tolerance_study,
)
from ski_pin.studies.study import design_id

NOMINAL = MechanismParameters.default()
CHEAP = dict(
    metrics=["coverage", "worst_condition", "peak_force_N", "peak_power_W"],
    duration_s=0.1,
    box_points=3,
)
RANGES = {
    "geometry.rod_length": (0.75, 0.9),
    "geometry.rail_height": (0.22, 0.28),
}


# ---------------------------------------------------------- custom metrics
# (module level, so that they pickle; Dask ships them by value, below)
def quadratic(params):
    return {"bowl": (params.geometry.rod_length - 0.83) ** 2}


def linear(params):
    g = params.geometry
    return {"lin": 2.0 * g.rod_length + g.rail_height}


def explodes(params):
    if params.geometry.rod_length > 0.85:
        raise RuntimeError("a metric that fails on long rods")
    return {"ok": 1.0}


CALLS = []


def counted(params):
    CALLS.append(params.geometry.rod_length)
    return {"n": float(len(CALLS))}


def dies_once(params):
    # The first design to reach this kills its own worker process mid-task.
    marker = Path(os.environ["SKI_PIN_TEST_KILL_MARKER"])
    if not marker.exists():
        marker.write_text("killed")
        os.kill(os.getpid(), 9)
    return {"rod": params.geometry.rod_length}


# ------------------------------------------------------------------ designs
def test_a_longer_rod_is_a_longer_heavier_body():
    p = vary(NOMINAL, {"geometry.rod_length": 0.9})
    for rod in ("pru_front_rod", "pru_rear_rod"):
        b, b0 = p.body(rod), NOMINAL.body(rod)
        assert b.dimensions[-1] == 0.9
        assert b.mass == pytest.approx(b0.mass * 0.9 / 0.8, rel=1e-12)
        assert b.com[2] == pytest.approx(0.45, rel=1e-12)
    # The URDF follows: the U joint sits at the rod's new end.
    leg = Leg("left", p)
    assert leg.model.jointPlacements[leg.joint_id("pru_front_u_y")].translation[
        2
    ] == pytest.approx(0.9)
    # A key the user varies is not overwritten by the rule.
    q = vary(NOMINAL, {"geometry.rod_length": 0.9, "bodies.pru_front_rod.mass": 3.0})
    assert q.body("pru_front_rod").mass == 3.0


def test_design_keys_are_checked_and_bad_designs_are_named():
    with pytest.raises(ParameterError, match="rod_lenth"):
        vary(NOMINAL, {"geometry.rod_lenth": 0.9})
    with pytest.raises(ParameterError, match="finite"):
        vary(NOMINAL, {"geometry.rod_length": float("nan")})
    with pytest.raises(ParameterError, match="rod_length"):
        vary(NOMINAL, {"geometry.rod_length": 0.2})  # shorter than reachable
    with pytest.raises(ParameterError, match="no such key"):
        Study({"geometry.nope": (0.0, 1.0)})
    with pytest.raises(InputError, match="low < high"):
        Study({"geometry.rod_length": (0.9, 0.7)})
    with pytest.raises(InputError, match="unknown metric"):
        Study(RANGES, metrics=["coverage", "stiffness"])
    assert design_id({"a": 1.0, "b": 2.0}) == design_id({"b": 2.0, "a": 1.0})


def test_an_invalid_design_and_a_failing_one_are_rows_with_their_errors():
    study = Study({"geometry.rod_length": (0.2, 0.9)}, metrics=[explodes])
    df = study.run(
        [{"geometry.rod_length": x} for x in (0.2, 0.8, 0.88)], progress=False
    )
    assert list(df["error_class"]) == ["ParameterError", "", "RuntimeError"]
    assert "rail-to-platform" in df["error_message"][0]
    assert "long rods" in df["error_message"][2]
    assert df["ok"][1] == 1.0 and np.isnan(df["ok"][0])


# ---------------------------------------------------------------- executors
@pytest.fixture(scope="module")
def eight():
    study = Study(RANGES, **CHEAP)
    return study, study.latin_hypercube(8, seed=3)


@pytest.fixture(scope="module")
def serial(eight):
    study, designs = eight
    return study.run(designs, progress=False)


METRIC_COLUMNS = ["coverage", "worst_condition", "peak_force_N", "peak_power_W"]


def test_eight_designs_evaluate_without_error(serial):
    assert (serial["error_class"] == "").all()
    assert serial["peak_force_N"].between(50, 5000).all()
    assert serial["coverage"].between(0, 1).all()


def test_processes_give_the_serial_results(eight, serial):
    study, designs = eight
    df = study.run(designs, executor="processes", workers=2, progress=False)
    assert list(df["design_id"]) == list(serial["design_id"])
    np.testing.assert_allclose(
        df[METRIC_COLUMNS].to_numpy(), serial[METRIC_COLUMNS].to_numpy(), rtol=1e-12
    )


@pytest.fixture(scope="module")
def cluster():
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    with local_cluster(workers=2) as client:
        yield client


def test_dask_gives_the_serial_results(eight, serial, cluster):
    study, designs = eight
    df = study.run(designs, executor=cluster, progress=False)
    assert list(df["design_id"]) == list(serial["design_id"])
    np.testing.assert_allclose(
        df[METRIC_COLUMNS].to_numpy(), serial[METRIC_COLUMNS].to_numpy(), rtol=1e-12
    )


def _listening(pids):
    import psutil

    return [
        c.laddr
        for c in psutil.net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN and c.pid in pids
    ]


def test_the_local_cluster_listens_on_localhost_only_and_is_gone_after():
    import psutil

    me = psutil.Process()
    others = {p.pid for p in me.children(recursive=True)}  # other fixtures'
    before = set(_listening({os.getpid()}))
    with local_cluster(workers=1) as client:
        address = client.scheduler.address
        assert address.startswith("tcp://127.0.0.1:")
        info = client.scheduler_info()
        assert all(w.startswith("tcp://127.0.0.1:") for w in info["workers"])
        pids = {me.pid} | {p.pid for p in me.children(recursive=True)} - others
        listening = _listening(pids)
        assert listening and all(a.ip == "127.0.0.1" for a in listening)
        port = int(address.rsplit(":", 1)[1])
        children = pids - {me.pid}
        assert children  # the worker and its nanny
    with socket.socket() as s:
        s.settimeout(1.0)
        assert s.connect_ex(("127.0.0.1", port)) != 0  # nothing listens
    assert set(_listening({os.getpid()})) <= before
    # The worker processes are gone (multiprocessing's resource tracker may
    # stay; it listens on nothing).
    assert not _listening(children)


def test_a_worker_killed_mid_study_loses_no_design(tmp_path, monkeypatch):
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    monkeypatch.setenv("SKI_PIN_TEST_KILL_MARKER", str(tmp_path / "killed"))
    study = Study({"geometry.rod_length": (0.75, 0.9)}, metrics=[dies_once])
    designs = study.latin_hypercube(8, seed=5)
    with local_cluster(workers=2) as client:
        df = study.run(designs, executor=client, progress=False)
    assert (tmp_path / "killed").exists()  # a worker did die
    assert sorted(df["design_id"]) == sorted(design_id(d) for d in designs)
    assert df["design_id"].is_unique and (df["error_class"] == "").all()
    np.testing.assert_allclose(
        df["rod"], [d["geometry.rod_length"] for d in designs], rtol=0
    )


def test_resume_runs_only_the_missing_designs(tmp_path):
    out = tmp_path / "results.parquet"
    study = Study({"geometry.rod_length": (0.75, 0.9)}, metrics=[counted])
    designs = study.latin_hypercube(8, seed=2)
    CALLS.clear()
    full = study.run(designs, progress=False, resume=out)
    assert len(CALLS) == 8 and pd.read_parquet(out).shape[0] == 8
    # A run stopped after three designs: keep only them in the file.
    pd.read_parquet(out).iloc[:3].to_parquet(out, index=False)
    CALLS.clear()
    again = study.run(designs, progress=False, resume=out)
    assert len(CALLS) == 5
    assert sorted(again["design_id"]) == sorted(full["design_id"])
    assert again["design_id"].is_unique
    # Another study's file is refused, not overwritten.
    other = Study({"geometry.rail_height": (0.2, 0.3)}, metrics=[counted])
    with pytest.raises(InputError, match="another study"):
        other.run(other.latin_hypercube(2), progress=False, resume=out)


# --------------------------------------------------------------- tolerances
def test_zero_tolerance_gives_zero_pose_error():
    df = tolerance_study(0.0, 2, samples=4, progress=False)
    cols = [c for c in df if c.startswith("pose_error_")]
    assert len(cols) == 6 and (df["error_class"] == "").all()
    assert df[cols].to_numpy().max() < 1e-7  # mm / mrad


def test_one_perturbed_rod_matches_the_first_order_prediction():
    # Prediction from the closed-form IK g(pose, c) = act: with the commands
    # fixed, dpose = -(dg/dpose)^-1 (dg/dc) dc; both Jacobians by central
    # differences of the IK, none from the forward kinematics that the
    # study runs.
    from ski_pin.studies.tolerance import motion_poses, pose_errors

    dc = 2e-5
    poses = motion_poses("carving_skier", 3)
    leg = Leg("left", NOMINAL)
    act = leg.inverse_kinematics(poses)
    bent = vary(NOMINAL, {"geometry.rod_length": 0.8 + dc})
    got = pose_errors(bent, (poses, act))
    h = 1e-6
    longer = Leg("left", vary(NOMINAL, {"geometry.rod_length": 0.8 + h}))
    shorter = Leg("left", vary(NOMINAL, {"geometry.rod_length": 0.8 - h}))
    predicted = []
    for p in poses:
        J = np.column_stack(
            [
                (leg.inverse_kinematics(p + h * e) - leg.inverse_kinematics(p - h * e))
                / (2 * h)
                for e in np.eye(6)
            ]
        )
        dg_dc = (longer.inverse_kinematics(p) - shorter.inverse_kinematics(p)) / (2 * h)
        predicted.append(-np.linalg.solve(J, dg_dc) * dc)
    worst = 1e3 * np.abs(np.array(predicted)).max(axis=0)
    values = np.array(list(got.values()))
    np.testing.assert_allclose(values, worst, rtol=1e-3, atol=1e-9)
    assert values[2] > 1e-3  # the rod's error shows in z (mm)


# ------------------------------------------------------------- optimisation
def test_optimise_finds_a_known_optimum():
    study = Study({"geometry.rod_length": (0.7, 0.95)}, metrics=[quadratic])
    res = optimise(study, "bowl", maxiter=20, popsize=8, seed=1)
    assert res.design["geometry.rod_length"] == pytest.approx(0.83, abs=2e-3)
    assert res.objective < 1e-5
    assert len(res.evaluations) >= 8


def test_optimise_respects_a_penalty_constraint():
    study = Study({"geometry.rod_length": (0.7, 0.95)}, metrics=[quadratic])
    # bowl >= 0.0025 pushes the optimum to 0.83 +/- 0.05.
    res = optimise(study, "bowl", {"bowl": (0.0025, None)}, maxiter=30, seed=2)
    assert abs(res.design["geometry.rod_length"] - 0.83) == pytest.approx(
        0.05, abs=3e-3
    )


def test_sobol_indices_of_a_linear_metric_match_the_variance_split():
    # y = 2 c + z_r with c uniform on a range of width 0.15 and z_r on 0.06:
    # S1 = ST = (2 * 0.15)^2 / ((2 * 0.15)^2 + 0.06^2) for c.
    study = Study(RANGES, metrics=[linear])
    df = study.run(study.saltelli(256, seed=0), progress=False)
    idx = sobol_indices(study.parameters, df, ["lin"]).set_index("parameter")
    share = 0.3**2 / (0.3**2 + 0.06**2)
    assert idx.loc["geometry.rod_length", "S1"] == pytest.approx(share, abs=0.02)
    assert idx.loc["geometry.rail_height", "ST"] == pytest.approx(1 - share, abs=0.02)
    with pytest.raises(InputError, match="Saltelli"):
        sobol_indices(study.parameters, df.iloc[:5], ["lin"])


def test_optimise_takes_scipy_constraints_on_the_metrics_row():
    from scipy.optimize import NonlinearConstraint

    study = Study({"geometry.rod_length": (0.7, 0.95)}, metrics=[quadratic])
    # rod_length <= 0.8 (read from the row): the optimum moves to the bound.
    c = NonlinearConstraint(lambda row: row["geometry.rod_length"], -np.inf, 0.8)
    res = optimise(study, "bowl", [c], maxiter=30, seed=4)
    assert res.design["geometry.rod_length"] == pytest.approx(0.8, abs=3e-3)


def test_the_rating_margin_is_the_sizing_reports_smallest_margin():
    # Against the sizing module's own margins (rated / peak per actuator and
    # kind), on the same motions and loads: the study takes their minimum.
    import dataclasses

    from ski_pin.machines.ski.ratings import example_ratings_path, read_ratings
    from ski_pin.machines.ski.sizing import actuator_report
    from ski_pin.validation.cases import default_motions, truncate

    params = dataclasses.replace(NOMINAL, ratings=read_ratings(example_ratings_path()))
    study = Study(
        {"geometry.rod_length": (0.75, 0.9)}, metrics=["rating_margin"],
        nominal=params, duration_s=0.2,
    )  # fmt: skip
    df = study.run([{"geometry.rod_length": 0.8}], progress=False)
    assert df["error_class"][0] == ""
    carving = next(m for m in default_motions() if m.name == "carving_skier")
    margins = []
    for side in ("left", "right"):
        traj = truncate(carving.trajectory(side), 0.2)
        res = Leg(side, params).inverse_dynamics(traj, load=carving.load(traj))
        for a in actuator_report(res, params.ratings).actuators:
            margins += [a.force_margin, a.speed_margin, a.power_margin]
    assert df["rating_margin"][0] == pytest.approx(min(margins), rel=1e-12)
