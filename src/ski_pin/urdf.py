"""Parameters -> URDF text and loop-closure sidecar (left leg, right leg, machine).

URDF describes trees only, so each leg's two loop closures go in a JSON
sidecar next to the URDF (``<name>.closures.json``). The sidecar also names
the actuated joints and the end-effector frame, which makes a URDF + sidecar
pair a complete description of a closed-chain machine.

The right leg is the mirror image of the left about the world x-z plane
(MECHANISM.md section 2): joint origins and CoMs get y -> -y, prismatic axes
get y -> -y and revolute axes (pseudo-vectors) get x -> -x, z -> -z. With
that, a right-leg joint coordinate equals the left-leg coordinate of the
mirrored pose.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree
from numpy.typing import NDArray

from ski_pin.parameters import ACTUATOR_NAMES, MechanismParameters

#: Frame E, the ski plate (MECHANISM.md section 3), a fixed child of ``ski_plate``.
PLATE_FRAME = "ski_plate_E"
#: Point P, the platform centre on the pitch axis, a fixed child of ``platform``.
PLATFORM_FRAME = "platform_center"
#: Actuated joints in actuator order L1, L2, L3, L4, pitch, steer.
ACTUATED_JOINTS: tuple[str, ...] = ("L1", "L2", "L3", "pulley", "pitch", "steer")
SIDES: tuple[str, ...] = ("left", "right")
SIDECAR_FORMAT = "ski_pin-closures/1"

# Limits of passive joints are not physical stops: they only keep URDF valid.
_PASSIVE_ANGLE = math.pi  # [rad]
_PASSIVE_SLIDE = 2.0  # [m]
# Drive ratings are not part of MECHANISM.md; URDF requires a value.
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


@dataclass(frozen=True)
class ClosureSpec:
    """A 6D weld: ``child_frame`` coincides with ``parent_frame``."""

    name: str
    parent_frame: str
    child_frame: str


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


def _body_link(
    params: MechanismParameters, name: str, visuals: tuple[VisualSpec, ...]
) -> LinkSpec:
    b = params.body(name)
    return LinkSpec(name, b.mass, b.com, tuple(b.inertia().ravel()), visuals)


def leg_spec(params: MechanismParameters) -> TreeSpec:
    """Return the left leg of MECHANISM.md section 3 as a :class:`TreeSpec`.

    Joints are listed depth-first (carriage, front chain, platform, pitch,
    steer, rear chain, PRPR chain) so every subtree's indices are contiguous.
    """
    g, s = params.geometry, params.strokes
    c, b, d2, zr, h = g.symbols
    stroke = {n: (getattr(s, n).lower, getattr(s, n).upper) for n in ACTUATOR_NAMES}

    def vbox(size: tuple[float, float, float], xyz=(0.0, 0.0, 0.0), color="frame"):
        return VisualSpec("box", size, xyz, color)

    def vcyl(r: float, length: float, xyz=(0.0, 0.0, 0.0), color="rod"):
        return VisualSpec("cylinder", (r, length), xyz, color)

    def box_of(name: str, color: str) -> tuple[VisualSpec, ...]:
        bp = params.body(name)
        return (vbox(bp.dimensions, bp.com, color),)  # type: ignore[arg-type]

    rod = params.body("pru_front_rod")
    rod_vis = (vcyl(rod.dimensions[0] / 2, c, (0.0, 0.0, c / 2)),)
    barrel = params.body("cylinder_barrel")
    piston = params.body("cylinder_rod")
    y_rail = s.L4.upper - s.L4.lower
    links = (
        LinkSpec(
            "base",
            visuals=(
                vbox(
                    (0.10, y_rail + 1.6, 0.02),
                    (0.0, s.L4.lower + y_rail / 2, -0.01),
                    "rail",
                ),
            ),
        ),
        _body_link(params, "carriage", box_of("carriage", "frame")),
        _body_link(params, "pru_front_slider", box_of("pru_front_slider", "drive")),
        _body_link(params, "pru_front_rod", rod_vis),
        _body_link(params, "pru_front_cross", box_of("pru_front_cross", "joint")),
        _body_link(params, "platform", box_of("platform", "frame")),
        _body_link(params, "pitch_yoke", box_of("pitch_yoke", "drive")),
        _body_link(params, "ski_plate", box_of("ski_plate", "plate")),
        LinkSpec(PLATE_FRAME),
        LinkSpec(PLATFORM_FRAME),
        LinkSpec("platform_rear_u"),
        LinkSpec("platform_cylinder_top"),
        _body_link(params, "pru_rear_slider", box_of("pru_rear_slider", "drive")),
        _body_link(params, "pru_rear_rod", rod_vis),
        _body_link(params, "pru_rear_cross", box_of("pru_rear_cross", "joint")),
        _body_link(params, "pru_rear_closure", box_of("pru_rear_closure", "joint")),
        _body_link(params, "prpr_slider_block", box_of("prpr_slider_block", "frame")),
        _body_link(
            params,
            "cylinder_barrel",
            (
                vcyl(
                    barrel.dimensions[0],
                    barrel.dimensions[1],
                    (0.0, 0.0, barrel.dimensions[1] / 2),
                    "drive",
                ),
            ),
        ),
        _body_link(
            params,
            "cylinder_rod",
            (
                vcyl(
                    piston.dimensions[0],
                    piston.dimensions[1],
                    (0.0, 0.0, -piston.dimensions[1] / 2),
                    "rod",
                ),
            ),
        ),
        _body_link(params, "prpr_closure", box_of("prpr_closure", "joint")),
    )
    X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    O = (0.0, 0.0, 0.0)
    ang, sl = _PASSIVE_ANGLE, _PASSIVE_SLIDE
    joints = (
        JointSpec("pulley", "prismatic", "base", "carriage", O, Y, *stroke["L4"]),
        JointSpec(
            "L1",
            "prismatic",
            "carriage",
            "pru_front_slider",
            (0.0, 0.0, zr),
            X,
            *stroke["L1"],
        ),
        JointSpec(
            "pru_front_hinge",
            "revolute",
            "pru_front_slider",
            "pru_front_rod",
            O,
            Y,
            -ang,
            ang,
        ),
        JointSpec(
            "pru_front_u_y",
            "revolute",
            "pru_front_rod",
            "pru_front_cross",
            (0.0, 0.0, c),
            Y,
            -ang,
            ang,
        ),
        JointSpec(
            "pru_front_u_x", "revolute", "pru_front_cross", "platform", O, X, -ang, ang
        ),
        JointSpec(
            "pitch",
            "revolute",
            "platform",
            "pitch_yoke",
            (-b, 0.0, 0.0),
            Y,
            *stroke["pitch"],
        ),
        JointSpec(
            "steer", "revolute", "pitch_yoke", "ski_plate", O, Z, *stroke["steer"]
        ),
        JointSpec(
            "ski_plate_E_mount", "fixed", "ski_plate", PLATE_FRAME, (0.0, 0.0, h)
        ),
        JointSpec(
            "platform_center_mount", "fixed", "platform", PLATFORM_FRAME, (-b, 0.0, 0.0)
        ),
        JointSpec(
            "platform_rear_u_mount",
            "fixed",
            "platform",
            "platform_rear_u",
            (-2.0 * b, 0.0, 0.0),
        ),
        JointSpec(
            "platform_cylinder_top_mount",
            "fixed",
            "platform",
            "platform_cylinder_top",
            (-b, d2, 0.0),
        ),
        JointSpec(
            "L3",
            "prismatic",
            "carriage",
            "pru_rear_slider",
            (0.0, 0.0, zr),
            X,
            *stroke["L3"],
        ),
        JointSpec(
            "pru_rear_hinge",
            "revolute",
            "pru_rear_slider",
            "pru_rear_rod",
            O,
            Y,
            -ang,
            ang,
        ),
        JointSpec(
            "pru_rear_u_y",
            "revolute",
            "pru_rear_rod",
            "pru_rear_cross",
            (0.0, 0.0, c),
            Y,
            -ang,
            ang,
        ),
        JointSpec(
            "pru_rear_u_x",
            "revolute",
            "pru_rear_cross",
            "pru_rear_closure",
            O,
            X,
            -ang,
            ang,
        ),
        JointSpec(
            "prpr_slider",
            "prismatic",
            "carriage",
            "prpr_slider_block",
            (0.0, g.cylinder_base_y, g.cylinder_base_z),
            X,
            -sl,
            sl,
        ),
        JointSpec(
            "prpr_base_hinge",
            "revolute",
            "prpr_slider_block",
            "cylinder_barrel",
            O,
            X,
            -ang,
            ang,
        ),
        JointSpec(
            "L2", "prismatic", "cylinder_barrel", "cylinder_rod", O, Z, *stroke["L2"]
        ),
        JointSpec(
            "prpr_top_hinge",
            "revolute",
            "cylinder_rod",
            "prpr_closure",
            O,
            X,
            -ang,
            ang,
        ),
    )
    closures = (
        ClosureSpec("closure_rear_u", "platform_rear_u", "pru_rear_closure"),
        ClosureSpec("closure_cylinder_top", "platform_cylinder_top", "prpr_closure"),
    )
    return TreeSpec(
        "left_leg",
        links,
        joints,
        closures,
        ACTUATED_JOINTS,
        ACTUATOR_NAMES,
        (PLATE_FRAME,),
        {"side": "left"},
    )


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


def side_spec(params: MechanismParameters, side: str) -> TreeSpec:
    """Return the leg of ``side`` (``"left"`` or ``"right"``)."""
    if side not in SIDES:
        raise ValueError(f"unknown side {side!r}; expected one of {SIDES}")
    left = leg_spec(params)
    return left if side == "left" else mirror_spec(left, "right_leg", "right")


def machine_spec(params: MechanismParameters) -> TreeSpec:
    """Both legs under one fixed base; names prefixed ``left_`` / ``right_``."""
    links: list[LinkSpec] = [
        LinkSpec(
            "base",
            visuals=tuple(
                v for side in SIDES for v in side_spec(params, side).links[0].visuals
            ),
        )
    ]
    joints: list[JointSpec] = []
    closures: list[ClosureSpec] = []
    actuated: list[str] = []
    actuators: list[str] = []
    frames: list[str] = []
    for side in SIDES:
        leg = side_spec(params, side)
        p = f"{side}_"

        def pre(n: str) -> str:
            return n if n == "base" else p + n

        links += [replace(ln, name=pre(ln.name)) for ln in leg.links[1:]]
        joints += [
            replace(j, name=p + j.name, parent=pre(j.parent), child=pre(j.child))
            for j in leg.joints
        ]
        closures += [
            ClosureSpec(p + c.name, p + c.parent_frame, p + c.child_frame)
            for c in leg.closures
        ]
        actuated += [p + n for n in leg.actuated_joints]
        actuators += [p + n for n in leg.actuator_names]
        frames += [p + f for f in leg.end_effector_frames]
    return TreeSpec(
        "ski_simulator",
        tuple(links),
        tuple(joints),
        tuple(closures),
        tuple(actuated),
        tuple(actuators),
        tuple(frames),
        {"side": "both"},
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
                "type": "weld_6d",
                "parent_frame": c.parent_frame,
                "child_frame": c.child_frame,
            }
            for c in spec.closures
        ],
        "actuated_joints": list(spec.actuated_joints),
        "actuator_names": list(spec.actuator_names),
        "end_effector_frames": list(spec.end_effector_frames),
    }
    return json.dumps(doc, indent=2) + "\n"


#: File stem of each description written to ``urdf/``.
FILE_STEMS = {"left": "left_leg", "right": "right_leg", "machine": "ski_simulator"}


def generate(params: MechanismParameters | None = None) -> dict[str, str]:
    """All generated files: file name -> text (URDF and sidecar per description)."""
    params = MechanismParameters.default() if params is None else params
    specs = {
        "left": side_spec(params, "left"),
        "right": side_spec(params, "right"),
        "machine": machine_spec(params),
    }
    files = {}
    for key, spec in specs.items():
        stem = FILE_STEMS[key]
        files[f"{stem}.urdf"] = urdf_text(spec)
        files[f"{stem}.closures.json"] = sidecar_text(spec, f"{stem}.urdf")
    # The second machine, from its own default parameters.
    from ski_pin.stewart import StewartParameters, stewart_sidecar, stewart_spec

    spec = stewart_spec(StewartParameters.default())
    files["stewart.urdf"] = urdf_text(spec)
    files["stewart.closures.json"] = json.dumps(stewart_sidecar(spec), indent=2) + "\n"
    return files


def write_urdf(
    out_dir: str | Path,
    params: MechanismParameters | None = None,
    overwrite: bool = True,
) -> list[Path]:
    """Write the generated files into ``out_dir``; return the paths written.

    With ``overwrite=False`` an existing file that differs raises
    ``FileExistsError`` instead of being replaced.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in generate(params).items():
        path = out / name
        if path.exists() and not overwrite and path.read_text() != text:
            raise FileExistsError(f"{path} exists and differs; refusing to overwrite")
        path.write_text(text)
        written.append(path)
    return written


def default_urdf_dir() -> Path:
    """The ``urdf/`` folder of a source checkout (generated from the defaults)."""
    return Path(__file__).resolve().parents[2] / "urdf"
