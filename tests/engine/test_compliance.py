import math

import numpy as np
import pytest

import problems
from ski_pin import Leg, Load
from ski_pin.engine.beams import (
    Segment,
    internal_forces,
)
from ski_pin.engine.compliance import compliant_inverse_dynamics
from ski_pin.machines.ski.flexible import static_equilibrium
from ski_pin.machines.ski.motions import carving, carving_skier

# Every test on both routes: the numpy reference is checked against physics.
pytestmark = pytest.mark.usefixtures("route")

E = 210e9
STEEL = 7850.0


def test_compliant_split_keeps_equilibrium():
    leg = problems.leg("left")
    traj = carving(40.0)
    load = carving_skier(traj)
    rigid = leg.inverse_dynamics(traj, load=load)
    comp = leg.inverse_dynamics(traj, load=load, reaction_split="compliant")
    assert comp.reaction_split == "compliant"
    # The compatible multipliers solve the same [S, J^T] x = tau: they differ
    # from the minimum-norm ones by a self-equilibrated set, in the null space
    # of J^T (whose virtual work on any compatible motion is zero).
    for i in range(len(traj)):
        J = comp.state.closure_jacobians[i]
        np.testing.assert_allclose(
            J.T @ comp.multipliers[i],
            J.T @ rigid.multipliers[i],
            atol=1e-8 * np.abs(rigid.multipliers[i]).max(),
        )
    moved = np.abs(comp.multipliers - rigid.multipliers).max()
    assert moved > 1.0  # the lateral split really changes (tens of N)
    assert set(comp.members) == {
        "pru_front_rod",
        "pru_rear_rod",
        "cylinder_barrel",
        "piston_rod",
    }
    assert comp.members["pru_front_rod"].internal_forces.shape == (len(traj), 11, 6)


# ----------------------------------------------------------------------------
# The split from the outside: complementary energy, computed here from the
# reactions and the beam formulas only, for a weightless leg at rest (no
# distributed loads: each bar's internal force follows from its base joint's
# reaction alone).


def _static_weightless_case():
    leg = Leg("left", gravity=0.0)
    pose = np.array([0.05, 0.32, 0.9, 0.2, 0.1, 0.3])
    w = np.array([30.0, -160.0, -392.4, 5.0, 10.0, 2.0])
    load = Load(w[:3], w[3:])
    comp = leg.inverse_dynamics(pose, load=load, reaction_split="compliant")
    return leg, pose, w, load, comp


def _energy(leg, res, lam):
    """Complementary energy U* [J] of the leg's bars for multipliers ``lam``."""
    from ski_pin.engine.beams import energy_inner
    from ski_pin.engine.compliance import member_segment
    from ski_pin.engine.reactions import reactions_from

    reactions = reactions_from(leg, res.tree_wrenches, res.joint_placements, lam[None])
    total = 0.0
    for m in leg.members:
        seg = member_segment(m)
        if m.free_length_joint is not None:  # the piston rod: its free length
            free = res.state.q[0, leg.q_index("L2")] - m.free_length_offset
            seg = Segment(seg.name, -free, 0.0, seg.stiffness, "start")
        else:
            seg = Segment(seg.name, seg.z_start, seg.z_end, seg.stiffness, "start")
        # The parent's wrench on the bar at its joint origin (z = 0); a
        # weightless bar at rest passes it on unchanged.
        W = reactions[m.joint].joint[0]
        field = internal_forces(seg, W, 0.0, seg.stations())
        total += 0.5 * energy_inner(seg, field, field)
    return total


def test_the_compatible_split_minimises_the_complementary_energy():
    leg, pose, w, load, comp = _static_weightless_case()
    lam_c = comp.multipliers[0]
    J = comp.state.closure_jacobians[0]
    U, s, _ = np.linalg.svd(J)
    null = U[:, np.sum(s > 1e-9 * s[0]) :]  # self-equilibrated directions
    assert null.shape[1] == 3
    U0 = _energy(leg, comp, lam_c)
    # Compatibility: dU*/dc = 0 along every redundant direction (central
    # differences, exact for a quadratic), and a true minimum.
    for k in range(3):
        h = 1e-3 * np.abs(lam_c).max()
        up = _energy(leg, comp, lam_c + h * null[:, k])
        down = _energy(leg, comp, lam_c - h * null[:, k])
        slope = (up - down) / (2 * h)
        curvature = (up - 2 * U0 + down) / h**2
        assert curvature > 0
        # The slope vanishes to rounding: 1e-6 of the slope one step away.
        assert abs(slope) < 1e-6 * curvature * h
    rigid = leg.inverse_dynamics(pose, load=load)
    assert _energy(leg, comp, rigid.multipliers[0]) > U0


def test_clapeyron_the_load_does_twice_the_stored_energy_in_work():
    # A linear structure loaded statically from zero: the work of the load
    # through the end-effector deflection, 1/2 w . d, equals the
    # complementary energy stored in the bars. The deflection comes from the
    # unit-load method, the energy from the bars' own internal forces.
    leg, pose, w, load, comp = _static_weightless_case()
    work = 0.5 * w @ comp.end_effector_deflection[0]
    np.testing.assert_allclose(work, _energy(leg, comp, comp.multipliers[0]), rtol=1e-9)


def _lever_integral(z, y, far, breaks):
    """Integral of y(z) (far - z) over the stations' span, piece by piece.

    Between the ``breaks`` (where the bar's own mass starts or ends) the
    moment diagram is one polynomial of degree <= 3, fitted exactly through
    the stations of that piece.
    """
    edges = [z[0], *[b for b in breaks if z[0] < b < z[-1]], z[-1]]
    total = 0.0
    for a, b in zip(edges, edges[1:]):
        inside = (z >= a - 1e-12) & (z <= b + 1e-12)
        deg = min(3, int(inside.sum()) - 1)
        p = np.polynomial.Polynomial.fit(z[inside], y[inside], deg).convert()
        q = (p * np.polynomial.Polynomial([far, -1.0])).integ()
        total += q(b) - q(a)
    return total


def test_tip_deflections_are_the_M_over_EI_integrals_of_the_members_own_diagram():
    # Curvature M/EI times the lever to the far end, integrated over the
    # member's diagram (11 stations; the moment is a cubic between the ends
    # of the bar's own mass): the tip deflection of each bar (a missing lever
    # arm was off by 40-119 %).
    leg = problems.leg("left")
    traj = carving(20.0)
    comp = leg.inverse_dynamics(
        traj, load=carving_skier(traj), reaction_split="compliant"
    )
    for m in leg.members:
        r = comp.members[m.name]
        EI = m.youngs_modulus * m.second_moment
        for i in (0, 17, 40):
            z = r.stations
            if m.free_length_joint is not None:  # stations move with L2
                free = comp.state.q[i, leg.q_index("L2")] - m.free_length_offset
                z = np.linspace(-free, 0.0, r.stations.size)
            far = z[-1] if m.known_end == "start" else z[0]
            # The diagram holds the moment of the far part on the known part,
            # so one formula serves a bar known at either end: the far end
            # moves by the integral of kappa (far - z) (Taylor, clamped end).
            breaks = (m.mass_start, m.mass_end)
            Mx, My = r.internal_forces[i, :, 3], r.internal_forces[i, :, 4]
            dx = _lever_integral(z, My / EI, far, breaks)
            dy = -_lever_integral(z, Mx / EI, far, breaks)
            tip = r.end_deformation[i]
            scale = max(abs(dx), abs(dy))
            assert scale > 1e-9  # the bars really bend (tens of nm and up)
            assert tip[1] == pytest.approx(dx, abs=1e-6 * scale), m.name
            assert tip[2] == pytest.approx(dy, abs=1e-6 * scale), m.name


def test_piston_rod_takes_over_the_barrels_axial_force():
    # In series: the axial force at the piston rod's lower end (the barrel
    # top) is the barrel's at its top, less the weight and inertia of the
    # part of the rod inside the barrel (a few N of some hundreds).
    leg = problems.leg("left")
    traj = carving(50.0)
    comp = leg.inverse_dynamics(
        traj, load=carving_skier(traj), reaction_split="compliant"
    )
    barrel = comp.members["cylinder_barrel"].axial_force[:, -1]
    piston = comp.members["piston_rod"].axial_force[:, 0]
    rod = leg.params.body("cylinder_rod")
    rod_len = -2 * rod.com[2]
    free = comp.state.q[:, leg.q_index("L2")] - 0.45
    inner_mass = rod.mass * (rod_len - free) / rod_len
    a_max = 2.0 * 9.81  # gravity plus the motion's accelerations, generous
    bound = inner_mass * a_max
    assert np.all(np.abs(piston - barrel) <= bound)
    # Away from the zero crossings the two have the same sign (a flipped
    # outward normal gives piston = -barrel, up to 550 N off).
    clear = np.abs(barrel) > bound
    assert clear.sum() > 0.8 * len(traj)
    assert np.all(np.sign(piston[clear]) == np.sign(barrel[clear]))


def test_each_bars_own_weight_at_a_static_pose():
    # At rest, N(base) - N(top) = -m g cos(theta) (tension positive; theta the
    # bar's tilt from vertical): the bar's weight along its axis.
    leg = problems.leg("left")
    pose = np.array([0.05, 0.32, 0.9, 0.2, 0.1, 0.3])
    comp = leg.inverse_dynamics(pose, reaction_split="compliant")
    q = comp.state.q[0]
    g = leg.params.gravity
    for name, hinge in (
        ("pru_front_rod", "pru_front_hinge"),
        ("pru_rear_rod", "pru_rear_hinge"),
        ("cylinder_barrel", "prpr_base_hinge"),
    ):
        N = comp.members[name].axial_force[0]
        m = leg.params.body(name).mass
        theta = q[leg.q_index(hinge)]  # rotation of the bar from vertical
        assert N[0] - N[-1] == pytest.approx(-m * g * math.cos(theta), rel=1e-9)


def test_geometric_iteration_converges_and_reports_the_correction():
    leg = problems.leg("left")
    traj = carving(20.0)
    load = carving_skier(traj)
    res = leg.inverse_dynamics(
        traj, load=load, reaction_split="compliant", geometric_correction=True
    )
    assert 1 <= res.geometric_iterations <= 5
    assert res.force_correction.shape == (6,)
    # Deflections are ~1e-4 of the bar lengths: so is the correction, far
    # below the seed's claimed 9.61% -> 0.98%.
    assert 0 < res.force_correction[:4].max() < 1e-2
    # The iterated state sits at the deflected pose: translation added, the
    # small rotation composed in world axes (a flipped sign is 2 deflections
    # away, ~1e-5 m; the last iteration moves it by ~1e-10 m).
    from scipy.spatial.transform import Rotation

    for i in range(len(traj)):
        moved = leg.end_effector_pose(res.state.q[i])
        np.testing.assert_allclose(
            moved[:3], traj.pose[i, :3] + res.end_effector_deflection[i, :3], atol=1e-9
        )
        R_moved = Rotation.from_euler("XYZ", moved[3:])
        R_expected = Rotation.from_rotvec(
            res.end_effector_deflection[i, 3:]
        ) * Rotation.from_euler("XYZ", traj.pose[i, 3:])
        assert (R_moved.inv() * R_expected).magnitude() < 1e-9
    assert np.abs(res.end_effector_deflection[:, :3]).max() > 1e-6  # a real move
    with pytest.raises(ValueError, match="needs reaction_split='compliant'"):
        leg.inverse_dynamics(traj, load=load, geometric_correction=True)
    with pytest.raises(ValueError, match="unknown reaction_split"):
        leg.inverse_dynamics(traj, reaction_split="elastic")


@pytest.fixture(scope="module")
def flexible_case():
    pose = np.array([0.05, 0.32, 0.9, 0.2, 0.1, 0.3])
    return pose


def _errors(leg, pose, load, n):
    comp = compliant_inverse_dynamics(leg, leg.kinematic_state(pose), pose[None], load)
    fe = static_equilibrium(leg, pose, load, n)
    C, F = comp.end_effector_deflection[0], fe.end_effector_deflection
    rel = lambda a, b: np.linalg.norm(a - b) / np.linalg.norm(b)  # noqa: E731
    return (
        rel(F[:3], C[:3]),
        rel(F[3:], C[3:]),
        rel(fe.multipliers, comp.multipliers[0]),
    )


def test_flexible_reference_converges_in_the_linear_regime(flexible_case):
    # Small loads (no gravity, 1% of the skier load): geometric nonlinearity
    # is negligible, so the lumped model must converge to the beam theory.
    leg = Leg("left", gravity=0.0)
    load = Load(
        np.array([30.0, -160.0, -392.4]) * 0.01, np.array([5.0, 10.0, 2.0]) * 0.01
    )
    errs = {n: _errors(leg, flexible_case, load, n) for n in (2, 4, 8, 16)}
    trans = [errs[n][0] for n in (2, 4, 8, 16)]
    # O(1/N^2): each halving of the element size divides the error by ~4.
    for a, b in zip(trans, trans[1:]):
        assert 3.0 < a / b < 5.0
    assert max(errs[16]) < 1e-2


def test_flexible_reference_at_full_skier_load(flexible_case):
    # Under gravity and the full load the reactions and the translation agree
    # to 1%; the rotation differs by a few percent, and that difference is the
    # geometric (second-order) effect the linear theory leaves out: it grows
    # in proportion to the load.
    leg = problems.leg("left")
    w = (np.array([30.0, -160.0, -392.4]), np.array([5.0, 10.0, 2.0]))
    trans, rot, lam = _errors(leg, flexible_case, Load(*w), 16)
    assert trans < 1e-2 and lam < 1e-2
    nograv = Leg("left", gravity=0.0)
    rot_full = _errors(nograv, flexible_case, Load(*w), 8)[1]
    rot_tenth = _errors(nograv, flexible_case, Load(w[0] * 0.1, w[1] * 0.1), 8)[1]
    assert rot_full / rot_tenth == pytest.approx(10.0, rel=0.25)
    assert rot < 0.05


def test_cli_dynamics_with_the_compliant_split(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "f.csv"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "dynamics",
            "--trajectory",
            "carving",
            "--rate",
            "20",
            "--load",
            "skier",
            "--reaction-split",
            "compliant",
            "--reactions",
            "--out",
            str(out),
        ],
        check=True,
        capture_output=True,
    )
    header = out.read_text().splitlines()[0].split(",")
    assert "left_end_effector_deflection_y[m]" in header
    assert "left_pru_front_rod_N_station0[N]" in header
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    traj = carving(20.0)
    ref = problems.leg("left").inverse_dynamics(
        traj, load=carving_skier(traj), reaction_split="compliant"
    )
    col = header.index("left_end_effector_deflection_y[m]")
    np.testing.assert_allclose(
        data[:, col], ref.end_effector_deflection[:, 1], rtol=1e-9, atol=1e-15
    )
