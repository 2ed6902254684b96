"""Mechanism descriptions: specs, members in the sidecar, inertias, mirroring."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from ski_pin import ClosureFileError
from ski_pin.engine.description import (
    JointSpec,
    LinkSpec,
    MemberSpec,
    TreeSpec,
    mirror_spec,
    sidecar_text,
    solid_inertia,
)


@pytest.mark.parametrize(
    "shape, dims, reference",
    [
        ("box", (0.6, 0.12, 0.04), lambda m: pin.Inertia.FromBox(m, 0.6, 0.12, 0.04)),
        ("cylinder", (0.03, 0.45), lambda m: pin.Inertia.FromCylinder(m, 0.03, 0.45)),
    ],
)
def test_solid_inertias_match_pinocchios(shape, dims, reference):
    # Pinocchio's own constructors are the independent route.
    np.testing.assert_allclose(
        solid_inertia(shape, 4.0, dims), reference(4.0).inertia, rtol=1e-12
    )


def test_tube_inertia_is_the_outer_cylinder_minus_the_bore():
    do, di, L, rho = 0.04, 0.032, 0.8, 7850.0
    m_out = rho * math.pi * (do / 2) ** 2 * L
    m_in = rho * math.pi * (di / 2) ** 2 * L
    hollow = (
        pin.Inertia.FromCylinder(m_out, do / 2, L).inertia
        - pin.Inertia.FromCylinder(m_in, di / 2, L).inertia
    )
    np.testing.assert_allclose(
        solid_inertia("tube", m_out - m_in, (do, di, L)), hollow, rtol=1e-12
    )


def test_member_round_trips_through_the_sidecar():
    tube = MemberSpec.tube(
        "rod", "hinge", 0.04, 0.032, 210e9, 81e9, z_start=0.0, z_end=0.8,
        mass=2.84, mass_start=0.0, mass_end=0.8, yield_strength=355e6,
    )  # fmt: skip
    assert MemberSpec.from_json(json.loads(json.dumps(tube.to_json())), "x") == tube
    # A section given by A, I, J (any shape) survives too.
    bar = MemberSpec(
        "bar", "slide", -0.5, 0.0, 1e-4, 2e-9, 3e-9, 70e9, 26e9,
        known_end="end", known_joint="tip", free_length_joint="slide",
        free_length_offset=0.1,
    )  # fmt: skip
    assert MemberSpec.from_json(bar.to_json(), "x") == bar
    # The tube's section properties are the textbook ones.
    assert tube.area == pytest.approx(math.pi / 4 * (0.04**2 - 0.032**2), rel=1e-15)
    assert tube.polar_moment == pytest.approx(2 * tube.second_moment, rel=1e-15)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"extent_m": [0.8, 0.0]}, "extent_m: needs start < end"),
        ({"section": {"outer_diameter_m": 0.03, "inner_diameter_m": 0.04}}, "inner"),
        ({"material": {"youngs_modulus_Pa": "steel", "shear_modulus_Pa": 1.0}},
         "youngs_modulus_Pa: needs a finite number"),
        ({"known_end": "middle"}, "known_end"),
        ({"section": {"area_m2": -1.0, "second_moment_m4": 1.0,
                      "polar_moment_m4": 1.0}}, "area: must be > 0"),
    ],
)  # fmt: skip
def test_a_bad_member_entry_names_the_member_and_the_key(change, message):
    tube = MemberSpec.tube(
        "rod", "hinge", 0.04, 0.032, 210e9, 81e9, z_start=0.0, z_end=0.8
    )
    doc = {**tube.to_json(), **change}
    with pytest.raises(ClosureFileError, match=f"member 'rod'.*{message}"):
        MemberSpec.from_json(doc, "test.closures.json")


def test_mirroring_reflects_origins_axes_and_inertias_and_keeps_members():
    member = MemberSpec.tube("m", "j", 0.02, 0.0, 1e9, 1e9, z_start=0.0, z_end=1.0)
    spec = TreeSpec(
        "t",
        (
            LinkSpec("base"),
            LinkSpec(
                "a", 1.0, (0.1, 0.2, 0.3), (1, 0.1, 0.2, 0.1, 2, 0.3, 0.2, 0.3, 3)
            ),
        ),
        (JointSpec("j", "revolute", "base", "a", (0.5, 0.4, 0.0), (0.0, 1.0, 0.0)),),
        (),
        ("j",),
        ("j",),
        (),
        members=(member,),
    )
    m = mirror_spec(spec, "t_mirrored", "right")
    assert m.joints[0].xyz == (0.5, -0.4, 0.0)
    assert m.joints[0].axis == (0.0, 1.0, 0.0)  # a pseudo-vector along y stays
    assert m.links[1].com == (0.1, -0.2, 0.3)
    I = np.reshape(m.links[1].inertia, (3, 3))
    assert I[0, 1] == -0.1 and I[1, 2] == -0.3 and I[0, 2] == 0.2
    assert m.members == (member,)  # members lie along z, which mirroring keeps
    doc = json.loads(sidecar_text(m, "t.urdf"))
    assert doc["members"][0]["name"] == "m"
