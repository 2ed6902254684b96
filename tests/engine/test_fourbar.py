"""A planar four-bar closed by a 3D point closure: the generic engine, new machine."""

import numpy as np
import pinocchio as pin
import pytest

from ski_pin import Mechanism
from ski_pin.engine.structure import mobility

# Crank-rocker (Grashof: 0.3 + 1.0 <= 1.0 + 0.8), hinges about y, links along
# x, gravity in the plane of motion.
A, B, C, D = 0.3, 1.0, 0.8, 1.0


def _link(name, length, mass=1.0):
    ixx = mass * (0.02**2 + 0.02**2) / 12
    iyy = mass * (length**2 + 0.02**2) / 12
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{iyy}"/></inertial>
  </link>"""


def _hinge(name, parent, child, x):
    limit = '<limit lower="-6.3" upper="6.3" effort="1" velocity="1"/>'
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{x} 0 0"/><axis xyz="0 1 0"/>'
        f"{limit}</joint>"
    )


def _fixed(name, parent, child, x):
    return (
        f'<joint name="{name}" type="fixed"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{x} 0 0"/></joint>'
    )


URDF = f"""<?xml version="1.0"?>
<robot name="fourbar">
  <link name="ground"/>
  <link name="ground_pivot"/>
  <link name="rocker_tip"/>
  {_link("crank", A)}{_link("coupler", B)}{_link("rocker", C)}
  {_fixed("ground_pivot_mount", "ground", "ground_pivot", D)}
  {_hinge("crank_joint", "ground", "crank", 0.0)}
  {_hinge("coupler_joint", "crank", "coupler", A)}
  {_hinge("rocker_joint", "coupler", "rocker", B)}
  {_fixed("rocker_tip_mount", "rocker", "rocker_tip", C)}
</robot>"""

SIDECAR = {
    "format": "ski_pin-closures/1",
    "closures": [
        {
            "name": "ground_pivot",
            "type": "point_3d",
            "parent_frame": "ground_pivot",
            "child_frame": "rocker_tip",
        }
    ],
    "actuated_joints": ["crank_joint"],
}


@pytest.fixture(scope="module")
def fourbar():
    mech = Mechanism.from_urdf(URDF, SIDECAR)
    # An assembled configuration to start from: crank up, coupler and rocker
    # found by Newton.
    q0 = np.array([-0.6, 0.2, 1.6])
    return mech, mech.close_loops(q0, np.array([-0.6]))


def test_mobility_of_the_point_closed_fourbar(fourbar):
    mech, q = fourbar
    r = mobility(mech, q, platform=False)
    # 3 point rows, 2 independent in the plane: 1 DOF, 1 redundant row.
    assert (r.closure_rows, r.rank, r.dof, r.redundant) == (3, 2, 1, 1)


def test_closure_is_met_and_the_tip_sits_on_the_pivot(fourbar):
    mech, q = fourbar
    tip = mech.frame_placement(q, "rocker_tip").translation
    np.testing.assert_allclose(tip, [D, 0, 0], atol=1e-12)


def test_power_balance_along_a_crank_motion(fourbar):
    mech, q0 = fourbar
    t = np.linspace(0.0, 1.0, 1001)
    w = 2 * np.pi
    th = -0.6 + 0.3 * np.sin(w * t)
    state = mech.state_from_actuators(
        th[:, None],
        (0.3 * w * np.cos(w * t))[:, None],
        (-0.3 * w * w * np.sin(w * t))[:, None],
        q0,
        t,
    )
    assert state.max_closure_error < 1e-9
    res = mech.state_inverse_dynamics(state)
    data = mech.model.createData()
    E = np.array(
        [
            pin.computeKineticEnergy(mech.model, data, q, v)
            + pin.computePotentialEnergy(mech.model, data, q)
            for q, v in zip(state.q, state.v)
        ]
    )
    h = t[1] - t[0]
    dE = (E[:-4] - 8 * E[1:-3] + 8 * E[3:-1] - E[4:]) / (12 * h)
    power = (res.actuator_forces[:, 0] * state.actuator_velocities[:, 0])[2:-2]
    assert np.max(np.abs(power - dE)) / np.max(np.abs(dE)) < 1e-6
    # The closure force balances: the tip reaction is a pure force.
    assert res.reaction("ground_pivot").joint.shape == (len(t), 6)
    assert np.allclose(res.reaction("ground_pivot").joint[:, 3:], 0.0)


def test_fourbar_against_mujoco(fourbar):
    from ski_pin.validation.metrics import peak_normalised_error
    from ski_pin.validation.mujoco import (
        projected_inverse_dynamics,
    )
    from ski_pin.validation.mujoco_generic import mujoco_model_from_mechanism

    mech, q0 = fourbar
    t = np.linspace(0.0, 1.0, 201)
    w = 2 * np.pi
    state = mech.state_from_actuators(
        (-0.6 + 0.3 * np.sin(w * t))[:, None],
        (0.3 * w * np.cos(w * t))[:, None],
        (-0.3 * w * w * np.sin(w * t))[:, None],
        q0,
        t,
    )
    ours = mech.state_inverse_dynamics(state)
    model = mujoco_model_from_mechanism(mech)
    theirs = projected_inverse_dynamics(
        model,
        mech,
        state,
        None,
        joint_names=mech.joint_names,
        actuated=mech.actuated_joints,
        equalities=["ground_pivot"],
        plate_site="",
    )
    assert (
        peak_normalised_error(ours.actuator_forces, theirs.actuator_forces).max() < 1e-6
    )


# The same four-bar with the rocker free to spin about its own axis (x) after
# its hinge: the tip's point closure sits on that axis, so the spin moves no
# actuator and no other body, an idle freedom (a rod between two spherical
# joints has one).
SPIN_URDF = URDF.replace(
    _hinge("rocker_joint", "coupler", "rocker", B),
    _hinge("rocker_joint", "coupler", "rocker_hub", B)
    + '<joint name="rocker_spin" type="revolute"><parent link="rocker_hub"/>'
    '<child link="rocker"/><origin xyz="0 0 0"/><axis xyz="1 0 0"/>'
    '<limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>',
).replace(
    '<link name="rocker_tip"/>', '<link name="rocker_tip"/><link name="rocker_hub"/>'
)


def _spin_fourbar(actuated, end_effector=None):
    mech = Mechanism.from_urdf(
        SPIN_URDF, SIDECAR, actuated=actuated, end_effector=end_effector
    )
    q = np.zeros(mech.model.nq)
    q[[mech.q_index(j) for j in ("crank_joint", "coupler_joint", "rocker_joint")]] = (
        Mechanism.from_urdf(URDF, SIDECAR).close_loops(
            np.array([-0.6, 0.2, 1.6]), np.array([-0.6])
        )
    )
    q[mech.q_index("rocker_spin")] = 0.7  # any spin: the loop stays closed
    assert np.max(np.abs(mech.closure_residual(q))) < 1e-12
    return mech, q


def test_the_freedoms_are_classified_actuated_idle_and_passive(fourbar):
    mech, q = fourbar
    plain = mech.mobility(q)
    assert (plain.dof, plain.actuated, plain.idle, plain.underactuated) == (1, 1, 0, 0)
    spin, q_spin = _spin_fourbar(["crank_joint"])
    r = spin.mobility(q_spin)
    # One more joint, the same closure: 2 DOF, the crank's and the spin.
    assert (r.dof, r.redundant, r.actuated, r.idle, r.underactuated) == (2, 1, 1, 1, 0)
    # The idle motion is the spin alone, by hand: every other rate zero.
    e = np.zeros(spin.model.nv)
    e[spin.v_index("rocker_spin")] = 1.0
    assert abs(abs(float(r.idle_basis[:, 0] @ e)) - 1.0) < 1e-12
    # Held at its actuator, the four-bar with the coupler as end effector has
    # no passive motion; without actuators the crank's motion is passive
    # (it moves the coupler) and the spin stays idle.
    free, q_free = _spin_fourbar([], end_effector="coupler")
    f = free.mobility(q_free)
    assert (f.dof, f.actuated, f.idle, f.underactuated) == (2, 0, 1, 1)
    # The passive motion moves the coupler; the idle one does not.
    data = free.model.createData()
    pin.computeJointJacobians(free.model, data, q_free)
    JE = pin.getFrameJacobian(
        free.model, data, free.frame_id("coupler"), pin.LOCAL_WORLD_ALIGNED
    )
    assert np.linalg.norm(JE @ f.underactuated_basis[:, 0]) > 0.1
    assert np.linalg.norm(JE @ f.idle_basis[:, 0]) < 1e-12


def test_assembly_from_anywhere_closes_idle_freedoms_and_reports_what_cannot():
    from ski_pin.exceptions import ConvergenceError, SingularConfigurationError

    spin, q_ref = _spin_fourbar(["crank_joint"])
    crank = q_ref[[spin.v_index("crank_joint")]]
    # Newton with the actuator held calls the idle spin singular ...
    with pytest.raises(SingularConfigurationError):
        spin.close_loops(q_ref, crank)
    # ... damped least squares closes it from the neutral configuration.
    a = spin.assemble(actuators=crank)
    assert a.residual < 1e-10 and a.start == "neutral"
    assert np.max(np.abs(spin.closure_residual(a.q))) < 1e-10
    assert a.q[spin.q_index("crank_joint")] == crank[0]  # held exactly
    assert a.tried[-1] == (a.start, a.residual)
    # A ground pivot out of reach (3 m away, the links reach A + B + C = 2.1 m):
    # every start fails (the neutral one and eight random), and the error names
    # the best residual, the stretched chain's gap of 0.9 m.
    out_of_reach = URDF.replace(
        _fixed("ground_pivot_mount", "ground", "ground_pivot", D),
        _fixed("ground_pivot_mount", "ground", "ground_pivot", 3.0),
    )
    far = Mechanism.from_urdf(out_of_reach, SIDECAR)
    with pytest.raises(ConvergenceError, match=r"9 starts.*residual 9\.000e-01"):
        far.assemble(seeds=8)


def test_assembly_of_the_generic_leg_from_a_far_start():
    import problems
    from ski_pin.machines.catalog import default_urdf_dir

    leg = problems.leg("left")
    pose = np.array([0.05, 0.35, 0.9, 0.1, 0.05, -0.1])
    q_true = leg.closed_configuration(pose)
    generic = Mechanism.from_files(default_urdf_dir() / "left_leg.urdf")
    act = q_true[generic.actuated_q]
    far = q_true + np.random.default_rng(4).uniform(-0.6, 0.6, q_true.shape)
    a = generic.assemble(far, act)
    assert a.residual < 1e-10
    np.testing.assert_array_equal(a.q[generic.actuated_q], act)
    # The same actuators close the same leg (its assembly mode, near the start).
    np.testing.assert_allclose(generic.end_effector_pose(a.q), pose, atol=1e-8)


def test_an_idle_spin_is_resolved_by_the_minimum_norm_rule_and_changes_no_force(
    fourbar,
):
    # The four-bar with the spinning rocker driven by its crank: the spin moves
    # nothing, so the crank torque must be the plain four-bar's (a different
    # model of the same machine: one joint more, the same physics). The rule:
    # the rates have no component along the idle motion (here: spin rate 0).
    import problems
    from ski_pin import SingularConfigurationError

    plain, q0 = fourbar
    spin, q_spin = _spin_fourbar(["crank_joint"])
    t = np.linspace(0.0, 1.0, 101)
    w = 2 * np.pi
    drive = (
        (-0.6 + 0.3 * np.sin(w * t))[:, None],
        (0.3 * w * np.cos(w * t))[:, None],
        (-0.3 * w * w * np.sin(w * t))[:, None],
    )
    ref = plain.state_inverse_dynamics(plain.state_from_actuators(*drive, q0, t))
    state = spin.state_from_actuators(*drive, q_spin, t)
    assert state.max_closure_error < 1e-10
    assert np.abs(state.v[:, spin.v_index("rocker_spin")]).max() < 1e-12
    assert np.abs(state.a[:, spin.v_index("rocker_spin")]).max() < 1e-12
    res = spin.state_inverse_dynamics(state)
    peak = np.abs(ref.actuator_forces).max()
    assert np.abs(res.actuator_forces - ref.actuator_forces).max() < 1e-9 * peak
    assert res.equation_residual.max() < 1e-9 * peak
    # A genuine singularity is still one: the leg's rods exactly vertical.
    leg = problems.leg("left")
    q_vert = leg.neutral()
    b = leg.params.geometry.platform_half_size
    q_vert[[leg.q_index(n) for n in ("L1", "L3", "L2", "pulley")]] = [b, -b, 1.0, 0.3]
    act = q_vert[leg.actuated_q][None]
    with pytest.raises(SingularConfigurationError, match="singular configuration"):
        leg.state_from_actuators(act, np.zeros((1, 6)), np.zeros((1, 6)), q_vert)


def test_assembly_reports_the_two_modes_of_the_four_bar_and_not_the_spin():
    from ski_pin.engine.assembly import joint_origins

    # Crank held at -0.6 rad: the coupler-rocker hinge sits where the circle
    # of radius B about the crank tip meets the circle of radius C about the
    # ground pivot, at two points (elbow up, elbow down), by hand.
    tip = A * np.array([np.cos(-0.6), 0.0, -np.sin(-0.6)])
    pivot = np.array([D, 0.0, 0.0])
    d = np.linalg.norm(pivot - tip)
    along = (B**2 - C**2 + d**2) / (2 * d)
    off = np.sqrt(B**2 - along**2)
    e = (pivot - tip) / d
    n = np.array([-e[2], 0.0, e[0]])  # in the x-z plane, normal to e
    by_hand = sorted([tuple(tip + along * e + s * off * n) for s in (1, -1)])
    for mech in (Mechanism.from_urdf(URDF, SIDECAR), _spin_fourbar(["crank_joint"])[0]):
        a = mech.assemble(actuators=np.array([-0.6]), seeds=8, all_modes=True)
        assert len(a.modes) == 2  # the spin's angle is no third mode
        hinge = mech.joint_id("rocker_joint")
        found = sorted(tuple(joint_origins(mech, q)[hinge - 1]) for q in a.modes)
        np.testing.assert_allclose(found, by_hand, atol=1e-9)
