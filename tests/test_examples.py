import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_carving_example_runs_and_prints_its_summary(tmp_path):
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "example_carving.py")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    )
    assert "peak actuator forces: L1" in run.stdout
    assert "peak plate deflection under the skier" in run.stdout
    assert (tmp_path / "out" / "example_carving.html").stat().st_size > 800_000


def test_readme_python_example_runs_and_closes_the_loops():
    """The README's Python block, run as written; its results checked."""
    text = (ROOT / "README.md").read_text()
    block = text.split("```python\n", 1)[1].split("```", 1)[0]
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)
    np = __import__("numpy")
    # FK undoes IK (Newton closes the loops to 1e-12).
    np.testing.assert_allclose(
        scope["pose"], [0.0, 0.32, 0.92, 0.0, 0.05, 0.1], atol=1e-9
    )
    assert scope["res"].actuator_forces.shape == (len(scope["turn"]), 6)
    # The simulated legs keep their loops closed (Baumgarte-stabilised welds).
    assert scope["runs"]["left"].closure_error.max() < 1e-6


def test_readme_own_machine_example_runs_as_written(tmp_path, monkeypatch):
    """The README's "your own machine" block, from the repository root."""
    import numpy as np

    text = (ROOT / "README.md").read_text()
    section = text.split("### Your own machine", 1)[1]
    block = section.split("```python\n", 1)[1].split("```", 1)[0]
    (tmp_path / "tests").symlink_to(ROOT / "tests")
    monkeypatch.chdir(tmp_path)  # its replay goes to out/ here, not the clone's
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)
    five, q0, res = scope["five"], scope["q0"], scope["res"]
    assert np.max(np.abs(five.closure_residual(q0))) < 1e-10
    m = five.mobility(q0)
    # What its comment says: dof 3, actuated 2, idle 1, underactuated 0.
    assert (m.dof, m.actuated, m.idle, m.underactuated) == (3, 2, 1, 0)
    assert res.actuator_forces.shape == (201, 2)
    assert res.equation_residual.max() < 1e-9 * np.abs(res.actuator_forces).max()
    assert (tmp_path / "out" / "five_bar.html").stat().st_size > 1_000_000
