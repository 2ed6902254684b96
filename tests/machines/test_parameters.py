import math
from importlib import resources

import numpy as np
import pinocchio as pin
import pytest

from ski_pin import MechanismParameters, ParameterError
from ski_pin.machines.ski.parameters import ACTUATOR_NAMES

DEFAULT_TEXT = (
    resources.files("ski_pin.machines.ski").joinpath("data/default.toml").read_text()
)


def test_default_holds_mechanism_md_values():
    p = MechanismParameters.default()
    g = p.geometry
    assert (g.rod_length, g.platform_half_size, g.cylinder_top_offset) == (
        0.8,
        0.175,
        0.175,
    )
    assert (g.rail_height, g.cylinder_base_y, g.cylinder_base_z, g.plate_height) == (
        0.25,
        0.175,
        0.05,
        0.12,
    )
    assert np.allclose(
        p.strokes.lower, [0.30, 0.45, -1.20, 0.0, -math.pi / 6, -math.pi / 2]
    )
    assert np.allclose(
        p.strokes.upper, [1.20, 1.09, -0.30, 5.0, math.pi / 6, math.pi / 2]
    )
    assert p.material.youngs_modulus == 210e9 and p.gravity == 9.81


def test_density_masses_match_the_spec_figures():
    # docs/machine.md prints these masses rounded to 3-4 digits.
    p = MechanismParameters.default()
    rho = 7850.0
    assert p.body("pru_front_rod").mass == pytest.approx(
        rho * math.pi / 4 * (0.04**2 - 0.032**2) * 0.8, rel=1e-14
    )
    assert p.body("pru_front_rod").mass == pytest.approx(2.841, abs=5e-4)
    assert p.body("platform").mass == pytest.approx(19.23, abs=5e-3)
    assert p.body("cylinder_rod").mass == pytest.approx(1.734, abs=5e-4)


def test_inertias_agree_with_pinocchio_shape_formulas():
    # Independent route: pinocchio's own Inertia.FromBox / FromCylinder.
    p = MechanismParameters.default()
    for b in p.bodies:
        if b.shape == "box":
            ref = pin.Inertia.FromBox(b.mass, *b.dimensions).inertia
        elif b.shape == "cylinder":
            ref = pin.Inertia.FromCylinder(
                b.mass, b.dimensions[0], b.dimensions[1]
            ).inertia
        else:  # tube = outer solid cylinder minus inner one, same density
            od, idia, length = b.dimensions
            mo = b.mass * od**2 / (od**2 - idia**2)
            mi = mo - b.mass
            ref = (
                pin.Inertia.FromCylinder(mo, od / 2, length).inertia
                - pin.Inertia.FromCylinder(mi, idia / 2, length).inertia
            )
        np.testing.assert_allclose(
            b.inertia(), ref, rtol=1e-12, atol=1e-15, err_msg=b.name
        )


def test_member_sections():
    rod = MechanismParameters.default().member("pru_rod")
    assert rod.area == pytest.approx(math.pi / 4 * (0.04**2 - 0.032**2))
    assert rod.second_moment == pytest.approx(math.pi / 64 * (0.04**4 - 0.032**4))


def _with(old: str, new: str) -> str:
    assert old in DEFAULT_TEXT
    return DEFAULT_TEXT.replace(old, new, 1)


@pytest.mark.parametrize(
    "old,new,field",
    [
        ("rod_length = 0.80", "rod_length = -0.8", "geometry.rod_length"),
        ("plate_height = 0.12", "plate_height = 0.0", "geometry.plate_height"),
        ("mass = 60.0", "mass = 0.0", "bodies.carriage.mass"),
        ("L1 = [0.30, 1.20]", "L1 = [1.20, 0.30]", "strokes.L1"),
        ("L2 = [0.45, 1.09]", "L2 = [0.45, 0.45]", "strokes.L2"),
        (
            "inner_diameter = 0.050",
            "inner_diameter = 0.070",
            "members.cylinder_barrel.inner_diameter",
        ),
    ],
)
def test_bad_values_name_the_field(old, new, field):
    with pytest.raises(ParameterError) as err:
        MechanismParameters.from_toml_string(_with(old, new))
    assert err.value.field == field
    assert field in str(err.value)


def test_rod_shorter_than_smallest_reachable_height_is_refused():
    # Rails at 0.25 m; level platform with the cylinder retracted sits at
    # z_D + L2_min = 0.50 m, so a rod must be longer than 0.25 m.
    text = _with("rail_height = 0.25", "rail_height = -0.40")
    with pytest.raises(ParameterError, match="rail-to-platform height 0.9 m") as err:
        MechanismParameters.from_toml_string(text)
    assert err.value.field == "geometry.rod_length"


def test_unknown_and_missing_keys_are_named(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text(_with("[geometry]\n", "[geometry]\nrod_lenght = 0.8\n"))
    with pytest.raises(ParameterError, match="geometry.rod_lenght.*unknown key"):
        MechanismParameters.from_toml(f)
    with pytest.raises(ParameterError, match="bodies.wheel.*unknown body"):
        MechanismParameters.from_toml_string(
            DEFAULT_TEXT + "\n[bodies.wheel]\nmass = 1.0\n"
        )
    with pytest.raises(ParameterError, match="geometry.plate_height.*missing"):
        MechanismParameters.from_toml_string(_with("plate_height = 0.12", ""))
    with pytest.raises(ParameterError, match="not valid TOML"):
        MechanismParameters.from_toml_string("[geometry\n")


def test_parameters_are_frozen():
    p = MechanismParameters.default()
    with pytest.raises(AttributeError):
        p.gravity = 1.0  # type: ignore[misc]
    assert [n for n in ACTUATOR_NAMES] == ["L1", "L2", "L3", "L4", "pitch", "steer"]
