"""Member stiffness from deflections that a different model computed."""

from dataclasses import replace

import numpy as np
import pytest

from ski_pin import Leg
from ski_pin.engine.trajectory import Load
from ski_pin.exceptions import InputError
from ski_pin.identification.compliance import identify_compliance
from ski_pin.machines.ski.flexible import static_equilibrium
from ski_pin.machines.ski.workspace import random_reachable_poses


def test_a_softer_steel_is_found_from_the_flexible_legs_deflections():
    # The plant: the discretised flexible leg (a stiffness method on another
    # model, with its geometric nonlinearity) built with steel 15 % softer
    # than the description's. The deflections are the change from the
    # unloaded plate, as a dial gauge would read them.
    nominal = Leg("left")
    mat = nominal.params.material
    soft = Leg("left", nominal.params.replace(material=replace(
        mat, youngs_modulus=0.85 * mat.youngs_modulus,
        shear_modulus=0.85 * mat.shear_modulus)))  # fmt: skip
    rng = np.random.default_rng(0)
    P, W, D = [], [], []
    for pose in random_reachable_poses(nominal, 5, rng):
        d0 = static_equilibrium(soft, pose, None, 8).end_effector_deflection
        for _ in range(3):
            w = np.concatenate([rng.normal(0, 300, 3), rng.normal(0, 30, 3)])
            d = static_equilibrium(
                soft, pose, Load(w[:3], w[3:]), 8
            ).end_effector_deflection
            P.append(pose)
            W.append(w)
            D.append(d - d0)
    fit = identify_compliance(nominal, np.array(P), np.array(W), np.array(D))
    # The members that carry the plate's stiffness come back to 0.85 within
    # the two models' difference (discretisation, P-delta): measured 0.81 to
    # 0.88 with 4 elements a bar; the bound is 6 %.
    for m in ("pru_front_rod", "pru_rear_rod", "piston_rod"):
        assert fit.factors[m] == pytest.approx(0.85, rel=0.06), m
        assert fit.std[m] < 0.05
    # The cylinder barrel stores little of any load's energy: its factor is
    # poorly determined, and its standard deviation says so.
    assert fit.std["cylinder_barrel"] > 5 * fit.std["piston_rod"]
    assert fit.rank == 4


def test_bad_input_is_refused():
    leg = Leg("left")
    with pytest.raises(InputError, match=r"\(N, 6\)"):
        identify_compliance(leg, np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
