import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from ski_pin import Leg, MechanismParameters
from ski_pin.machines.catalog import default_urdf_dir, generate
from ski_pin.machines.ski.description import FILE_STEMS

ROOT = Path(__file__).resolve().parents[2]


def test_committed_urdf_matches_the_generator():
    files = generate(MechanismParameters.default())
    committed = {p.name for p in (ROOT / "urdf").iterdir()}
    assert committed == set(files), "urdf/ holds other files than the generator writes"
    for name, text in files.items():
        assert (ROOT / "urdf" / name).read_text() == text, (
            f"urdf/{name} is stale: run python scripts/generate_urdf.py"
        )
    assert default_urdf_dir() == ROOT / "urdf"


def test_generate_script_writes_the_same_files(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "ski_pin.cli", "urdf", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "wrote" in out.stdout
    for name, text in generate().items():
        assert (tmp_path / name).read_text() == text


def _link_poses_pinocchio(model, data, q):
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return {
        f.name: data.oMf[i].homogeneous
        for i, f in enumerate(model.frames)
        if f.type == pin.FrameType.BODY
    }


@pytest.mark.parametrize("stem", sorted(FILE_STEMS.values()))
def test_yourdfpy_and_pinocchio_agree_on_link_poses(stem):
    path = ROOT / "urdf" / f"{stem}.urdf"
    robot = yourdfpy.URDF.load(
        str(path), load_meshes=False, build_collision_scene_graph=False
    )
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(7)
    links = [ln for ln in robot.link_map if ln != robot.base_link]
    assert (
        len(links) == len([f for f in model.frames if f.type == pin.FrameType.BODY]) - 1
    )
    for _ in range(20):
        q = np.zeros(model.nq)
        cfg = {}
        for name in robot.actuated_joint_names:
            j = model.getJointId(name)
            lo, hi = (
                model.lowerPositionLimit[model.idx_qs[j]],
                model.upperPositionLimit[model.idx_qs[j]],
            )
            val = rng.uniform(max(lo, -2.0), min(hi, 2.0))
            cfg[name] = val
            q[model.idx_qs[j]] = val
        robot.update_cfg(cfg)
        pin_poses = _link_poses_pinocchio(model, data, q)
        for ln in links:
            np.testing.assert_allclose(
                robot.get_transform(ln, robot.base_link),
                pin_poses[ln],
                atol=1e-12,
                err_msg=f"{stem}: {ln}",
            )


def test_joint_limits_and_inertias_come_from_the_parameters():
    p = MechanismParameters.default()
    leg = Leg("left", p)
    m = leg.model
    for act, joint in zip(
        ["L1", "L2", "L3", "L4", "pitch", "steer"], leg.actuated_joints
    ):
        s = getattr(p.strokes, act)
        i = leg.q_index(joint)
        assert (m.lowerPositionLimit[i], m.upperPositionLimit[i]) == (s.lower, s.upper)
    for body in p.bodies:
        f = leg.frame(body.name)
        inertia = m.inertias[f.parentJoint]
        # Only massless frames are merged into these bodies.
        assert inertia.mass == pytest.approx(body.mass, rel=1e-15)
        np.testing.assert_allclose(inertia.lever, body.com, atol=1e-15)
        np.testing.assert_allclose(inertia.inertia, body.inertia(), atol=1e-15)


def test_right_leg_is_the_mirror_image():
    left, right = Leg("left"), Leg("right")
    M = np.diag([1.0, -1.0, 1.0])
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-1, 1, left.model.nq)
        pl = _link_poses_pinocchio(left.model, left.data, q)
        pr = _link_poses_pinocchio(right.model, right.data, q)
        for name, T in pl.items():
            np.testing.assert_allclose(pr[name][:3, 3], M @ T[:3, 3], atol=1e-14)
            np.testing.assert_allclose(pr[name][:3, :3], M @ T[:3, :3] @ M, atol=1e-14)


def test_sidecar_names_frames_that_exist():
    for stem in FILE_STEMS.values():
        side = json.loads((ROOT / "urdf" / f"{stem}.closures.json").read_text())
        model = pin.buildModelFromUrdf(str(ROOT / "urdf" / f"{stem}.urdf"))
        for c in side["closures"]:
            assert model.existFrame(c["parent_frame"]) and model.existFrame(
                c["child_frame"]
            )
        assert len(side["actuated_joints"]) == 6 * len(side["closures"]) // 2


def test_unknown_side_is_a_value_error():
    with pytest.raises(ValueError, match="unknown side 'middle'"):
        Leg("middle")
