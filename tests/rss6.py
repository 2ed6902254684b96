"""A 6-RSS rotary motion platform, written as a URDF and a closure sidecar.

Six cranks turn about horizontal axes tangent to the base circle (the
actuators). Each crank's tip carries a rod by a spherical joint (three
revolutes in series, the last about the rod's own axis: the rod's spin),
and the rod's upper end meets the platform at a point closure (the upper
sphere). The platform hangs on a floating joint. So ``nv = 6 + 18 + 6 = 30``,
18 closure rows, ``dof 12`` of which 6 are idle (each rod's spin).

Besides the description this module holds the machine's geometry in closed
form for the independent route of the tests: crank angles from a platform
pose by the rod-length equation, and the bodies' motion from the endpoints.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

BASE_RADIUS = 0.5  # m, crank pivots
CRANK = 0.2  # m, crank arm
PLATFORM_RADIUS = 0.3  # m, upper spheres
HEIGHT = 0.6  # m, platform frame at the neutral pose
BASE_ANGLES = np.radians([a + s for a in (0, 120, 240) for s in (-20, 20)])
PLATFORM_ANGLES = np.radians([a + s for a in (0, 120, 240) for s in (-40, 40)])

CRANK_MASS, ROD_MASS, ROD_RADIUS = 1.5, 0.6, 0.015
PLATFORM_MASS = 12.0
PLATFORM_COM = np.array([0.0, 0.0, 0.05])
PLATFORM_INERTIA = np.diag([0.45, 0.5, 0.8])  # about its CoM, platform axes


def pivots() -> np.ndarray:
    """Crank pivots ``B_i`` (6, 3) in the world."""
    c, s = np.cos(BASE_ANGLES), np.sin(BASE_ANGLES)
    return BASE_RADIUS * np.stack([c, s, 0 * c], axis=1)


def radial() -> np.ndarray:
    c, s = np.cos(BASE_ANGLES), np.sin(BASE_ANGLES)
    return np.stack([c, s, 0 * c], axis=1)


def tangent() -> np.ndarray:
    c, s = np.cos(BASE_ANGLES), np.sin(BASE_ANGLES)
    return np.stack([-s, c, 0 * c], axis=1)


def upper_points() -> np.ndarray:
    """Upper spheres ``P_i`` (6, 3) in platform axes."""
    c, s = np.cos(PLATFORM_ANGLES), np.sin(PLATFORM_ANGLES)
    return PLATFORM_RADIUS * np.stack([c, s, 0 * c], axis=1)


def crank_tip(i: int, theta: float) -> np.ndarray:
    """The crank tip ``C_i`` at angle ``theta`` (about the tangent, y of its frame)."""
    z = np.array([0.0, 0.0, 1.0])
    return pivots()[i] + CRANK * (np.cos(theta) * radial()[i] - np.sin(theta) * z)


def rod_lengths() -> np.ndarray:
    """Rod lengths: the cranks level (theta 0) at the neutral pose."""
    top = upper_points() + np.array([0.0, 0.0, HEIGHT])
    return np.array([np.linalg.norm(top[i] - crank_tip(i, 0.0)) for i in range(6)])


def _rpy_of_z(z_axis: np.ndarray) -> np.ndarray:
    """URDF rpy of a rotation whose z axis is ``z_axis`` (x kept horizontal)."""
    z = z_axis / np.linalg.norm(z_axis)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z], axis=1)
    return pin.rpy.matrixToRpy(R)


def _inertial(mass, com, inertia) -> str:
    ixx, iyy, izz = np.diag(inertia)
    return (
        f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}"/>'
        f'<mass value="{mass}"/><inertia ixx="{ixx}" ixy="0" ixz="0" '
        f'iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>'
    )


def _joint(name, kind, parent, child, xyz, rpy=(0, 0, 0), axis=None) -> str:
    axis_tag = "" if axis is None else f'<axis xyz="{axis}"/>'
    limit = (
        '<limit lower="-3.1" upper="3.1" effort="500" velocity="20"/>'
        if kind == "revolute"
        else ""
    )
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" '
        f'rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>{axis_tag}{limit}</joint>'
    )


def urdf() -> str:
    """The URDF text of the spanning tree."""
    L = rod_lengths()
    top = upper_points() + np.array([0.0, 0.0, HEIGHT])
    links = ['<link name="world"/>']
    joints = []
    crank_inertia = CRANK_MASS * np.diag([0.02**2, CRANK**2 / 12, CRANK**2 / 12])
    for i in range(6):
        k = i + 1
        phi = BASE_ANGLES[i]
        links.append(
            f'<link name="crank_{k}">'
            + _inertial(CRANK_MASS, [CRANK / 2, 0, 0], crank_inertia)
            + "</link>"
        )
        joints.append(
            _joint(f"crank_{k}_joint", "revolute", "world", f"crank_{k}",
                   pivots()[i], (0, 0, phi), "0 1 0")
        )  # fmt: skip
        # The rod's nominal axis in the crank frame (x radial, y tangent, z up).
        e_world = top[i] - crank_tip(i, 0.0)
        Rc = np.stack([radial()[i], tangent()[i], [0, 0, 1]], axis=1)
        rpy = _rpy_of_z(Rc.T @ e_world)
        links += [f'<link name="rod_{k}_a"/>', f'<link name="rod_{k}_b"/>']
        joints.append(
            _joint(f"rod_{k}_x", "revolute", f"crank_{k}", f"rod_{k}_a",
                   (CRANK, 0, 0), rpy, "1 0 0")
        )  # fmt: skip
        joints.append(
            _joint(f"rod_{k}_y", "revolute", f"rod_{k}_a", f"rod_{k}_b",
                   (0, 0, 0), axis="0 1 0")
        )  # fmt: skip
        joints.append(
            _joint(f"rod_{k}_spin", "revolute", f"rod_{k}_b", f"rod_{k}",
                   (0, 0, 0), axis="0 0 1")
        )  # fmt: skip
        i_perp = ROD_MASS * L[i] ** 2 / 12
        i_axis = ROD_MASS * ROD_RADIUS**2 / 2
        links.append(
            f'<link name="rod_{k}">'
            + _inertial(ROD_MASS, [0, 0, L[i] / 2], np.diag([i_perp, i_perp, i_axis]))
            + "</link>"
        )
        links.append(f'<link name="rod_{k}_top"/>')
        joints.append(
            _joint(f"rod_{k}_top_mount", "fixed", f"rod_{k}", f"rod_{k}_top",
                   (0, 0, L[i]))
        )  # fmt: skip
        links.append(f'<link name="platform_sphere_{k}"/>')
        joints.append(
            _joint(f"platform_sphere_{k}_mount", "fixed", "platform",
                   f"platform_sphere_{k}", upper_points()[i])
        )  # fmt: skip
    links.append(
        '<link name="platform">'
        + _inertial(PLATFORM_MASS, PLATFORM_COM, PLATFORM_INERTIA)
        + "</link>"
    )
    joints.append(
        _joint("platform_float", "floating", "world", "platform", (0, 0, HEIGHT))
    )
    body = "\n  ".join(links + joints)
    return f'<?xml version="1.0"?>\n<robot name="rss6">\n  {body}\n</robot>\n'


def sidecar() -> dict:
    """The closure sidecar: six point closures, the cranks actuated."""
    return {
        "format": "ski_pin-closures/1",
        "closures": [
            {
                "name": f"upper_sphere_{k}",
                "type": "point_3d",
                "parent_frame": f"platform_sphere_{k}",
                "child_frame": f"rod_{k}_top",
            }
            for k in range(1, 7)
        ],
        "actuated_joints": [f"crank_{k}_joint" for k in range(1, 7)],
        "end_effector_frames": ["platform"],
    }


# ------------------------------------------------------ the independent route
def crank_angles(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Crank angles (6,) of a platform placement, by the rod-length equation.

    ``|C_i(theta) - P_i|^2 = L_i^2`` is ``A cos(theta) + B sin(theta) = K``
    with ``d = B_i - P_i``, ``A = d . r_i``, ``B = -d . z``,
    ``K = (L^2 - |d|^2 - a^2) / (2 a)``; the branch nearest theta = 0.
    """
    L = rod_lengths()
    P = position + upper_points() @ rotation.T
    d = pivots() - P
    A = np.einsum("ij,ij->i", d, radial())
    B = -d[:, 2]
    K = (L**2 - np.einsum("ij,ij->i", d, d) - CRANK**2) / (2 * CRANK)
    base = np.arctan2(B, A)
    half = np.arccos(K / np.hypot(A, B))
    cands = np.stack([base + half, base - half])
    cands = (cands + np.pi) % (2 * np.pi) - np.pi
    return cands[np.argmin(np.abs(cands), axis=0), np.arange(6)]


def rotation_of(angles: np.ndarray) -> np.ndarray:
    """R = Rx Ry Rz of the pose's angles (ski_pin's pose convention)."""
    return Rotation.from_euler("XYZ", angles).as_matrix()


def bodies(pose: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every body's CoM and rotation at a platform pose ``[x, y, z, angles]``.

    The rods' rotations are not unique (their spin is idle): each is given as
    the rod's axis ``e`` in a 3x1 array instead.
    """
    R = rotation_of(pose[3:])
    p = pose[:3]
    theta = crank_angles(p, R)
    out = {"platform": (p + R @ PLATFORM_COM, R)}
    z = np.array([0.0, 0.0, 1.0])
    P = p + upper_points() @ R.T
    for i in range(6):
        t = theta[i]
        rc = np.cos(t) * radial()[i] - np.sin(t) * z  # crank arm direction
        Rc = np.stack([rc, tangent()[i], np.cross(rc, tangent()[i])], axis=1)
        out[f"crank_{i + 1}"] = (pivots()[i] + 0.5 * CRANK * rc, Rc)
        C = crank_tip(i, t)
        e = (P[i] - C) / np.linalg.norm(P[i] - C)
        out[f"rod_{i + 1}"] = (C + 0.5 * rod_lengths()[i] * e, e[:, None])
    return out


_D1 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / 12.0  # five-point weights, offsets -2..2
_D2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / 12.0


def _stencil(f, h):
    """``f`` at the five offsets ``-2h .. 2h``."""
    return [f(j * h) for j in (-2, -1, 0, 1, 2)]


def _diff(values, weights, scale):
    return sum(w * v for w, v in zip(weights, values)) / scale


def _vee(S: np.ndarray) -> np.ndarray:
    K = 0.5 * (S - S.T)
    return np.array([K[2, 1], K[0, 2], K[1, 0]])


def _inertias() -> dict[str, tuple[float, np.ndarray]]:
    """Mass and CoM inertia (body axes; the rods' as (perp, axis)) by body."""
    out = {"platform": (PLATFORM_MASS, PLATFORM_INERTIA)}
    L = rod_lengths()
    for k in range(1, 7):
        out[f"crank_{k}"] = (
            CRANK_MASS,
            CRANK_MASS * np.diag([0.02**2, CRANK**2 / 12, CRANK**2 / 12]),
        )
        i_perp = ROD_MASS * L[k - 1] ** 2 / 12
        out[f"rod_{k}"] = (ROD_MASS, np.array([i_perp, ROD_MASS * ROD_RADIUS**2 / 2]))
    return out


def virtual_work_torques(pose_of_time, t: float, gravity: float = 9.81, h=1e-3):
    """Crank torques [N m] at time ``t`` by d'Alembert's virtual work.

    Independent of the engine: the bodies' motion comes from the closed-form
    geometry (:func:`bodies`), differentiated by five-point differences in
    time (the motion) and in the pose coordinates (six virtual motions); the
    rods do not spin about their axes (their least-energy motion, and an
    axisymmetric rod's free one). ``sum_b (m (a_c - g) . dc + (I alpha +
    w x I w) . dw) = u . dtheta`` for each virtual motion gives ``u``.
    """
    g = np.array([0.0, 0.0, -gravity])
    inert = _inertias()
    frames = _stencil(lambda s: bodies(pose_of_time(t + s)), h)
    here = frames[2]
    demands = {}
    for name, (m, body_inertia) in inert.items():
        acc = _diff([f[name][0] for f in frames], _D2, h * h)
        R = here[name][1]
        if name.startswith("rod"):
            e = R[:, 0]
            axes = [f[name][1][:, 0] for f in frames]
            w = np.cross(e, _diff(axes, _D1, h))
            alpha = np.cross(e, _diff(axes, _D2, h * h))
            perp, axis = body_inertia
            I = perp * (np.eye(3) - np.outer(e, e)) + axis * np.outer(e, e)
        else:
            rots = [f[name][1] for f in frames]
            w = _vee(_diff(rots, _D1, h) @ R.T)
            alpha = _vee(_diff(rots, _D2, h * h) @ R.T)
            I = R @ body_inertia @ R.T
        demands[name] = (m * (acc - g), I @ alpha + np.cross(w, I @ w))
    pose = pose_of_time(t)
    W, Theta = np.zeros(6), np.zeros((6, 6))
    for k in range(6):
        step = np.zeros(6)
        step[k] = 1.0
        moved = _stencil(lambda s: pose + s * step, h)
        virtual = [bodies(p) for p in moved]
        for name, (F, M) in demands.items():
            dc = _diff([f[name][0] for f in virtual], _D1, h)
            if name.startswith("rod"):
                e = here[name][1][:, 0]
                dw = np.cross(e, _diff([f[name][1][:, 0] for f in virtual], _D1, h))
            else:
                dR = _diff([f[name][1] for f in virtual], _D1, h)
                dw = _vee(dR @ here[name][1].T)
            W[k] += F @ dc + M @ dw
        thetas = [crank_angles(p[:3], rotation_of(p[3:])) for p in moved]
        Theta[k] = _diff(thetas, _D1, h)
    return np.linalg.solve(Theta, W)
