"""Straight elastic bars against the closed-form beam formulas."""

import math

import numpy as np
import pytest

from ski_pin.engine.beams import (
    Segment,
    Stiffness,
    compatible_coefficients,
    end_deformation,
    internal_forces,
)

# Every test on both routes: the numpy reference is checked against physics.
pytestmark = pytest.mark.usefixtures("route")

E = 210e9  # steel [Pa]
STEEL = 7850.0  # [kg/m^3]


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
