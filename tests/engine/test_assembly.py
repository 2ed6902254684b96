"""Assembly: Newton closure of the loops and numeric IK against the closed form."""

import numpy as np
import pytest

import problems
from ski_pin import ConvergenceError, SingularConfigurationError


def test_numeric_closure_recovers_the_closed_form():
    leg = problems.leg("left")
    rng = np.random.default_rng(2)
    for pose in problems.poses("left", 20):
        q_ref = leg.closed_configuration(pose)
        guess = q_ref.copy()
        guess[leg.passive_q] += rng.uniform(-0.05, 0.05, leg.passive_q.size)
        q = leg.close_loops(guess, q_ref[leg.actuated_q])
        assert np.max(np.abs(leg.closure_residual(q))) < 1e-12
        np.testing.assert_allclose(q, q_ref, atol=1e-10)


def test_close_loops_reports_failure_and_singularity():
    leg = problems.leg("left")
    q = leg.closed_configuration(problems.poses("left", 1)[0])
    with pytest.raises(ConvergenceError, match="loop closure did not converge"):
        leg.close_loops(q + 0.3, max_iter=2)
    # Rods exactly vertical: slider spread L1 - L3 = 2b. Singular.
    q_vert = leg.neutral()
    b = leg.params.geometry.platform_half_size
    q_vert[[leg.q_index(n) for n in ("L1", "L3", "L2", "pulley")]] = [b, -b, 1.0, 0.3]
    with pytest.raises(SingularConfigurationError, match="singular configuration"):
        leg.close_loops(q_vert)
