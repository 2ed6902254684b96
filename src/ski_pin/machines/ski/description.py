"""The ski simulator's description: parameters -> URDF trees and sidecars.

The left leg follows the joint table of ``docs/machine.md``; the right leg is
its mirror image about the world x-z plane
(:func:`ski_pin.engine.description.mirror_spec`), so a right-leg joint
coordinate equals the left-leg coordinate of the mirrored pose. Each
description also lists the leg's elastic members
(:mod:`ski_pin.machines.ski.members`) and its end-effector bodies.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ski_pin.engine.description import (
    ClosureSpec,
    JointSpec,
    LinkSpec,
    MemberSpec,
    TreeSpec,
    VisualSpec,
    mirror_spec,
)
from ski_pin.exceptions import InputError
from ski_pin.machines.ski.members import leg_members
from ski_pin.machines.ski.parameters import ACTUATOR_NAMES, MechanismParameters

__all__ = [
    "ACTUATED_JOINTS",
    "END_EFFECTOR_BODIES",
    "FILE_STEMS",
    "PLATE_FRAME",
    "PLATFORM_FRAME",
    "SIDECAR_FORMAT",
    "SIDES",
    "leg_spec",
    "machine_spec",
    "side_spec",
]

#: Frame E, the ski plate (``docs/machine.md``, frames), a fixed child of ``ski_plate``.
PLATE_FRAME = "ski_plate_E"
#: Point P, the platform centre on the pitch axis, a fixed child of ``platform``.
PLATFORM_FRAME = "platform_center"
#: Actuated joints in actuator order L1, L2, L3, L4, pitch, steer.
ACTUATED_JOINTS: tuple[str, ...] = ("L1", "L2", "L3", "pulley", "pitch", "steer")
SIDES: tuple[str, ...] = ("left", "right")
SIDECAR_FORMAT = "ski_pin-closures/1"
#: Bodies of the end-effector subsystem (the term ablation's switch b).
END_EFFECTOR_BODIES: tuple[str, ...] = ("platform", "pitch_yoke", "ski_plate")

# Limits of passive joints are not physical stops: they only keep URDF valid.
_PASSIVE_ANGLE = math.pi  # [rad]
_PASSIVE_SLIDE = 2.0  # [m]


def _body_link(
    params: MechanismParameters, name: str, visuals: tuple[VisualSpec, ...]
) -> LinkSpec:
    b = params.body(name)
    return LinkSpec(name, b.mass, b.com, tuple(b.inertia().ravel()), visuals)


def leg_spec(params: MechanismParameters) -> TreeSpec:
    """Return the left leg (the joint table of ``docs/machine.md``) as a tree.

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
        END_EFFECTOR_BODIES,
        leg_members(params),
    )


def side_spec(params: MechanismParameters, side: str) -> TreeSpec:
    """Return the leg of ``side`` (``"left"`` or ``"right"``)."""
    if side not in SIDES:
        raise InputError(f"unknown side {side!r}; expected one of {SIDES}")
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
    bodies: list[str] = []
    members: list[MemberSpec] = []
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
        bodies += [p + b for b in leg.end_effector_bodies]
        members += [
            replace(
                m,
                name=p + m.name,
                joint=p + m.joint,
                known_joint=None if m.known_joint is None else p + m.known_joint,
                free_length_joint=None
                if m.free_length_joint is None
                else p + m.free_length_joint,
            )
            for m in leg.members
        ]
    return TreeSpec(
        "ski_simulator",
        tuple(links),
        tuple(joints),
        tuple(closures),
        tuple(actuated),
        tuple(actuators),
        tuple(frames),
        {"side": "both"},
        tuple(bodies),
        tuple(members),
    )


#: File stem of each description written to ``urdf/``.
FILE_STEMS = {"left": "left_leg", "right": "right_leg", "machine": "ski_simulator"}
