"""Closed-loop descriptions in the ``robot.yaml`` convention of example-parallel-robots.

The collection of LAAS-CNRS / INRIA (BSD-3) describes each closed-loop robot
by a URDF spanning tree and a ``robot.yaml`` beside it:

``closed_loop``
    pairs ``[frame_A, frame_B]`` of frames made to coincide;
``type``
    per pair, ``6d`` (the frames coincide: a weld) or ``3d`` (their origins
    do: a spherical joint);
``name_mot``
    the actuated joints;
``joint_name``, ``joint_type`` (optional)
    joints of the URDF whose type changes: ``SPHERICAL``, ``UJOINT_XY``
    (``_XZ``, ``_YZ`` ...: two revolutes about those axes of the joint frame)
    or ``FIXED``.

:func:`read_robot_yaml` turns it into ski_pin's sidecar
(``docs/formats.md``), and :func:`rewrite_joints` changes the joint types in
the URDF text: URDF has no spherical or universal joint, so a ``SPHERICAL``
joint becomes three revolutes about the x, y and z axes of its frame (named
``NAME_x``, ``NAME_y`` and ``NAME``, so that the frame ``NAME`` stays at the
child), and ``UJOINT_ab`` two revolutes named ``NAME_a`` and ``NAME_b`` (the
collection's own names), with massless links between them. Three revolutes
are singular where the middle one turns by +-90 degrees (gimbal lock),
where a ball joint is not.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Mapping

from ski_pin.engine.description import SIDECAR_FORMAT
from ski_pin.exceptions import ClosureFileError

__all__ = ["JOINT_TYPES", "read_robot_yaml", "rewrite_joints"]

#: The joint types ``joint_type`` may give.
JOINT_TYPES: tuple[str, ...] = (
    "SPHERICAL",
    "FIXED",
    *(f"UJOINT_{a}{b}" for a in "XYZ" for b in "XYZ" if a != b),
)

_CLOSURE_TYPES = {"6d": "weld_6d", "3d": "point_3d"}
_AXES = {"X": "1 0 0", "Y": "0 1 0", "Z": "0 0 1"}


def read_robot_yaml(
    path: str | Path,
) -> tuple[dict[str, Any], dict[str, str]]:
    """The sidecar of a ``robot.yaml``, and the joint types it changes.

    Returns ``(sidecar, {joint: type})``. Every key of the convention is read;
    an unknown key, a missing one or a malformed value raises
    :class:`ClosureFileError` naming the file, the key and what is expected.
    """
    import yaml

    path = Path(path)
    try:
        content = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ClosureFileError(f"{path}: cannot be read: {exc}") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = "" if mark is None else f", line {mark.line + 1}"
        raise ClosureFileError(f"{path}{where}: not YAML: {exc}") from exc
    if not isinstance(content, Mapping):
        raise ClosureFileError(f"{path}: expected a mapping of keys, got {content!r}")
    return _sidecar(path, content)


def _sidecar(path: Path, c: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
    known = {"closed_loop", "type", "name_mot", "joint_name", "joint_type"}
    unknown = sorted(set(c) - known)
    if unknown:
        raise ClosureFileError(
            f"{path}: unknown keys {unknown}; the robot.yaml convention has "
            f"{sorted(known)}"
        )
    for key in ("closed_loop", "name_mot"):
        if key not in c:
            raise ClosureFileError(f"{path}: the key {key!r} is missing")
    pairs = _names(path, c, "closed_loop", nested=True)
    types = _names(path, c, "type") if "type" in c else ["6d"] * len(pairs)
    if len(types) != len(pairs):
        raise ClosureFileError(
            f"{path}: 'type' has {len(types)} entries for {len(pairs)} "
            "'closed_loop' pairs"
        )
    closures = []
    for k, (pair, kind) in enumerate(zip(pairs, types)):
        if kind not in _CLOSURE_TYPES:
            raise ClosureFileError(
                f"{path}: 'type' entry {k} is {kind!r}; expected '6d' or '3d'"
            )
        closures.append(
            {
                "name": f"closed_loop_{k + 1}",
                "type": _CLOSURE_TYPES[kind],
                "parent_frame": pair[0],
                "child_frame": pair[1],
            }
        )
    joints = _names(path, c, "joint_name") if "joint_name" in c else []
    kinds = _names(path, c, "joint_type") if "joint_type" in c else []
    if len(joints) != len(kinds):
        raise ClosureFileError(
            f"{path}: 'joint_name' has {len(joints)} entries and 'joint_type' "
            f"{len(kinds)}; they pair up"
        )
    for name, kind in zip(joints, kinds):
        if kind not in JOINT_TYPES:
            raise ClosureFileError(
                f"{path}: joint {name!r} has joint_type {kind!r}; expected one "
                f"of {list(JOINT_TYPES)}"
            )
    sidecar = {
        "format": SIDECAR_FORMAT,
        "closures": closures,
        "actuated_joints": _names(path, c, "name_mot"),
    }
    return sidecar, dict(zip(joints, kinds))


def _names(path: Path, c: Mapping[str, Any], key: str, nested: bool = False):
    value = c[key]
    ok = isinstance(value, list) and all(
        (isinstance(v, list) and len(v) == 2 and all(isinstance(x, str) for x in v))
        if nested
        else isinstance(v, str)
        for v in value
    )
    if not ok:
        what = "a list of [frame_A, frame_B] pairs" if nested else "a list of names"
        raise ClosureFileError(f"{path}: {key!r} must be {what}, got {value!r}")
    return [list(v) for v in value] if nested else list(value)


def rewrite_joints(urdf_text: str, changes: Mapping[str, str], source: str) -> str:
    """The URDF text with the joint types of ``changes`` (see the module doc)."""
    if not changes:
        return urdf_text
    root = ET.fromstring(urdf_text)
    joints = {j.get("name"): j for j in root.findall("joint")}
    for name, kind in changes.items():
        joint = joints.get(name)
        if joint is None:
            raise ClosureFileError(
                f"{source}: joint_name {name!r} is not a joint of the URDF"
            )
        if kind == "FIXED":
            joint.set("type", "fixed")
            for tag in ("axis", "limit"):
                for e in joint.findall(tag):
                    joint.remove(e)
            continue
        axes = "XYZ" if kind == "SPHERICAL" else kind[-2:]
        names = (
            [f"{name}_x", f"{name}_y", name]
            if kind == "SPHERICAL"
            else [f"{name}_{a}" for a in axes]
        )
        _split(root, joint, list(axes), names)
    return ET.tostring(root, encoding="unicode")


def _split(root: ET.Element, joint: ET.Element, axes: list[str], names: list[str]):
    """Replace ``joint`` by revolutes about ``axes`` in series (massless links)."""
    parent = joint.find("parent")
    child = joint.find("child")
    origin = joint.find("origin")
    if parent is None or child is None:
        raise ClosureFileError(f"joint {joint.get('name')!r} lacks a parent or child")
    links = [str(parent.get("link"))]
    links += [f"{n}_link" for n in names[:-1]] + [str(child.get("link"))]
    index = list(root).index(joint)
    root.remove(joint)
    for k, (axis, name) in enumerate(zip(axes, names)):
        if k < len(names) - 1:
            root.insert(index, ET.Element("link", name=links[k + 1]))
            index += 1
        new = ET.Element("joint", name=name, type="revolute")
        ET.SubElement(new, "parent", link=links[k])
        ET.SubElement(new, "child", link=links[k + 1])
        if k == 0 and origin is not None:
            new.append(origin)
        ET.SubElement(new, "axis", xyz=_AXES[axis])
        ET.SubElement(
            new, "limit", lower="-3.1416", upper="3.1416", effort="0", velocity="0"
        )
        root.insert(index, new)
        index += 1
