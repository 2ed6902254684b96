"""The figures: labels with units, and the slips a reader would trip on."""

import numpy as np

import problems
from ski_pin.machines.ski.motions import carving, carving_skier
from ski_pin.viz import plots


def _axes(path):
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    assert np.std(img[..., :3]) > 0.05  # not a blank canvas
    return img


def test_coinciding_member_forces_are_drawn_and_named(tmp_path):
    t = np.linspace(0, 1, 50)
    f = np.sin(t)
    labels = plots.member_forces_plot(
        tmp_path / "m.png", "m", t, {"left": {"front": f, "rear": f * (1 + 1e-5)}}
    )
    import matplotlib

    matplotlib.use("Agg")
    assert labels[0]["ylabel"] == "axial force [N] (+ = tension)"
    _axes(tmp_path / "m.png")


def test_tracking_axes_start_four_decades_below_the_peak_and_list_failures(tmp_path):
    t = np.linspace(0, 1, 100)
    err = np.concatenate([[0.0], np.full(99, 1e-3)])  # starts exactly on target
    plt = plots.pyplot()
    runs = {"ok": (t, err, err)}
    original = plots.save_figure
    seen = {}

    def keep(fig, path, title):
        seen["ylim"] = fig.axes[0].get_ylim()
        seen["texts"] = [x.get_text() for x in fig.axes[0].texts]
        return original(fig, path, title)

    plots.save_figure = keep
    try:
        plots.tracking_plot(
            tmp_path / "t.png", "t", runs, failed={"right Pinocchio RK4": "diverged"}
        )
    finally:
        plots.save_figure = original
    lo, hi = seen["ylim"]
    assert np.isclose(lo, 1e-3 * 1e3 * 1e-4)  # [mm]: 1 mm peak, four decades
    assert any("right Pinocchio RK4: diverged" in s for s in seen["texts"])
    plt.close("all")


def test_reactions_and_strokes_plots_have_units(tmp_path):
    leg = problems.leg("left")
    traj = carving(40.0)
    load = carving_skier(traj)
    rigid = leg.inverse_dynamics(traj, load=load)
    comp = leg.inverse_dynamics(traj, load=load, reaction_split="compliant")
    labels = plots.reactions_plot(
        tmp_path / "r.png", "r", traj.time,
        {"min-norm": rigid, "compliant": comp}, ("closure_rear_u", "L2"),
    )  # fmt: skip
    expected = ["|force| [N]"] * 2 + ["|moment| [N·m]"] * 2
    assert [a["ylabel"] for a in labels] == expected
    labels = plots.strokes_plot(
        tmp_path / "s.png", "s", traj.time,
        {"left": rigid.state.actuators}, {"left": rigid.state.actuator_velocities},
        leg.actuator_lower, leg.actuator_upper, leg.actuator_names, leg.actuator_units,
    )  # fmt: skip
    ylabels = [a["ylabel"] for a in labels]
    assert "position [m]" in ylabels and "position [rad]" in ylabels
    assert "velocity [rad/s]" in ylabels
    _axes(tmp_path / "r.png")
    _axes(tmp_path / "s.png")


def test_force_axes_carry_no_offset_label_over_their_titles(tmp_path):
    # L2 at s = 1 varies by 1e-3 N around 17.5 N: matplotlib would print a
    # "+1.75e1" offset on top of the panel's title.
    t = np.linspace(0, 1, 50)
    u = np.tile(17.5 + 1e-3 * np.sin(6 * t)[:, None], (1, 6))
    original = plots.save_figure
    offsets = []

    def keep(fig, path, title):
        fig.canvas.draw()
        offsets.extend(ax.yaxis.get_offset_text().get_text() for ax in fig.axes[:6])
        return original(fig, path, title)

    plots.save_figure = keep
    try:
        plots.engine_comparison(
            tmp_path / "f.png", "f", t, {"left": (u, u)}, list("ABCDEF")
        )
    finally:
        plots.save_figure = original
    assert not any(o.startswith("+") for o in offsets)
