"""Design figures: the plate's compliance, who sets it, stresses, modes."""

import numpy as np
import pytest

import problems
from ski_pin import Leg, Load
from ski_pin.validation import design

POSE = np.array([0.0, 0.32, 0.92, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def stiffness():
    return design.plate_stiffness(Leg("left", gravity=0.0), POSE)


def test_the_compliance_is_symmetric_positive_definite(stiffness):
    C = stiffness.compliance
    scale = np.abs(C).max()
    np.testing.assert_allclose(C, C.T, rtol=0, atol=1e-12 * scale)  # Maxwell-Betti
    assert np.all(np.linalg.eigvalsh(0.5 * (C + C.T)) > 0)


def test_clapeyron_each_diagonal_entry_is_twice_the_members_energy(stiffness):
    # The deflection comes from the unit-load method (Gauss quadrature); the
    # energies from each member's own diagram (Simpson over its stations,
    # exact for the linear diagrams of end loads): two routes to one number.
    total = sum(stiffness.member_energy.values())
    np.testing.assert_allclose(np.diag(stiffness.compliance), 2 * total, rtol=1e-9)
    share = stiffness.member_share
    np.testing.assert_allclose(sum(share.values()), 1.0, rtol=1e-12)
    # The piston rod alone blocks the pitch of the plate.
    assert stiffness.dominant_member["ry"] == "piston_rod"
    assert share["piston_rod"][4] > 0.8
    # Sideways, the two PRU rods share the load equally.
    assert stiffness.dominant_member["y"] == "pru_front_rod + pru_rear_rod"


def test_the_end_effector_inertia_and_the_rayleigh_bound(stiffness):
    leg = problems.leg("left")
    M = design.end_effector_inertia(leg, leg.closed_configuration(POSE))
    mass = sum(leg.params.body(b).mass for b in leg.end_effector_bodies)
    np.testing.assert_allclose(np.diag(M)[:3], mass, rtol=1e-12)
    f = design.natural_frequencies(stiffness, M)
    assert np.all(np.diff(f) >= 0) and f[0] > 0
    # Rayleigh: the lowest frequency lies below every single-direction one.
    K = np.linalg.inv(stiffness.compliance)
    single = np.sqrt(np.diag(K) / np.diag(M)) / (2 * np.pi)
    assert f[0] <= single.min() * (1 + 1e-12)


def test_stresses_scale_with_the_load_and_stay_in_units(stiffness):
    leg = Leg("left", gravity=0.0)
    w = np.array([0.0, -160.0, -392.4, 0.0, 10.0, 0.0])
    one = leg.inverse_dynamics(
        POSE, load=Load(w[:3], w[3:]), reaction_split="compliant"
    )
    two = leg.inverse_dynamics(
        POSE, load=Load(2 * w[:3], 2 * w[3:]), reaction_split="compliant"
    )
    u1 = design.stress_utilisation(leg, one)
    u2 = design.stress_utilisation(leg, two)
    for m in u1:
        np.testing.assert_allclose(u2[m], 2 * u1[m], rtol=1e-9)  # linear elastic
        assert 0 < u1[m][0] < 1  # a fraction of the 355 MPa yield


def test_the_plate_compliance_matches_the_exudyn_figures_the_team_quoted(stiffness):
    # The team's own Exudyn model of the leg's load path at this level pose,
    # built outside the package, gave 8.909 um of sag under 1 kN and 46.69 urad
    # of tilt under 100 N m about x (the validation issue). Our Exudyn model
    # (tests/validation/test_exudyn.py) computes the same entries; this test
    # keeps the compliance module on the figures of that third, separate
    # build. Measured: 8.9081 um and 46.689 urad (1e-4, 3e-5 relative).
    C = stiffness.compliance
    assert 1e6 * C[2, 2] * 1e3 == pytest.approx(8.909, rel=1e-3)
    assert 1e6 * C[3, 3] * 1e2 == pytest.approx(46.69, rel=1e-3)


def test_a_stress_against_the_hand_computed_one(stiffness):
    # One station by hand: sigma = |N|/A + |M_b| c/I, tau = |T| c/J with c
    # the outer radius (half the diameter), von Mises sqrt(sigma^2 + 3 tau^2).
    leg = Leg("left", gravity=0.0)
    w = np.array([30.0, -160.0, -392.4, 5.0, 10.0, -2.0])
    res = leg.inverse_dynamics(
        POSE, load=Load(w[:3], w[3:]), reaction_split="compliant"
    )
    u = design.stress_utilisation(leg, res)
    for m in leg.members:
        F = res.members[m.name].internal_forces[0]  # (stations, 6)
        d = m.outer_diameter
        r_in = 0.5 * np.sqrt(max(d**2 - 4 * m.area / np.pi, 0.0))  # tube bore
        area = np.pi / 4 * (d**2 - 4 * r_in**2)
        I = np.pi / 64 * (d**4 - (2 * r_in) ** 4)
        np.testing.assert_allclose(area, m.area, rtol=1e-9)
        np.testing.assert_allclose(I, m.second_moment, rtol=1e-9)
        c = d / 2
        sigma = np.abs(F[:, 0]) / area + np.hypot(F[:, 3], F[:, 4]) * c / I
        tau = np.abs(F[:, 5]) * c / (2 * I)  # J = 2 I for a circular section
        vm = np.sqrt(sigma**2 + 3 * tau**2).max()
        assert u[m.name][0] == pytest.approx(vm / leg.params.material.yield_strength)


def test_every_moving_body_lowers_the_frequencies():
    # The flexible leg (every body, the bars' mass) against the end-effector
    # bodies alone on the compliance module's support: more mass on nearly
    # the same stiffness can only lower each frequency (Courant-Fischer); the
    # discretisation converges (4 against 8 elements, measured 0.9 %).
    from ski_pin.machines.ski.flexible import flexible_modes

    leg = problems.leg("left")
    stiff = design.plate_stiffness(Leg("left", gravity=0.0), POSE)
    alone = design.natural_frequencies(
        stiff, design.end_effector_inertia(leg, leg.closed_configuration(POSE))
    )
    four, eight = flexible_modes(leg, POSE, 4), flexible_modes(leg, POSE, 8)
    assert np.all(four.frequencies_hz[:2] < alone[:2])
    np.testing.assert_allclose(
        four.frequencies_hz[:3], eight.frequencies_hz[:3], rtol=0.02
    )
    # The first mode pitches the plate on the piston rod; the second sways it.
    assert np.argmax(eight.plate_participation[0]) == 4  # ry
    assert np.argmax(eight.plate_participation[1]) == 1  # y
    np.testing.assert_allclose(eight.plate_participation.sum(axis=1), 1.0)
