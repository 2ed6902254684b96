"""Mechanism descriptions: link, joint, closure and member specs -> URDF + sidecar.

URDF describes trees only, so a closed-chain machine is a URDF of its spanning
tree plus a JSON sidecar next to it (``<name>.closures.json``, format in
``docs/formats.md``). The sidecar lists the loop closures, the actuated joints,
the end-effector frames and bodies, and the elastic members; a URDF + sidecar
pair is a complete description of a closed-chain machine.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np
import yourdfpy
from lxml import etree
from numpy.typing import NDArray

from ski_pin.exceptions import ClosureFileError

__all__ = [
    "check_members",
    "check_sidecar",
    "CLOSURE_KINDS",
    "ClosureSpec",
    "JointSpec",
    "LinkSpec",
    "MemberSpec",
    "SIDECAR_FORMAT",
    "TreeSpec",
    "VisualSpec",
    "mirror_spec",
    "sidecar_text",
    "solid_inertia",
    "to_urdf",
    "urdf_text",
]

SIDECAR_FORMAT = "ski_pin-closures/1"
# Drive ratings are not part of a description; URDF requires a value.
_EFFORT = 1.0e5  # [N or N m]
_VELOCITY = 10.0  # [m/s or rad/s]

_COLORS = {
    "rail": (0.35, 0.35, 0.38, 1.0),
    "frame": (0.55, 0.57, 0.60, 1.0),
    "drive": (0.15, 0.35, 0.75, 1.0),
    "rod": (0.80, 0.80, 0.82, 1.0),
    "joint": (0.90, 0.55, 0.10, 1.0),
    "plate": (0.85, 0.15, 0.15, 1.0),
}


def solid_inertia(
    shape: str, mass: float, dimensions: tuple[float, ...]
) -> NDArray[np.float64]:
    """Inertia ``(3, 3)`` [kg m^2] of a homogeneous solid about its CoM.

    ``shape`` is ``"box"`` (x, y, z sides [m]), ``"tube"`` (outer diameter,
    inner diameter, length along z [m]) or ``"cylinder"`` (radius, length
    along z [m]); the solid's axes are the body's.
    """
    m, d = mass, dimensions
    if shape == "box":
        a, b, c = d
        diag = m / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    else:
        if shape == "tube":
            r2 = (d[0] / 2.0) ** 2 + (d[1] / 2.0) ** 2  # ro^2 + ri^2
            length = d[2]
        else:
            r2 = d[0] ** 2
            length = d[1]
        axial = m * r2 / 2.0
        transverse = m * (3.0 * r2 + length**2) / 12.0
        diag = np.array([transverse, transverse, axial])
    return np.diag(diag)


@dataclass(frozen=True)
class VisualSpec:
    """A box (3 sides) or cylinder (radius, length along z) at ``xyz`` [m]."""

    kind: str
    dims: tuple[float, ...]
    xyz: tuple[float, float, float]
    color: str


@dataclass(frozen=True)
class LinkSpec:
    """A link: mass [kg], CoM [m], inertia about the CoM [kg m^2], visuals."""

    name: str
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, ...] = (0.0,) * 9
    visuals: tuple[VisualSpec, ...] = ()


@dataclass(frozen=True)
class JointSpec:
    """A joint placed at ``xyz`` in its parent's frame, no rotation at q = 0."""

    name: str
    kind: str  # "prismatic", "revolute" or "fixed"
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float = 0.0
    upper: float = 0.0


CLOSURE_KINDS: tuple[str, ...] = ("weld_6d", "point_3d")


@dataclass(frozen=True)
class ClosureSpec:
    """A loop closure between two frames of the tree.

    A ``"weld_6d"`` makes ``child_frame`` coincide with ``parent_frame``; a
    ``"point_3d"`` (a spherical joint) makes only their origins coincide.
    """

    name: str
    parent_frame: str
    child_frame: str
    kind: str = "weld_6d"


@dataclass(frozen=True)
class MemberSpec:
    """An elastic member: a straight bar along the z axis of a joint frame.

    Attributes
    ----------
    name
        Public name of the member.
    joint
        The joint whose child body is the member; the bar lies along that
        joint frame's z axis.
    z_start, z_end
        Extent along z [m], ``z_start < z_end``. With ``free_length_joint`` the
        end away from the known end moves (see below).
    area, second_moment, polar_moment
        Section A [m^2], I about either transverse axis [m^4], J [m^4].
    youngs_modulus, shear_modulus
        E and G [Pa].
    yield_strength
        [Pa], or ``None`` if unknown.
    mass, mass_start, mass_end
        The member's own mass [kg], spread uniformly over
        ``[mass_start, mass_end]`` along z [m] (part of the body's mass).
    known_end
        ``"start"``: the member is loaded at ``z_start`` by the reaction of
        ``known_joint`` (default: ``joint`` itself, the parent's wrench on the
        body); ``"end"``: at ``z_end`` by minus the reaction of ``known_joint``,
        a child joint of the member's body.
    known_joint
        See ``known_end``; its origin must lie on the bar's axis.
    free_length_joint, free_length_offset
        A prismatic joint whose coordinate minus the offset [m] is the
        member's length, measured from the known end (a piston rod's free
        length, for example); ``None`` for a fixed length.
    outer_diameter, inner_diameter
        [m] for a circular section (tube, or solid with 0), else ``None``.
    """

    name: str
    joint: str
    z_start: float
    z_end: float
    area: float
    second_moment: float
    polar_moment: float
    youngs_modulus: float
    shear_modulus: float
    yield_strength: float | None = None
    mass: float = 0.0
    mass_start: float = 0.0
    mass_end: float = 0.0
    known_end: str = "start"
    known_joint: str | None = None
    free_length_joint: str | None = None
    free_length_offset: float = 0.0
    outer_diameter: float | None = None
    inner_diameter: float | None = None

    @classmethod
    def tube(
        cls,
        name: str,
        joint: str,
        outer_diameter: float,
        inner_diameter: float,
        youngs_modulus: float,
        shear_modulus: float,
        **rest: Any,
    ) -> MemberSpec:
        """A circular tube (``inner_diameter = 0``: a solid bar) [m, Pa]."""
        do, di = outer_diameter, inner_diameter
        second = math.pi / 64.0 * (do**4 - di**4)
        return cls(
            name,
            joint,
            area=math.pi / 4.0 * (do**2 - di**2),
            second_moment=second,
            polar_moment=2.0 * second,
            youngs_modulus=youngs_modulus,
            shear_modulus=shear_modulus,
            outer_diameter=do,
            inner_diameter=di,
            **rest,
        )

    @property
    def loaded_by(self) -> str:
        """The joint whose reaction is known at the known end."""
        return self.known_joint or self.joint

    def to_json(self) -> dict[str, Any]:
        """The member's entry in the sidecar (units in the key names)."""
        if self.outer_diameter is not None:
            section = {
                "outer_diameter_m": self.outer_diameter,
                "inner_diameter_m": self.inner_diameter or 0.0,
            }
        else:
            section = {
                "area_m2": self.area,
                "second_moment_m4": self.second_moment,
                "polar_moment_m4": self.polar_moment,
            }
        doc: dict[str, Any] = {
            "name": self.name,
            "joint": self.joint,
            "extent_m": [self.z_start, self.z_end],
            "section": section,
            "material": {
                "youngs_modulus_Pa": self.youngs_modulus,
                "shear_modulus_Pa": self.shear_modulus,
                "yield_strength_Pa": self.yield_strength,
            },
            "mass_kg": self.mass,
            "mass_extent_m": [self.mass_start, self.mass_end],
            "known_end": self.known_end,
        }
        if self.known_joint is not None:
            doc["known_joint"] = self.known_joint
        if self.free_length_joint is not None:
            doc["free_length"] = {
                "joint": self.free_length_joint,
                "offset_m": self.free_length_offset,
            }
        return doc

    @classmethod
    def from_json(cls, doc: Mapping[str, Any], where: str) -> MemberSpec:
        """Parse a sidecar entry; errors name the member and the key."""
        name = str(doc.get("name", "?"))

        def bad(key: str, rule: str) -> ClosureFileError:
            return ClosureFileError(f"{where}: member {name!r}, {key}: {rule}")

        def number(table: Mapping[str, Any], key: str, optional=False):
            value = table.get(key)
            if value is None and optional:
                return None
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise bad(key, f"needs a finite number, got {value!r}")
            return float(value)

        def pair(key: str) -> tuple[float, float]:
            value = doc.get(key)
            if not (isinstance(value, list) and len(value) == 2):
                raise bad(key, f"needs [start, end] in metres, got {value!r}")
            a, b = (number({"v": v}, "v") for v in value)
            return a, b

        for key in ("name", "joint", "extent_m", "section", "material"):
            if key not in doc:
                raise bad(key, "missing")
        z0, z1 = pair("extent_m")
        if not z0 < z1:
            raise bad("extent_m", f"needs start < end, got [{z0}, {z1}]")
        sec, mat = doc["section"], doc["material"]
        E = number(mat, "youngs_modulus_Pa")
        G = number(mat, "shear_modulus_Pa")
        rest: dict[str, Any] = dict(
            z_start=z0,
            z_end=z1,
            yield_strength=number(mat, "yield_strength_Pa", optional=True),
            mass=number(doc, "mass_kg") if "mass_kg" in doc else 0.0,
            known_end=str(doc.get("known_end", "start")),
            known_joint=doc.get("known_joint"),
        )
        if "mass_extent_m" in doc:
            rest["mass_start"], rest["mass_end"] = pair("mass_extent_m")
        free = doc.get("free_length")
        if free is not None:
            rest["free_length_joint"] = str(free.get("joint"))
            rest["free_length_offset"] = number(free, "offset_m")
        if rest["known_end"] not in ("start", "end"):
            raise bad(
                "known_end", f"must be 'start' or 'end', got {rest['known_end']!r}"
            )
        if "outer_diameter_m" in sec:
            do = number(sec, "outer_diameter_m")
            di = number(sec, "inner_diameter_m")
            if not 0.0 <= di < do:
                raise bad(
                    "section", f"needs 0 <= inner < outer diameter, got {di}, {do}"
                )
            out = cls.tube(name, str(doc["joint"]), do, di, E, G, **rest)
        else:
            out = cls(
                name,
                str(doc["joint"]),
                area=number(sec, "area_m2"),
                second_moment=number(sec, "second_moment_m4"),
                polar_moment=number(sec, "polar_moment_m4"),
                youngs_modulus=E,
                shear_modulus=G,
                **rest,
            )
        for key in (
            "area",
            "second_moment",
            "polar_moment",
            "youngs_modulus",
            "shear_modulus",
        ):
            if not getattr(out, key) > 0.0:
                raise bad(key, f"must be > 0, got {getattr(out, key)}")
        return out


@dataclass(frozen=True)
class TreeSpec:
    """A whole description: links, joints (depth-first), closures, actuators."""

    name: str
    links: tuple[LinkSpec, ...]
    joints: tuple[JointSpec, ...]
    closures: tuple[ClosureSpec, ...]
    actuated_joints: tuple[str, ...]
    actuator_names: tuple[str, ...]
    end_effector_frames: tuple[str, ...]
    meta: dict[str, str] = field(default_factory=dict)
    #: Bodies of the end-effector subsystem (the term ablation's switch b).
    end_effector_bodies: tuple[str, ...] = ()
    #: Elastic members (for the compliant split of the reactions).
    members: tuple[MemberSpec, ...] = ()


def _mirror_vec(v: tuple[float, float, float], pseudo: bool = False):
    # Reflection y -> -y of a vector; a pseudo-vector (rotation axis) also flips sign.
    x, y, z = v
    m = (-x, y, -z) if pseudo else (x, -y, z)
    return tuple(c + 0.0 for c in m)  # no negative zeros in the files


def mirror_spec(spec: TreeSpec, name: str, side: str) -> TreeSpec:
    """Mirror a tree about the world x-z plane (y -> -y)."""
    M = np.diag([1.0, -1.0, 1.0])
    links = []
    for ln in spec.links:
        inertia = (M @ np.reshape(ln.inertia, (3, 3)) @ M).ravel()
        visuals = tuple(replace(v, xyz=_mirror_vec(v.xyz)) for v in ln.visuals)
        links.append(
            replace(
                ln, com=_mirror_vec(ln.com), inertia=tuple(inertia), visuals=visuals
            )
        )
    joints = tuple(
        replace(
            j,
            xyz=_mirror_vec(j.xyz),
            axis=_mirror_vec(j.axis, pseudo=(j.kind == "revolute")),
        )
        for j in spec.joints
    )
    return replace(
        spec,
        name=name,
        links=tuple(links),
        joints=joints,
        meta={**spec.meta, "side": side},
    )


# ---------------------------------------------------------------------- writing
def _origin(xyz: tuple[float, ...]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


def to_urdf(spec: TreeSpec) -> yourdfpy.URDF:
    """Build the ``yourdfpy.URDF`` object of a tree (no meshes, no scene)."""
    U = yourdfpy
    materials = [
        U.Material(name=k, color=U.Color(np.array(v))) for k, v in _COLORS.items()
    ]
    links = []
    for ln in spec.links:
        inertial = None
        if ln.mass > 0.0:
            inertial = U.Inertial(
                origin=_origin(ln.com),
                mass=ln.mass,
                inertia=np.reshape(ln.inertia, (3, 3)),
            )
        visuals = []
        for k, v in enumerate(ln.visuals):
            geom = (
                U.Geometry(box=U.Box(size=np.array(v.dims)))
                if v.kind == "box"
                else U.Geometry(cylinder=U.Cylinder(radius=v.dims[0], length=v.dims[1]))
            )
            visuals.append(
                U.Visual(
                    name=f"{ln.name}_visual_{k}",
                    origin=_origin(v.xyz),
                    geometry=geom,
                    material=U.Material(name=v.color),
                )
            )
        links.append(U.Link(name=ln.name, inertial=inertial, visuals=visuals))
    joints = []
    for j in spec.joints:
        limit = axis = None
        if j.kind != "fixed":
            axis = np.array(j.axis)
            limit = U.Limit(
                effort=_EFFORT, velocity=_VELOCITY, lower=j.lower, upper=j.upper
            )
        joints.append(
            U.Joint(
                name=j.name,
                type=j.kind,
                parent=j.parent,
                child=j.child,
                origin=_origin(j.xyz),
                axis=axis,
                limit=limit,
            )
        )
    robot = U.Robot(name=spec.name, links=links, joints=joints, materials=materials)
    return U.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def urdf_text(spec: TreeSpec) -> str:
    """URDF XML text of a tree."""
    tree = to_urdf(spec).write_xml()
    return etree.tostring(
        tree, pretty_print=True, xml_declaration=True, encoding="utf-8"
    ).decode()


def sidecar_text(spec: TreeSpec, urdf_name: str) -> str:
    """JSON text of the closure sidecar of a tree."""
    doc = {
        "format": SIDECAR_FORMAT,
        "urdf": urdf_name,
        "closures": [
            {
                "name": c.name,
                "type": c.kind,
                "parent_frame": c.parent_frame,
                "child_frame": c.child_frame,
            }
            for c in spec.closures
        ],
        "actuated_joints": list(spec.actuated_joints),
        "actuator_names": list(spec.actuator_names),
        "end_effector_frames": list(spec.end_effector_frames),
        "end_effector_bodies": list(spec.end_effector_bodies),
        "members": [m.to_json() for m in spec.members],
    }
    return json.dumps(doc, indent=2) + "\n"


def check_sidecar(sidecar: Mapping[str, Any], source: str) -> None:
    """Refuse a sidecar of another format or without closures and actuators."""
    if sidecar.get("format") != SIDECAR_FORMAT:
        raise ClosureFileError(
            f"{source}: sidecar format {sidecar.get('format')!r}, "
            f"expected {SIDECAR_FORMAT!r}"
        )
    for key in ("closures", "actuated_joints"):
        if key not in sidecar:
            raise ClosureFileError(f"{source}: sidecar has no {key!r}")


def check_members(model: Any, members: Sequence[MemberSpec], source: str) -> None:
    """Refuse members whose joints ``model`` (a ``pin.Model``) lacks or misplaces."""
    for m in members:
        where = f"{source}: member {m.name!r}"
        for key in ("joint", "known_joint", "free_length_joint"):
            name = m.joint if key == "joint" else getattr(m, key)
            if name is not None and not model.existJointName(name):
                raise ClosureFileError(f"{where}: {key} {name!r} is not a joint")
        jid = model.getJointId(m.joint)
        if m.known_end == "end":
            kid = model.getJointId(m.loaded_by)
            if model.parents[kid] != jid:
                raise ClosureFileError(
                    f"{where}: known_joint {m.loaded_by!r} must be a child "
                    f"joint of {m.joint!r} when known_end is 'end'"
                )
            xyz = model.jointPlacements[kid].translation
            if abs(xyz[0]) > 1e-12 or abs(xyz[1]) > 1e-12:
                raise ClosureFileError(
                    f"{where}: known_joint {m.loaded_by!r} origin {xyz} is "
                    f"off the member's axis (z of {m.joint!r})"
                )
        elif m.loaded_by != m.joint:
            raise ClosureFileError(
                f"{where}: with known_end 'start' the known joint is the "
                f"member's own joint {m.joint!r}, got {m.loaded_by!r}"
            )
        if m.free_length_joint is not None:
            fid = model.getJointId(m.free_length_joint)
            if model.joints[fid].nq != 1:
                raise ClosureFileError(
                    f"{where}: free_length joint {m.free_length_joint!r} "
                    "must be a 1-DOF joint"
                )
