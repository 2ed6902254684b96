import math

import numpy as np
import pytest

import problems
from ski_pin import Leg, Load
from ski_pin.engine.beams import (
    Segment,
    Stiffness,
    compatible_coefficients,
    end_deformation,
    internal_forces,
)
from ski_pin.engine.compliance import compliant_inverse_dynamics
from ski_pin.machines.ski.flexible import static_equilibrium
from ski_pin.machines.ski.motions import carving, carving_skier

E = 210e9
STEEL = 7850.0


def test_cantilever_with_an_end_load():
    # Clamped at z = 0, transverse force P along +x at the free end z = L.
    L, EI = 0.8, 15_000.0
    seg = Segment("cantilever", 0.0, L, Stiffness(1e9, EI, 1e4), "start")
    P = 120.0
    # The wall's reaction on the bar, at its base: -P along x and the moment
    # that balances P L about the base: M_y = -(L ez x P ex)_y = -P L.
    base = np.array([-P, 0, 0, 0, -P * L, 0])
    field = internal_forces(seg, base, 0.0, seg.stations())
    d = end_deformation(seg, field)
    assert d[1] == pytest.approx(P * L**3 / (3 * EI), rel=1e-12)  # tip deflection
    assert d[4] == pytest.approx(P * L**2 / (2 * EI), rel=1e-12)  # tip rotation


def test_bar_under_its_own_weight():
    L, d_out = 2.0, 0.03
    A = math.pi * d_out**2 / 4
    g = 9.81
    mu = STEEL * A
    seg = Segment("hanging", 0.0, L, Stiffness(E * A, 1.0, 1.0), "start", 0.0, L, mu)
    # Hanging from its top: put the support at z = 0 with gravity along +z
    # (the bar hangs "down" the z axis); the support pulls with -m g.
    base = np.array([0, 0, -mu * L * g, 0, 0, 0])
    field = internal_forces(
        seg, base, 0.0, seg.stations(), np.array([0, 0, g]), np.zeros(3)
    )
    elongation = end_deformation(seg, field)[0]
    assert elongation == pytest.approx(STEEL * g * L**2 / (2 * E), rel=1e-12)


@pytest.mark.parametrize("theta_deg", [30.0, 45.0, 60.0])
def test_statically_indeterminate_three_bar_truss(theta_deg):
    # Three bars from a common node to the ceiling, at -theta, 0, +theta from
    # vertical, same EA; middle bar length L, side bars L / cos(theta). Load P
    # down at the node. Exact: N_mid = P / (1 + 2 cos^3 theta).
    th = math.radians(theta_deg)
    P, L, EA = 1000.0, 1.0, 2.0e7
    lengths = [L / math.cos(th), L, L / math.cos(th)]
    dirs = np.array(
        [[math.sin(-th), math.cos(th)], [0.0, 1.0], [math.sin(th), math.cos(th)]]
    )
    # Equilibrium of the node: dirs^T N = (0, P). Particular (min-norm) + null space.
    A = dirs.T
    N0 = np.linalg.lstsq(A, np.array([0.0, P]), rcond=None)[0]
    null = np.linalg.svd(A)[2][-1]
    segs = [
        Segment(f"bar{i}", 0.0, Li, Stiffness(EA, 1.0, 1.0))
        for i, Li in enumerate(lengths)
    ]

    def axial_field(seg, n_axial):
        f = np.zeros((seg.stations().size, 6))
        f[:, 0] = n_axial
        return f

    base = [axial_field(s, n) for s, n in zip(segs, N0)]
    direction = [[axial_field(s, n) for s, n in zip(segs, null)]]
    c, _ = compatible_coefficients(segs, base, direction)
    N = N0 + c[0] * null
    assert N[1] == pytest.approx(P / (1 + 2 * math.cos(th) ** 3), rel=1e-12)
    assert N[0] == pytest.approx(N[2], rel=1e-12)


def test_compliant_split_keeps_equilibrium_and_actuator_forces():
    leg = problems.leg("left")
    traj = carving(40.0)
    load = carving_skier(traj)
    rigid = leg.inverse_dynamics(traj, load=load)
    comp = leg.inverse_dynamics(traj, load=load, reaction_split="compliant")
    assert comp.reaction_split == "compliant"
    np.testing.assert_array_equal(comp.actuator_forces, rigid.actuator_forces)
    # The compatible multipliers still solve [S, J^T] x = tau.
    for i in range(len(traj)):
        J = comp.state.closure_jacobians[i]
        np.testing.assert_allclose(
            J.T @ comp.multipliers[i],
            J.T @ rigid.multipliers[i],
            atol=1e-8 * np.abs(rigid.multipliers[i]).max(),
        )
    moved = np.abs(comp.multipliers - rigid.multipliers).max()
    assert moved > 1.0  # the lateral split really changes (tens of N)
    assert comp.plate_deflection.shape == (len(traj), 6)
    assert set(comp.members) == {
        "pru_front_rod",
        "pru_rear_rod",
        "cylinder_barrel",
        "piston_rod",
    }
    assert comp.members["pru_front_rod"].internal_forces.shape == (len(traj), 11, 6)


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
    C, F = comp.plate_deflection[0], fe.plate_deflection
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
    assert "left_plate_deflection_y[m]" in header
    assert "left_pru_front_rod_N_station0[N]" in header
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    traj = carving(20.0)
    ref = problems.leg("left").inverse_dynamics(
        traj, load=carving_skier(traj), reaction_split="compliant"
    )
    col = header.index("left_plate_deflection_y[m]")
    np.testing.assert_allclose(
        data[:, col], ref.plate_deflection[:, 1], rtol=1e-9, atol=1e-15
    )
