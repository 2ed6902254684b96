import numpy as np
import pytest

import problems
from ski_pin.engine.structure import RANK_TOL, mobility, numerical_rank


@pytest.mark.parametrize("side", ["left", "right"])
def test_leg_mobility_at_100_random_configurations(side):
    leg = problems.leg(side)
    for pose in problems.poses(side, 100):
        r = mobility(leg, leg.closed_configuration(pose))
        assert (r.closure_rows, r.rank, r.dof, r.redundant) == (12, 9, 6, 3)
        assert r.platform_labels == ("Tx", "Tz", "Rx")
        # The rank decision is far from the threshold on both sides.
        kept, dropped = r.rank_gap
        assert kept > 1e-3 and dropped < 1e-13
        assert dropped < RANK_TOL < kept


def test_machine_has_12_dof():
    sim = problems.machine()
    combined = sim.combined()
    for pl, pr in zip(problems.poses("left", 100), problems.poses("right", 100)):
        r = mobility(combined, sim.closed_configuration(pl, pr), platform=False)
        assert (r.closure_rows, r.rank, r.dof, r.redundant) == (24, 18, 12, 6)


def test_2t1r_by_moving_the_parallel_actuators():
    # Independent route: close the loops numerically after changing L1, L2, L3
    # (pulley, pitch, steer held) and look at how the platform centre moves.
    leg = problems.leg("left")
    rng = np.random.default_rng(4)
    for pose in problems.poses("left", 10):
        q0 = leg.closed_configuration(pose)
        M0 = leg.frame_placement(q0, leg.platform_frame)
        act = q0[leg.actuated_q].copy()
        act[:3] += rng.uniform(-0.01, 0.01, 3)
        q1 = leg.close_loops(q0, act)
        M1 = leg.frame_placement(q1, leg.platform_frame)
        d = M1.translation - M0.translation
        R = M0.rotation.T @ M1.rotation
        assert abs(d[1]) < 1e-12  # no Ty
        assert abs(R[0, 1]) < 1e-12 and abs(R[0, 2]) < 1e-12  # rotation about x only
        # and it does move (by more than 1e-6 m or rad, far above the 1e-12 checks)
        assert np.linalg.norm([d[0], d[2], np.arctan2(R[2, 1], R[1, 1])]) > 1e-6


def test_numerical_rank_threshold_on_a_known_matrix():
    rng = np.random.default_rng(0)
    U, _ = np.linalg.qr(rng.standard_normal((12, 12)))
    V, _ = np.linalg.qr(rng.standard_normal((15, 15)))
    s = np.zeros((12, 15))
    s[np.arange(9), np.arange(9)] = np.logspace(0, -3, 9)
    s[9, 9] = 1e-11  # below RANK_TOL: numerically zero
    rank, sv = numerical_rank(U @ s @ V.T)
    assert rank == 9
    assert sv[9] == pytest.approx(1e-11, rel=1e-3)


def test_the_leg_and_the_stewart_platform_have_no_idle_or_passive_freedom():
    import problems
    from ski_pin import StewartPlatform

    leg = problems.leg("left")
    r = leg.mobility(leg.closed_configuration(problems.poses("left", 1, seed=3)[0]))
    assert (r.dof, r.actuated, r.idle, r.underactuated) == (6, 6, 0, 0)
    assert r.idle_basis.shape == (leg.model.nv, 0)
    plat = StewartPlatform()
    s = plat.mobility(plat.closed_configuration(plat.stewart.neutral_pose))
    assert (s.dof, s.actuated, s.idle, s.underactuated) == (6, 6, 0, 0)
