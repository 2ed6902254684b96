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
