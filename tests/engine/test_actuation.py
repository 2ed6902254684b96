"""The actuation solve: the fast minimum-norm multipliers, tested directly."""

import numpy as np
import pytest

import problems
import ski_pin.engine.actuation as actuation
from ski_pin.engine.actuation import _min_norm_multipliers, solve_actuation
from ski_pin.machines.ski.motions import carving, carving_skier


@pytest.fixture(scope="module")
def carving_state():
    leg = problems.leg("left")
    traj = carving(200.0)  # 501 samples
    return leg, leg.kinematic_state(traj), traj


def _pinv_min_norm(J, rows, mu):
    """Minimum-norm lambda with J^T lambda = J_s^T mu, by the pseudo-inverse."""
    rhs = np.einsum("nrv,nr->nv", J[:, rows], mu)
    return np.einsum("ncv,nv->nc", np.linalg.pinv(J.transpose(0, 2, 1)), rhs)


@pytest.mark.parametrize("with_passive_inverse", [True, False])
def test_woodbury_multipliers_equal_the_pseudo_inverse(
    carving_state, with_passive_inverse
):
    leg, state, _ = carving_state
    J, rows = state.closure_jacobians, state.independent_rows
    rng = np.random.default_rng(3)
    mu = rng.standard_normal((J.shape[0], len(rows))) * 100.0
    if with_passive_inverse:
        act = np.argmax(leg.selection, axis=0)
        passive = np.setdiff1d(np.arange(leg.model.nv), act)
        lam = _min_norm_multipliers(J, rows, mu, state.passive_inverse, passive)
    else:
        lam = _min_norm_multipliers(J, rows, mu)
    expected = _pinv_min_norm(J, rows, mu)
    # The same vector from a Woodbury solve and an SVD: 1e-9 of its size.
    np.testing.assert_allclose(
        lam, expected, rtol=0, atol=1e-9 * np.abs(expected).max()
    )


def test_the_fast_path_needs_no_pseudo_inverse_fallback(carving_state, monkeypatch):
    leg, state, traj = carving_state
    calls = []
    real = np.linalg.pinv

    def counting_pinv(a, *args, **kw):
        calls.append(a.shape[0])
        return real(a, *args, **kw)

    monkeypatch.setattr(actuation.np.linalg, "pinv", counting_pinv)
    from ski_pin.engine.dynamics import inverse_dynamics

    res = inverse_dynamics(
        leg, state, leg.end_effector_frame, traj.pose, carving_skier(traj)
    )
    # Every sample is solved by the fast path: a wrong Woodbury sign would
    # leave residuals that the fallback silently repairs (2498 of 2501).
    assert sum(calls) == 0, f"{sum(calls)} samples fell back to the pseudo-inverse"
    assert res.equation_residual.max() < 1e-9 * np.abs(res.actuator_forces).max()


def test_solve_actuation_without_structure_falls_back_exactly():
    # No independent rows given: the pseudo-inverse solves the system.
    rng = np.random.default_rng(0)
    S = np.zeros((5, 2))
    S[0, 0] = S[1, 1] = 1.0
    J = rng.standard_normal((4, 3, 5))
    u_true = rng.standard_normal((4, 2))
    lam_true = rng.standard_normal((4, 3))
    tau = u_true @ S.T + np.einsum("ncv,nc->nv", J, lam_true)
    u, lam, residual = solve_actuation(S, J, tau)
    np.testing.assert_allclose(u, u_true, atol=1e-10)
    np.testing.assert_allclose(lam, lam_true, atol=1e-10)
    assert residual.max() < 1e-10
