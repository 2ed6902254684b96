import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

import problems
from ski_pin.machines.ski.motions import carving, paper
from ski_pin.viz.replay import RecordingWindow, record_html

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    sim = problems.machine()
    left = paper(0.01, 200.0)
    right = paper(0.01, 200.0, side="right")
    forces = sim.inverse_dynamics(left, right)
    path = tmp_path_factory.mktemp("replay") / "replay.html"
    record_html(sim, left, path, right_trajectory=right, forces=forces)
    return path


def test_recording_opens_no_socket(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("recording tried to open a network socket")

    for name in ("bind", "listen", "connect"):
        monkeypatch.setattr(socket.socket, name, refuse)
    leg = problems.leg("left")
    traj = carving(100.0)
    path = record_html(leg, traj, tmp_path / "r.html", fps=30)
    scene = problems.replay_scene(path)
    # Every body with a visual is in the scene, and the animation moves each
    # moving body along the trajectory's forward kinematics.
    objects = {c["path"].split("/")[-2] for c in scene if c["type"] == "set_object"}
    bodies = {"base", "carriage", "platform", "ski_plate", "cylinder_rod"}
    assert bodies <= objects
    keys = problems.animated_positions(scene, "left_leg/ski_plate")
    assert keys.shape == (int(traj.duration * 30) + 1, 3)  # 30 fps over 2.5 s
    t = traj.time[0] + np.arange(keys.shape[0]) / 30.0
    idx = np.clip(np.searchsorted(traj.time, t), 0, len(traj) - 1)
    q = leg.closed_configuration(traj.pose[idx])
    expected = np.array([leg.frame_placement(qi, "ski_plate").translation for qi in q])
    np.testing.assert_allclose(keys, expected, atol=1e-6)  # float32 in the page


def test_page_is_self_contained(replay):
    html = replay.read_text()
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", html))
    # Only XML namespace identifiers (never fetched) may appear.
    assert urls <= {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}, urls
    # Outside meshcat's inlined viewer code, nothing loads anything.
    from importlib import resources

    viewer_js = (
        resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text()
    )
    assert viewer_js in html
    page = html.replace(viewer_js, "")
    assert "src=" not in page and "fetch(" not in page and "href=" not in page
    assert page.count("viewer.handle_command_bytearray(") > 20


def test_existing_file_is_not_overwritten_silently(replay):
    with pytest.raises(FileExistsError, match="exists"):
        record_html(problems.leg("left"), carving(50.0), replay)


def test_long_motion_stays_under_the_size_cap(tmp_path):
    sim = problems.machine()
    path = record_html(
        sim,
        paper(),
        tmp_path / "long.html",
        right_trajectory=paper(side="right"),
        fps=30.0,
    )
    assert path.stat().st_size < 15_000_000


def test_window_refuses_unknown_commands():
    class Bogus:
        def lower(self):
            return {"type": "capture_image", "path": ""}

    with pytest.raises(ValueError, match="cannot record"):
        RecordingWindow().send(Bogus())


def _screenshot(html: Path, budget_ms: int) -> np.ndarray:
    import matplotlib.image as mpimg

    with tempfile.TemporaryDirectory() as profile:
        png = Path(profile) / "shot.png"
        subprocess.run(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--enable-unsafe-swiftshader",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--host-resolver-rules=MAP * ~NOTFOUND",
                f"--user-data-dir={profile}",
                "--window-size=800,600",
                f"--virtual-time-budget={budget_ms}",
                f"--screenshot={png}",
                html.resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
        return mpimg.imread(png)[..., :3]


def test_replay_renders_and_moves_in_headless_chromium(replay):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have Debian chromium (.ci/run installs it)")
        pytest.skip("Debian chromium is not installed (apt-get install chromium)")
    early = _screenshot(replay, 300)
    late = _screenshot(replay, 1500)
    assert early.shape == (600, 800, 3)
    # Non-blank: the scene has structure, not one flat colour.
    assert early.std() > 0.05 and late.std() > 0.05
    # The machine moved between the two animation times.
    changed = np.mean(np.any(np.abs(early - late) > 0.1, axis=2))
    assert changed > 0.005


def test_cli_replay(tmp_path):
    out = tmp_path / "r.html"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ski_pin.cli",
            "replay",
            "--trajectory",
            "carving",
            "--rate",
            "50",
            "--leg",
            "left",
            "--forces",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert f"wrote {out}" in run.stdout and "MB" in run.stdout
    assert out.stat().st_size > 800_000


def test_page_has_a_time_readout_and_a_force_bar_legend_with_the_peaks(replay):
    import re as _re

    html = replay.read_text()
    assert 'id="ski-pin-time"' in html and 'id="ski-pin-legend"' in html
    sim = problems.machine()
    left = paper(0.01, 200.0)
    right = paper(0.01, 200.0, side="right")
    forces = sim.inverse_dynamics(left, right)
    for side in ("left", "right"):
        peak = np.abs(forces[side].actuator_forces).max(axis=0)
        row = _re.search(rf"{side} leg peaks: (.*?)</div>", html).group(1)
        shown = [
            float(x) for x in _re.findall(r"(?:L\d|pitch|steer) ([0-9.e+-]+) ", row)
        ]
        np.testing.assert_allclose(shown, peak, rtol=5e-3)  # 3 significant digits


def test_the_time_readout_runs_in_headless_chromium(replay):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have Debian chromium (.ci/run installs it)")
        pytest.skip("Debian chromium is not installed (apt-get install chromium)")
    readouts = []
    for budget in (500, 3000):  # inside the 2 s clip's first pass, and after it
        with tempfile.TemporaryDirectory() as profile:
            dom = subprocess.run(
                [
                    CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                    "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update",
                    "--disable-sync", "--host-resolver-rules=MAP * ~NOTFOUND",
                    f"--user-data-dir={profile}", f"--virtual-time-budget={budget}",
                    "--dump-dom", replay.resolve().as_uri(),
                ],
                check=True, capture_output=True, text=True, timeout=120,
            ).stdout  # fmt: skip
        match = re.search(r'id="ski-pin-time"[^>]*>t = ([0-9.]+) s<', dom)
        assert match, dom[-500:]
        readouts.append(float(match.group(1)))
    # The animation plays, and loops: a page opened after one pass still
    # moves (it once played once and sat at t = 0.00 from 1.5 s on).
    assert all(r > 0.1 for r in readouts), readouts


def test_the_camera_frames_every_joint_and_a_two_leg_page_says_both(tmp_path, replay):
    # The camera distance grows with the machine's extent: the Stewart
    # platform (0.8 m radius) is seen from outside it, not from within.
    import json as _json

    from ski_pin import StewartPlatform
    from ski_pin.machines.stewart.platform import surge_pitch_step

    assert (
        "(both legs)" in replay.read_text()
        and "(left)" not in replay.read_text().split("<title>")[1][:80]
    )
    page = record_html(
        StewartPlatform(), surge_pitch_step(rate_hz=50.0), tmp_path / "s.html"
    )
    scene = problems.replay_scene(page)
    (cam,) = [
        c
        for c in scene
        if c.get("path", "").endswith("rotated/<object>")
        and c.get("property") == "position"
    ]
    distance = float(np.linalg.norm(cam["value"]))
    assert distance > 2 * 0.8, _json.dumps(cam["value"])
