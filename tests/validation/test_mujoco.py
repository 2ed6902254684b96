import mujoco
import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Trajectory
from ski_pin.machines.ski.motions import carving, carving_skier, paper
from ski_pin.validation.metrics import peak_normalised_error
from ski_pin.validation.mujoco import (
    MJ_ACTUATED,
    build_mujoco_model,
    joint_map,
    mass_matrix,
    mujoco_inverse_dynamics,
    mujoco_tracking,
)


def _lateral_params():
    """The default machine with every body's centre of mass moved off y = 0.

    The defaults put every centre on y = 0, where a writer that forgot to
    mirror a lateral offset for the right leg would go unnoticed.
    """
    from dataclasses import replace

    from ski_pin import MechanismParameters

    p = MechanismParameters.default()
    bodies = tuple(
        replace(b, com=(b.com[0] + 0.01, b.com[1] + 0.02 + 0.003 * k, b.com[2]))
        for k, b in enumerate(p.bodies)
    )
    return p.replace(bodies=bodies)


@pytest.mark.parametrize("lateral", [False, True], ids=["default", "lateral_com"])
@pytest.mark.parametrize("side", ["left", "right"])
def test_mass_matrices_agree_at_random_closed_configurations(side, lateral):
    from ski_pin import Leg

    params = _lateral_params() if lateral else None
    leg = Leg(side, params) if lateral else problems.leg(side)
    model = build_mujoco_model(params, side=side)
    data = mujoco.MjData(model)
    jm = joint_map(model, leg.joint_names, MJ_ACTUATED)
    for pose in problems.poses(side, 20, seed=31):
        q = leg.closed_configuration(pose)
        qpos = np.zeros(model.nq)
        qpos[jm.qpos] = q
        M_mj = mass_matrix(model, data, qpos)[np.ix_(jm.dof, jm.dof)]
        M_pin = pin.crba(leg.model, leg.data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(M_mj, M_pin, atol=1e-10)


def test_mujoco_inverse_dynamics_without_a_leg_uses_the_models_side():
    traj = carving(50.0, side="right")
    load = carving_skier(traj)
    theirs = mujoco_inverse_dynamics(build_mujoco_model(side="right"), traj, load)
    ours = problems.leg("right").inverse_dynamics(traj, load=load)
    assert (
        peak_normalised_error(ours.actuator_forces, theirs.actuator_forces).max() < 1e-6
    )


def test_two_leg_mujoco_model_has_both_legs_by_name():
    model = build_mujoco_model(side="both")
    sim = problems.machine()
    jm = joint_map(model, sim.combined().joint_names, sim.combined().actuated_joints)
    assert model.nv == 30 and model.neq == 4 and len(jm.actuated_dof) == 12


CASES = [
    ("left", lambda side: paper(1.0, 100.0, side=side), False),
    ("left", lambda side: paper(0.01, 1000.0, side=side), False),
    ("right", lambda side: paper(0.01, 1000.0, side=side), False),
    ("left", lambda side: carving(1000.0, side=side), True),
    ("right", lambda side: carving(1000.0, side=side), True),
]


@pytest.mark.parametrize("side,make,loaded", CASES)
def test_actuator_forces_agree_with_mujoco(side, make, loaded):
    leg = problems.leg(side)
    traj = make(side)
    load = carving_skier(traj) if loaded else None
    ours = leg.inverse_dynamics(traj, load=load)
    theirs = mujoco_inverse_dynamics(
        build_mujoco_model(side=side), traj, load, leg=leg, state=ours.state
    )
    err = peak_normalised_error(ours.actuator_forces, theirs.actuator_forces)
    # Both are exact rigid-body models: agreement to 1e-6 peak-normalised
    # (the seed reports 0.12-0.98% against Adams).
    assert err.max() < 1e-6, err
    assert theirs.residual.max() < 1e-8


def test_mujoco_forward_cosimulation_tracks_within_its_softness():
    leg = problems.leg("left")
    full = paper(0.01, 1000.0)
    traj = Trajectory(
        full.time[:501], full.pose[:501], full.twist[:501], full.accel[:501]
    )
    ref = leg.inverse_dynamics(traj)
    tk = mujoco_tracking(build_mujoco_model(side="left"), leg, traj, ref)
    # MuJoCo's welds leak 1e-4 of the unconstrained dynamics (impedance 0.9999):
    # sub-millimetre tracking over 0.5 s with a light PD, welds closed to < 1 um.
    assert tk.plate_position_error.max() < 1e-3
    assert tk.closure_gap.max() < 1e-6
    assert len(tk.time) == len(traj)
