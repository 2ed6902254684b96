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
