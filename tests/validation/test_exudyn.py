"""The compliance module against an independent elastic model in Exudyn.

Exudyn (finite-element beams, its own static solver) is installed by the test
extra; these tests skip only when it is absent. Nothing from the compliance
module enters the Exudyn model: it is built from the mechanism's tree, its
closures and the members the description declares.
"""

import numpy as np
import pinocchio as pin
import pytest

import problems
from ski_pin import Leg, paper
from ski_pin.exceptions import InputError
from ski_pin.validation import design

exudyn = pytest.importorskip("exudyn")
ex = pytest.importorskip("ski_pin.validation.exudyn")

SELF_CHECK = np.array([0.0, 0.32, 0.92, 0.0, 0.0, 0.0])


def _free(side):
    return Leg(side, gravity=0.0)


def _row_relative(a, b):
    return float((np.abs(a - b) / np.abs(b).max(axis=1, keepdims=True)).max())


def test_the_generic_joint_torque_convention_is_the_one_the_builder_assumes():
    # Re-measure what ski_pin.validation.exudyn takes as Exudyn's convention:
    # a body hangs on a generic joint and carries a pure torque T; whatever
    # rotation is free, the joint's torque on it (joint axes) must be -T.
    from exudyn import itemInterface as ii
    from exudyn.rigidBodyUtilities import RotationMatrix2EulerParameters as r2e

    rng = np.random.default_rng(3)
    for free in ((), (3,), (4,), (5,)):
        R, Rb = pin.exp3(rng.normal(size=3)), pin.exp3(rng.normal(size=3))
        t = rng.normal(size=3)
        for k in free:
            t[k - 3] = 0.0
        SC = exudyn.SystemContainer()
        mbs = SC.AddSystem()
        g = mbs.AddObject(ii.ObjectGround())
        n = mbs.AddNode(
            ii.NodeRigidBodyEP(referenceCoordinates=[0, 0, -1] + list(r2e(Rb)))
        )
        b = mbs.AddObject(
            ii.ObjectRigidBody(nodeNumber=n, mass=1.0, inertia=[1, 1, 1, 0, 0, 0])
        )
        m0 = mbs.AddMarker(
            ii.MarkerBodyRigid(
                bodyNumber=g, localHT=exudyn.HT(rotation=R, translation=[0, 0, -1])
            )
        )
        m1 = mbs.AddMarker(
            ii.MarkerBodyRigid(
                bodyNumber=b,
                localHT=exudyn.HT(rotation=Rb.T @ R, translation=[0, 0, 0]),
            )
        )
        axes = [0 if k in free else 1 for k in range(6)]
        j = mbs.AddObject(
            ii.ObjectJointGeneric(markerNumbers=[m0, m1], constrainedAxes=axes)
        )
        mk = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=b, localPosition=[0, 0, 0]))
        mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mk, loadVector=list(R @ t)))
        mbs.Assemble()
        s = exudyn.SimulationSettings()
        s.staticSolver.verboseMode = 0
        ex.quiet_settings(s)
        s.linearSolver.solverType = exudyn.LinearSolverType.EigenDense
        # The free rotation carries no load and has no stiffness: one linear
        # solve, its singular direction left at zero.
        s.linearSolver.ignoreSingularJacobian = True
        s.staticSolver.newton.active = False
        assert mbs.SolveStatic(s)
        raw = mbs.GetObjectOutput(j, exudyn.OutputVariableType.TorqueLocal)
        np.testing.assert_allclose(ex.joint_torque(axes, raw), -t, atol=1e-6)


def test_the_mesh_study_converges_at_the_order_of_linear_elements():
    leg = _free("left")
    study = ex.mesh_study(leg, SELF_CHECK)
    assert 1.8 < study.order < 2.2  # linear two-node elements: 1/n^2
    # Richardson's estimate of the finest mesh's error is the step from 16
    # to 32 elements over 2^p - 1 (row-relative, like the error).
    C = study.compliances
    row = np.abs(C[-1]).max(axis=1, keepdims=True)
    step = float((np.abs(C[-1] - C[-2]) / row).max())
    assert 0 < study.error <= step


@pytest.fixture(scope="module")
def agreement():
    return ex.cross_check(
        {"left": problems.leg("left"), "right": problems.leg("right")}
    )


def test_the_plate_compliance_agrees_at_nine_poses_on_both_legs(agreement):
    rows = agreement["rows"]
    assert len(rows) == 2 * len(ex.CHECK_POSES) >= 16
    # The poses reach the corners of the box: every sign of x, z and pitch.
    poses = np.array([r["pose"] for r in rows])
    assert len({tuple(np.sign(p[[0, 2, 4]] - [0, 0.86, 0])) for p in poses}) >= 8
    for r in rows:
        assert r["compliance_error"] < 0.02, r  # 2 % of the row's largest entry
    # Measured: <= 0.22 % at 16 elements a member, from the mesh (below).
    assert agreement["compliance_error_max"] < 0.005


def test_the_redundant_reactions_agree_under_gravity_and_a_skier_load(agreement):
    for r in agreement["rows"]:
        assert r["reaction_error"] < 0.02, r  # 2 % of the load's scale
    assert agreement["reaction_error_max"] < 0.005  # measured <= 0.19 %


def test_the_rigid_variant_gives_the_actuator_forces_to_1e_6(agreement):
    for r in agreement["rows"]:
        assert r["rigid_actuator_error"] < 1e-6, r
        # The elastic model deforms (its geometry moves by the deflection),
        # so its actuator forces differ at the deflection's order only.
        assert r["elastic_actuator_error"] < 2e-3, r


def test_the_mesh_converges_to_the_compliance_module(agreement):
    m = agreement["mesh_study"]
    err = m["error_vs_ours"]
    assert err[0] > err[1] > err[2]  # 8, 16, 32 elements
    assert err[2] < 1e-3
    # What remains after extrapolation is below the 16-element difference.
    assert m["extrapolated_error_vs_ours"] < err[1] / 3


def test_shear_deformation_is_the_only_term_the_models_differ_by(agreement):
    # Timoshenko shear (kappa G A) against Euler-Bernoulli: it softens the
    # bending-dominated directions by a fraction of a percent, and nothing by 2 %.
    change = agreement["shear_effect"]
    assert max(change.values()) < 0.02
    assert change["y"] > 1e-3  # the PRU rods bend sideways: shear shows


def test_the_self_check_pose_rigid_forces_match_the_closed_loop_statics():
    leg = problems.leg("left")
    rigid = ex.static_solution(leg, SELF_CHECK, rigid=True).actuator_forces
    ours = leg.inverse_dynamics(SELF_CHECK).actuator_forces[0]
    np.testing.assert_allclose(rigid, ours, rtol=1e-6, atol=1e-6 * np.abs(ours).max())
    # The documented figures of docs/machine.md (-179.90, 17.50, 179.90 N).
    np.testing.assert_allclose(rigid[:3], [-179.90, 17.50, 179.90], atol=0.01)


def test_quasi_static_paper_samples_rigid_forces_match():
    leg = problems.leg("left")
    traj = paper(1.0, rate_hz=0.05)  # every 20 s of the 200 s motion
    for pose in traj.pose[::2]:
        rigid = ex.static_solution(leg, pose, rigid=True).actuator_forces
        ours = leg.inverse_dynamics(pose).actuator_forces[0]
        scale = np.abs(ours).max()
        np.testing.assert_allclose(rigid, ours, rtol=0, atol=1e-6 * scale)


def test_a_tilted_pose_under_a_real_load_shows_the_rods_axial_stiffening():
    # At a pose with pitch, roll and steer, 1 kN down at E. The compliance
    # module is linear; Exudyn's beams are geometrically exact, so under a
    # real load the axial force in the slender piston rod changes its bending
    # stiffness (P-delta), and the pitch, which only that rod's bending
    # blocks, moves by a few percent. The effect is odd in the load's size
    # squared: the +/- pair of the compliance cancels it, and halving the
    # load halves the relative difference.
    pose = np.array([0.1, 0.5, 0.85, 0.2, -0.2, 0.5])
    leg = _free("left")
    C = design.plate_stiffness(leg, pose).compliance
    assert _row_relative(ex.plate_compliance(leg, pose), C) < 0.005

    def pitch_change(newtons):
        w = np.array([0, 0, -newtons, 0, 0, 0])
        d = ex.static_solution(leg, pose, w, gravity=False).plate_displacement
        return (d[4] - (C @ w)[4]) / abs((C @ w)[4])

    full, half = pitch_change(1000.0), pitch_change(500.0)
    assert 0.01 < abs(full) < 0.06  # measured 3.7 %
    assert half == pytest.approx(full / 2, rel=0.05)


def test_bad_input_is_named():
    leg = _free("left")
    q = leg.closed_configuration(SELF_CHECK)
    with pytest.raises(InputError, match="shear"):
        ex.ElasticModel(leg, q, shear="rayleigh")
    with pytest.raises(InputError, match="elements"):
        ex.ElasticModel(leg, q, elements=0)
    with pytest.raises(InputError, match="close the loops"):
        ex.ElasticModel(leg, q + 0.01)
    with pytest.raises(InputError, match="wrench"):
        ex.ElasticModel(leg, q).solve([1.0, 2.0])
    with pytest.raises(InputError, match="doubling"):
        ex.mesh_study(leg, SELF_CHECK, (8, 12, 16))


def test_our_exudyn_model_gives_the_figures_of_the_teams_separate_build():
    # The team's Exudyn model quoted 8.909 um of sag under 1 kN and 46.69 urad
    # of tilt under 100 N m about x at this pose (two-bar truss and tilt).
    C = ex.plate_compliance(_free("left"), SELF_CHECK, elements=32)
    assert 1e9 * C[2, 2] == pytest.approx(8.909, rel=1e-3)
    assert 1e8 * C[3, 3] == pytest.approx(46.69, rel=1e-3)
