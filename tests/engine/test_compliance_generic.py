"""The compliance module on a machine other than the ski leg.

The Stewart platform's six legs are two-force members (U joint at the base,
a point closure or spherical joint at the top): with gravity off and the
platform at rest, each leg carries only its axial force, so the plate
compliance has a closed form. The virtual work of the leg forces ``f`` with
``J^T f = w`` (``J`` the leg-rate Jacobian, ``dL = J dx``) and the leg
elongations ``L / (E A) f`` give ``dx = J^-1 diag(L / EA) J^-T w``.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ski_pin import Load, StewartParameters, StewartPlatform

#: A pose away from the neutral one, so that J has no symmetry to hide behind.
POSE_OFFSET = np.array([0.03, -0.02, 0.05, 0.04, -0.03, 0.1])


def leg_rate_jacobian(p: StewartParameters, pose: np.ndarray) -> tuple[np.ndarray, ...]:
    """Closed form: rows [u_k, r_k x u_k] and the leg lengths L_k [m]."""
    R = Rotation.from_euler("XYZ", pose[3:]).as_matrix()
    r = p.platform_points() @ R.T  # platform joints from the plate frame, world
    legs = pose[:3] + r - p.base_points()
    L = np.linalg.norm(legs, axis=1)
    u = legs / L[:, None]
    return np.hstack([u, np.cross(r, u)]), L


def test_stewart_declares_its_legs_as_members():
    plat = StewartPlatform()
    names = {m.name for m in plat.members}
    assert names == {f"leg{k}_{part}" for k in range(6) for part in ("cylinder", "rod")}
    assert plat.end_effector_bodies == ("platform",)


def test_stewart_plate_compliance_matches_the_leg_flexibilities():
    p = StewartParameters(gravity=0.0)
    plat = StewartPlatform(p)
    pose = p.neutral_pose + POSE_OFFSET
    # Six load cases at once: sample k carries the unit wrench e_k at the plate
    # frame (world axes, moment about its origin), the platform at rest.
    poses = np.tile(pose, (6, 1))
    unit = np.eye(6)
    res = plat.inverse_dynamics(
        poses, load=Load(unit[:, :3], unit[:, 3:]), reaction_split="compliant"
    )
    C_ours = res.end_effector_deflection.T  # column k: the deflection under e_k
    J, L = leg_rate_jacobian(p, pose)
    member = plat.members[0]
    EA = member.youngs_modulus * member.area
    Jinv = np.linalg.inv(J)
    C_closed = Jinv @ np.diag(L / EA) @ Jinv.T
    # Both are exact to rounding: the bars' integrals are exact quadratures
    # and the legs' internal force is constant. 1e-9 of the largest entry
    # leaves room for the 6x6 inverses (condition ~1e2).
    scale = np.abs(C_closed).max()
    np.testing.assert_allclose(C_ours, C_closed, rtol=0, atol=1e-9 * scale)
    # Symmetric positive definite, as a compliance must be (Maxwell-Betti).
    np.testing.assert_allclose(C_ours, C_ours.T, rtol=0, atol=1e-9 * scale)
    assert np.all(np.linalg.eigvalsh(0.5 * (C_ours + C_ours.T)) > 0)


def test_stewart_legs_carry_only_axial_force_at_rest_without_gravity():
    p = StewartParameters(gravity=0.0)
    plat = StewartPlatform(p)
    pose = p.neutral_pose + POSE_OFFSET
    w = np.array([120.0, -80.0, -2000.0, 30.0, 45.0, -15.0])
    res = plat.inverse_dynamics(
        pose, load=Load(w[:3], w[3:]), reaction_split="compliant"
    )
    J, L = leg_rate_jacobian(p, pose)
    f = np.linalg.solve(J.T, w)  # leg forces, tension positive: J^T f = w
    for k in range(6):
        for part in ("cylinder", "rod"):
            m = res.members[f"leg{k}_{part}"]
            diagram = m.internal_forces[0]
            # Axial force constant and equal to the closed-form leg force; the
            # shears, bending moments and torque vanish (two-force member).
            np.testing.assert_allclose(diagram[:, 0], f[k], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(diagram[:, 1:], 0.0, atol=1e-7 * abs(f).max())
    # Leg elongations add to L / (EA) f over the cylinder and the rod.
    member = plat.members[0]
    EA = member.youngs_modulus * member.area
    dL = np.array(
        [
            res.members[f"leg{k}_cylinder"].end_deformation[0, 0]
            + res.members[f"leg{k}_rod"].end_deformation[0, 0]
            for k in range(6)
        ]
    )
    np.testing.assert_allclose(dL, L * f / EA, rtol=1e-9)


@pytest.mark.parametrize("bad", ["missing_joint", "end_without_child"])
def test_a_malformed_member_is_refused_with_its_name(bad):
    import json

    from ski_pin import ClosureFileError, Mechanism
    from ski_pin.machines.catalog import default_urdf_dir

    sidecar = json.loads((default_urdf_dir() / "stewart.closures.json").read_text())
    entry = sidecar["members"][1]
    if bad == "missing_joint":
        entry["joint"] = "no_such_joint"
        match = "leg0_rod.*no_such_joint"
    else:
        entry["known_end"] = "end"
        entry["known_joint"] = "leg1_u_x"
        match = "leg0_rod.*must be a child joint"
    with pytest.raises(ClosureFileError, match=match):
        Mechanism.from_urdf(default_urdf_dir() / "stewart.urdf", sidecar)
