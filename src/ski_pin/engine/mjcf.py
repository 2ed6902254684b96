"""Closed chains described in MJCF, read through MuJoCo's own compiler.

MuJoCo compiles the file (defaults, ``fromto``, ``axisangle`` ... resolved)
and its ``MjModel`` gives every body of every tree, with its joints,
inertia and geoms, the ``connect`` and ``weld`` equalities and the
actuators. From it this module writes the spanning tree as URDF text and
ski_pin's closure sidecar, so the mechanism is built the same way as one
described in URDF.

Why not Pinocchio's own reader: ``pin.buildModelAndConstraintsFromMJCF``
(pin 4.1) keeps only the first tree of a file whose worldbody holds several
(a four-bar written with the crank and the rocker as two top-level bodies
lost its rocker, and the ``connect`` naming it then fails with "Model does
not have any body named rocker"). The test suite keeps that measurement.

Mapping:

- a body becomes a link; its joints become URDF joints from its parent's
  link: ``hinge`` revolute, ``slide`` prismatic, ``ball`` three revolutes
  about the body's x, y and z axes (``NAME_x``, ``NAME_y``, ``NAME``: URDF
  has no ball joint; gimbal lock where the middle one turns by +-90
  degrees), ``free`` a floating joint; no joint, a fixed one. Several hinges
  and slides on a body chain through massless links. A joint's coordinate
  is MuJoCo's ``qpos - qpos0`` (the file's pose is the URDF's zero).
- a ``connect`` becomes a ``point_3d`` closure between its two anchors
  (body1's ``anchor`` and where MuJoCo put it in body2 at qpos0, or the two
  sites), a ``weld`` a ``weld_6d`` between its ``relpose`` in body1 and its
  ``anchor`` in body2 (or the two sites). Where the file's pose does not
  satisfy them, assemble the mechanism before use (:meth:`assemble`);
- each ``<actuator>`` on a joint makes that joint actuated, by the
  actuator's name;
- geoms become visuals (boxes, cylinders and capsules as cylinders,
  spheres).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ski_pin.engine.description import SIDECAR_FORMAT
from ski_pin.exceptions import ClosureFileError

__all__ = ["mjcf_description"]

_HINGE, _SLIDE, _BALL, _FREE = 3, 2, 1, 0


def mjcf_description(path: str | Path) -> tuple[str, dict[str, Any], float]:
    """URDF text, closure sidecar and gravity [m/s^2] of an MJCF file."""
    import mujoco

    path = Path(path)
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except (ValueError, OSError) as exc:
        raise ClosureFileError(f"{path}: MuJoCo cannot compile it: {exc}") from exc
    g = np.asarray(m.opt.gravity, dtype=float)
    if abs(g[0]) > 1e-12 or abs(g[1]) > 1e-12 or g[2] > 0:
        raise ClosureFileError(
            f"{path}: gravity {g.tolist()} is not along -z; ski_pin's mechanisms "
            "take gravity along -z"
        )
    writer = _UrdfWriter(m, path)
    for b in range(1, m.nbody):
        writer.body(b)
    actuated: list[str] = []
    actuator_names: list[str] = []
    for k in range(m.nu):
        if m.actuator_trntype[k] != mujoco.mjtTrn.mjTRN_JOINT:
            raise ClosureFileError(
                f"{path}: actuator {_name(m, 'actuator', k)!r} does not act on a "
                "joint; ski_pin's actuators are joints"
            )
        j = int(m.actuator_trnid[k, 0])
        if m.jnt_type[j] not in (_HINGE, _SLIDE):
            raise ClosureFileError(
                f"{path}: actuator {_name(m, 'actuator', k)!r} drives a ball or "
                "free joint; an actuator drives a hinge or a slide"
            )
        actuated.append(_name(m, "joint", j))
        actuator_names.append(_name(m, "actuator", k) or actuated[-1])
    sidecar = {
        "format": SIDECAR_FORMAT,
        "closures": [writer.equality(k) for k in range(m.neq)],
        "actuated_joints": actuated,
        "actuator_names": actuator_names,
    }
    text = (
        f'<?xml version="1.0"?>\n<robot name="{path.stem}">\n  '
        + "\n  ".join(writer.lines)
        + "\n</robot>\n"
    )
    return text, sidecar, float(-g[2])


def _name(m, kind: str, i: int) -> str:
    import mujoco

    obj = getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}")
    return mujoco.mj_id2name(m, obj, i) or ""


def _xyz(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def _origin(M: pin.SE3) -> str:
    rpy = pin.rpy.matrixToRpy(M.rotation)
    return f'<origin xyz="{_xyz(M.translation)}" rpy="{_xyz(rpy)}"/>'


def _se3(pos, quat) -> pin.SE3:
    w, x, y, z = (float(c) for c in quat)
    return pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.asarray(pos, dtype=float))


class _UrdfWriter:
    """Writes the links and joints of an MjModel's bodies, one at a time."""

    def __init__(self, m, path: Path) -> None:
        self.m, self.path = m, path
        self.lines: list[str] = ['<link name="world"/>']
        #: Each body's link frame in its body frame (a joint's anchor).
        self.link_in_body: dict[int, pin.SE3] = {0: pin.SE3.Identity()}
        self.names: dict[int, str] = {0: "world"}

    def body(self, b: int) -> None:
        m = self.m
        name = _name(m, "body", b) or f"body_{b}"
        self.names[b] = name
        parent = int(m.body_parentid[b])
        # The body's frame in its parent's link frame, at qpos0.
        X = self.link_in_body[parent].actInv(_se3(m.body_pos[b], m.body_quat[b]))
        joints = list(range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]))
        anchor = np.zeros(3) if not joints else np.asarray(m.jnt_pos[joints[0]], float)
        for j in joints[1:]:
            if np.abs(np.asarray(m.jnt_pos[j]) - anchor).max() > 1e-12:
                raise ClosureFileError(
                    f"{self.path}: body {name!r} has joints at different points; "
                    "ski_pin reads several joints on one body only at one point"
                )
        offset = pin.SE3(np.eye(3), anchor)
        self.link_in_body[b] = offset
        X = X * offset
        child = self.names[parent]
        if not joints:
            self.lines.append(self._joint(f"{name}_fixed", "fixed", child, name, X))
        chain = [(j, axis) for j in joints for axis in self._axes(j)]
        for k, (j, axis) in enumerate(chain):
            last = k == len(chain) - 1
            jname = _name(self.m, "joint", j) or f"joint_{j}"
            kind = {_HINGE: "revolute", _SLIDE: "prismatic", _BALL: "revolute"}.get(
                int(m.jnt_type[j]), "floating"
            )
            if m.jnt_type[j] == _BALL:
                jname = {0: f"{jname}_x", 1: f"{jname}_y", 2: jname}[
                    int(np.argmax(axis))
                ]
            target = name if last else f"{jname}_link"
            if not last:
                self.lines.append(f'<link name="{target}"/>')
            self.lines.append(
                self._joint(jname, kind, child, target, X, axis, self._range(j))
            )
            X, child = pin.SE3.Identity(), target
        self.lines.append(self._link(b, name, offset))

    def _axes(self, j: int) -> list[np.ndarray]:
        t = int(self.m.jnt_type[j])
        if t == _BALL:
            return [np.eye(3)[k] for k in range(3)]
        if t == _FREE:
            return [np.zeros(3)]
        return [np.asarray(self.m.jnt_axis[j], dtype=float)]

    def _range(self, j: int) -> tuple[float, float] | None:
        if self.m.jnt_type[j] not in (_HINGE, _SLIDE) or not self.m.jnt_limited[j]:
            return None
        lo, hi = (float(x) for x in self.m.jnt_range[j])
        q0 = float(self.m.qpos0[self.m.jnt_qposadr[j]])
        return lo - q0, hi - q0

    @staticmethod
    def _joint(name, kind, parent, child, X, axis=None, limits=None) -> str:
        extra = (
            "" if axis is None or kind == "floating" else f'<axis xyz="{_xyz(axis)}"/>'
        )
        if kind in ("revolute", "prismatic"):
            lo, hi = limits if limits is not None else (-2 * np.pi, 2 * np.pi)
            extra += f'<limit lower="{lo!r}" upper="{hi!r}" effort="0" velocity="0"/>'
        return (
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{_origin(X)}{extra}</joint>'
        )

    def _link(self, b: int, name: str, offset: pin.SE3) -> str:
        m = self.m
        parts = [f'<link name="{name}">']
        if m.body_mass[b] > 0:
            I_frame = offset.actInv(_se3(m.body_ipos[b], m.body_iquat[b]))
            ixx, iyy, izz = (float(x) for x in m.body_inertia[b])
            parts.append(
                f'<inertial>{_origin(I_frame)}<mass value="{float(m.body_mass[b])!r}"/>'
                f'<inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" '
                f'izz="{izz!r}"/></inertial>'
            )
        for gid in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
            parts.append(self._visual(gid, offset))
        parts.append("</link>")
        return "".join(parts)

    def _visual(self, gid: int, offset: pin.SE3) -> str:
        import mujoco

        m, G = self.m, mujoco.mjtGeom
        t, size = int(m.geom_type[gid]), m.geom_size[gid]
        if t == G.mjGEOM_BOX:
            shape = f'<box size="{_xyz(2 * size)}"/>'
        elif t in (G.mjGEOM_CYLINDER, G.mjGEOM_CAPSULE):
            r0, half = float(size[0]), float(size[1])
            shape = f'<cylinder radius="{r0!r}" length="{2 * half!r}"/>'
        elif t == G.mjGEOM_SPHERE:
            shape = f'<sphere radius="{float(size[0])!r}"/>'
        else:
            return ""
        X = offset.actInv(_se3(m.geom_pos[gid], m.geom_quat[gid]))
        r, gr, b, a = (float(c) for c in m.geom_rgba[gid])
        return (
            f"<visual>{_origin(X)}<geometry>{shape}</geometry>"
            f'<material name="geom_{gid}"><color rgba="{r} {gr} {b} {a}"/></material>'
            "</visual>"
        )

    def equality(self, k: int) -> dict[str, Any]:
        import mujoco

        m = self.m
        name = _name(m, "equality", k) or f"equality_{k}"
        kind = int(m.eq_type[k])
        if kind not in (mujoco.mjtEq.mjEQ_CONNECT, mujoco.mjtEq.mjEQ_WELD):
            raise ClosureFileError(
                f"{self.path}: equality {name!r} is not a connect or a weld; ski_pin "
                "reads only those as closures"
            )
        sites = m.eq_objtype[k] == mujoco.mjtObj.mjOBJ_SITE
        ids = (int(m.eq_obj1id[k]), int(m.eq_obj2id[k]))
        data = np.asarray(m.eq_data[k], dtype=float)
        if sites:  # the two sites coincide (their origins, for a connect)
            bodies = tuple(int(m.site_bodyid[i]) for i in ids)
            local = [_se3(m.site_pos[i], m.site_quat[i]) for i in ids]
        elif kind == mujoco.mjtEq.mjEQ_CONNECT:
            # The anchor in body1, and where it sat in body2 at qpos0.
            bodies = ids
            local = [pin.SE3(np.eye(3), data[0:3]), pin.SE3(np.eye(3), data[3:6])]
        else:
            # The anchor in body2 coincides with the relative pose in body1.
            bodies = ids
            local = [_se3(data[3:6], data[6:10]), pin.SE3(np.eye(3), data[0:3])]
        frames = []
        for side, (b, x) in enumerate(zip(bodies, local)):
            frame = f"{name}_{'parent' if side == 0 else 'child'}"
            X = self.link_in_body[b].actInv(x)
            self.lines.append(f'<link name="{frame}"/>')
            self.lines.append(
                self._joint(f"{frame}_mount", "fixed", self.names[b], frame, X)
            )
            frames.append(frame)
        return {
            "name": name,
            "type": "point_3d" if kind == mujoco.mjtEq.mjEQ_CONNECT else "weld_6d",
            "parent_frame": frames[0],
            "child_frame": frames[1],
        }
