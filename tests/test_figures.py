"""The figures' code (matplotlib, Agg) and the video writer: small inputs, real files read back."""

import warnings

import numpy as np
import pytest

from dcoach.evaluation.figure import CurvePanel, draw_median_curve, plot_curves, plot_panels


def equal_curves(sessions: int = 3, seconds: int = 120) -> list[tuple[np.ndarray, np.ndarray]]:
    t = np.arange(1, seconds + 1, dtype=float)
    return [(t, 0.1 * np.exp(-t / 60) + 0.01 * (index + 1)) for index in range(sessions)]


def summary_of(variants: list[str], reached: bool) -> dict:
    keys = ("3x_teacher", "2x_teacher", "1.5x_teacher")
    figure = {"median": 0.4, "sessions_reaching": 3} if reached else {"median": None, "sessions_reaching": 0}
    return {"variants": {v: {"teacher_minutes_to": {key: dict(figure) for key in keys}} for v in variants},
            "sessions": 3, "minutes": 2.0, "teacher_cost": {"median": 0.01}, "home_cost": {"median": 0.15}}


def test_two_variants_with_equal_curves_are_drawn_distinguishably():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axis = plt.subplots()
    for index, variant in enumerate(("A", "B")):
        draw_median_curve(axis, variant, equal_curves(), index)
    a, b = axis.get_lines()
    np.testing.assert_array_equal(a.get_ydata(), b.get_ydata())  # the same curve, drawn twice
    assert a.get_color() != b.get_color()
    assert a.get_linestyle() != b.get_linestyle()
    assert a.get_marker() != b.get_marker()
    # Markers at other points, so that the lower line's show between the upper one's.
    assert a.get_markevery() != b.get_markevery()
    plt.close(figure)


def test_the_effort_panel_says_in_words_what_was_not_reached(tmp_path):
    import matplotlib.pyplot as plt
    captured = {}
    original = plt.Figure.savefig

    def keep(self, *args, **kwargs):
        captured["figure"] = self
        return original(self, *args, **kwargs)
    curves = {("A", 0): equal_curves()[0], ("B", 0): equal_curves()[0]}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(plt.Figure, "savefig", keep)
        plot_curves(tmp_path / "curves.png", "reacher", curves, summary_of(["A", "B"], reached=False))
    assert (tmp_path / "curves.png").stat().st_size > 0
    effort = captured["figure"].axes[1]
    texts = [text.get_text() for text in effort.texts]
    assert len(texts) == 6 and all(text.startswith("not reached in 2 min") for text in texts), texts
    assert all(text.get_rotation() == 0 and text.get_fontsize() >= 8 for text in effort.texts)
    labels = [label.get_text() for label in effort.get_yticklabels()]
    assert "A: 3x teacher cost" in labels and "B: 1.5x teacher cost" in labels


def test_a_panel_without_sessions_draws_without_a_legend_warning(tmp_path):
    panels = [CurvePanel("reacher, seeds 0-6, tuned preset", "cost", {"A": equal_curves(), "B": equal_curves()},
                         0.01, 0.15),
              CurvePanel("pusher, seeds 0-6, tuned preset", "cost", {}, 0.01, 0.15)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's "No artists with labels" is a UserWarning
        plot_panels(tmp_path / "panels.png", panels)
    assert (tmp_path / "panels.png").stat().st_size > 0


def test_a_log_axis_under_a_decade_labels_few_ticks():
    import matplotlib.pyplot as plt
    from dcoach.evaluation.figure import tidy_log_axis
    figure, axis = plt.subplots()
    axis.plot([0, 1], [0.018, 0.4])
    axis.set_yscale("log")
    tidy_log_axis(axis)
    figure.canvas.draw()
    low, high = axis.get_ylim()
    shown = [label.get_text() for label in axis.get_yticklabels(minor=False) + axis.get_yticklabels(minor=True)
             if label.get_text() and low <= label.get_position()[1] <= high]
    assert shown == ["0.02", "0.05", "0.1", "0.2"], shown
    plt.close(figure)


def test_the_video_writer_writes_frames_that_read_back(tmp_path):
    from dcoach.viz.video import VideoWriter, read_video
    frames = [np.full((48, 64, 3), (40 * index, 0, 255 - 40 * index), dtype=np.uint8) for index in range(6)]
    with VideoWriter(tmp_path / "clip.mp4", fps=10) as video:
        for frame in frames:
            video.write(frame)
    back = read_video(tmp_path / "clip.mp4")
    assert back.shape == (6, 48, 64, 3)
    # Lossy, but the colours stay where they were: red rises and blue falls frame by frame.
    assert np.all(np.diff(back[:, 24, 32, 0].astype(int)) > 0) and np.all(np.diff(back[:, 24, 32, 2].astype(int)) < 0)


def test_a_video_of_the_reacher(tmp_path):
    import gymnasium as gym
    import dcoach.registry  # noqa: F401 (registers the envs)
    from dcoach.viz.video import read_video, record_video
    env = gym.make("dcoach/Reacher-v0", render_mode="rgb_array")
    try:
        assert record_video(env, tmp_path / "reacher.mp4", steps=5, seed=0) == 6
    finally:
        env.close()
    assert read_video(tmp_path / "reacher.mp4").shape == (6, 480, 640, 3)


def test_a_video_file_needs_a_known_suffix_and_a_folder(tmp_path):
    from dcoach.errors import ConfigError
    from dcoach.viz.video import VideoWriter
    with pytest.raises(ConfigError, match=".mp4 or .avi"):
        VideoWriter(tmp_path / "clip.gif", fps=10)
    with pytest.raises(ConfigError, match="does not exist"):
        VideoWriter(tmp_path / "missing" / "clip.mp4", fps=10)


def test_an_ablation_panel_is_titled_in_words():
    from tasks.ablation import panel_title
    manifest = {"task": "reacher", "seed": 100, "sessions": 7, "minutes": 20.0,
                "session_options": ["--scene", "cluttered", "--held-out-episodes", "10"]}
    title = panel_title(manifest, "preset=paper")
    assert title.splitlines()[0] == "cluttered reacher, seeds 100-106, paper preset"
    assert "preset=" not in title and "reacher-s100" not in title
    assert panel_title({**manifest, "session_options": []}, "defaults").splitlines()[0] == \
        "reacher, seeds 100-106, tuned preset"
