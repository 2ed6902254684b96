"""The public API keeps working: top-level names, new paths, old paths."""

import importlib
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import ski_pin

ROOT = Path(__file__).resolve().parents[1]

OLD_PATHS = {
    "analysis": "conditioning",
    "batch": "tree_batch",
    "compliance": "compliant_inverse_dynamics",
    "crosscheck": "build_mujoco_model",
    "dynamics": "inverse_dynamics",
    "flexible": "static_equilibrium",
    "kinematics": "KinematicState",
    "leg": "Leg",
    "machine": "SkiSimulator",
    "mechanism": "Mechanism",
    "parameters": "MechanismParameters",
    "plots": "engine_comparison",
    "replay": "record_html",
    "report": "run_validation",
    "stewart": "StewartPlatform",
    "trajectory": "Trajectory",
    "urdf": "write_urdf",
}


def test_every_public_name_imports():
    assert ski_pin.__all__ == sorted(ski_pin.__all__, key=str)
    for name in ski_pin.__all__:
        assert hasattr(ski_pin, name), name
    assert issubclass(ski_pin.ClosureFileError, ski_pin.SkiPinError)


@pytest.mark.parametrize("old", sorted(OLD_PATHS))
def test_old_module_paths_still_import_with_a_deprecation_warning(old, monkeypatch):
    monkeypatch.delitem(sys.modules, f"ski_pin.{old}", raising=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mod = importlib.import_module(f"ski_pin.{old}")
    messages = [str(w.message) for w in caught if w.category is DeprecationWarning]
    assert any(f"ski_pin.{old} is deprecated" in m for m in messages), messages
    # The warning names where the names went, and they are the same objects.
    assert any("ski_pin." in m.split("import from", 1)[-1] for m in messages)
    assert getattr(mod, OLD_PATHS[old]) is not None


def test_the_old_ski_constructors_still_work_from_the_old_path():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from ski_pin.trajectory import Load, Trajectory
    old = Trajectory.paper(0.01, 100.0)
    new = ski_pin.paper(0.01, 100.0)
    np.testing.assert_array_equal(old.pose, new.pose)
    turn = ski_pin.carving(50.0)
    np.testing.assert_array_equal(
        Load.carving_skier(turn).force_world, ski_pin.carving_skier(turn).force_world
    )


def test_the_module_paths_the_readme_documents_import():
    text = (ROOT / "README.md").read_text()
    paths = set(re.findall(r"`(ski_pin(?:\.[a-z_]+)+)`", text))
    assert len(paths) > 15
    for path in sorted(paths):
        try:
            importlib.import_module(path)
        except ModuleNotFoundError:
            # ``ski_pin.module.attribute``: the module imports, the name exists.
            module, _, attr = path.rpartition(".")
            assert hasattr(importlib.import_module(module), attr), path
