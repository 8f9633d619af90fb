"""The pose explorer of deltalib.plotting (built and driven without a browser)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib import DeltaRobot
from deltalib.kinematics import ik
from deltalib.plotting import pose_explorer, pose_message

pytest.importorskip("ipywidgets")


@pytest.fixture(scope="module")
def robot() -> DeltaRobot:
    return DeltaRobot.preset("book_default")


def test_pose_message_gives_the_angles_in_degrees(robot):
    p = np.array([0.02, -0.03, -0.5])
    message, theta = pose_message(robot, p)
    assert np.allclose(theta, ik(robot, p))
    assert message.startswith("At (x, y, z) = (20, -30, -500) mm")
    assert f"{np.degrees(theta[0]):.1f}" in message and message.endswith("deg.")


@pytest.mark.parametrize("p", [[0.0, 0.0, -2.0], [0.0, 0.0, 0.01], [0.6, 0.0, -0.45]])
def test_pose_message_explains_an_unreachable_position(robot, p):
    message, theta = pose_message(robot, p)
    assert theta is None
    assert message.startswith("The platform cannot be at (x, y, z) = (")
    assert "Move a slider back" in message
    assert "check_limits" not in message  # advice for code, not for a slider
    assert "Traceback" not in message


def test_explorer_redraws_when_a_slider_moves(robot):
    plt.close("all")
    explorer = pose_explorer(robot, n_samples=300)
    sliders = explorer.sliders
    assert set(sliders) == {"x", "y", "z"}
    for s in sliders.values():
        assert s.min < s.value < s.max
        assert s.description.endswith("[mm]")
    before = explorer.status.value
    assert "joint angles are theta = (" in before
    sliders["z"].value = sliders["z"].value - 40.0  # programmatic change, as a user would
    after = explorer.status.value
    assert "joint angles are theta = (" in after
    assert after != before
    # the angles shown are those of ik at the new position
    p = np.array([s.value for s in (sliders["x"], sliders["y"], sliders["z"])]) / 1e3
    expected = ", ".join(f"{a:.1f}" for a in np.degrees(ik(robot, p)))
    assert expected in after
    assert plt.get_fignums() == []  # each drawing closes its figure


def test_explorer_says_in_plain_words_when_out_of_reach(robot):
    explorer = pose_explorer(robot, n_samples=300)
    explorer.sliders["x"].value = explorer.sliders["x"].max
    explorer.sliders["y"].value = explorer.sliders["y"].max
    text = explorer.status.value
    assert "The platform cannot be at" in text and "Move a slider back" in text
    # and it recovers when the slider comes back
    explorer.sliders["x"].value = 0.0
    explorer.sliders["y"].value = 0.0
    assert "joint angles are theta" in explorer.status.value


@pytest.mark.parametrize("name", DeltaRobot.PRESETS)
def test_explorer_starts_at_a_reachable_pose_for_every_preset(name):
    explorer = pose_explorer(DeltaRobot.preset(name), n_samples=300)
    assert "joint angles are theta = (" in explorer.status.value


def test_explorer_clears_the_figure_of_an_unreachable_pose(robot, monkeypatch):
    explorer = pose_explorer(robot, n_samples=300)
    calls = []
    # (outside a kernel an Output widget records nothing, so watch how it is cleared)
    monkeypatch.setattr(explorer.output, "clear_output",
                        lambda wait=False: calls.append("wait" if wait else "now"))
    explorer.sliders["x"].value = explorer.sliders["x"].max
    explorer.sliders["y"].value = explorer.sliders["y"].max
    assert "The platform cannot be at" in explorer.status.value
    # cleared at once: clear_output(wait=True) would keep the previous pose's picture
    assert calls[-1] == "now"
    explorer.sliders["x"].value = 0.0
    explorer.sliders["y"].value = 0.0
    assert calls[-1] == "wait"  # a new picture replaces the message without flicker


def _small_animation(robot, frames=4):
    from deltalib.plotting import animate_robot

    t = np.linspace(0.0, 1.0, 12)
    theta = np.linspace(0.0, 0.3, 12)[:, None] * np.ones(3)
    return animate_robot(robot, t, theta, frames=frames)


def test_animation_html_shows_its_first_frame_without_a_script(robot):
    import base64
    import re
    import struct

    from deltalib.plotting import animation_html

    html = animation_html(_small_animation(robot)).data
    assert "font-awesome" not in html and "https://" not in html
    img = re.search(r'<img id="_anim_img\w+" src="([^"]+)" width="(\d+)" height="(\d+)"', html)
    assert img is not None, "the picture must carry its first frame and its size"
    src, width, height = img.group(1), int(img.group(2)), int(img.group(3))
    first = re.search(r'frames\[0\] = "([^"]*)"', html).group(1).replace("\\\n", "")
    assert src == first
    png = base64.b64decode(src.split(",", 1)[1])
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", png[16:24]) == (width, height)
    assert width > 100 and height > 100
    # the player waits for its elements instead of giving up after one try
    assert "setTimeout(start, 50)" in html and "}, 0);" not in html
    assert html.count("data:image/png;base64") == 4 + 1  # the frames and the still


@settings(max_examples=25, deadline=None)
@given(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6),
       st.floats(0.0, 2 * np.pi))
def test_side_view_draws_each_point_at_its_projection(t1, t2, t3, azimuth):
    """Every drawn point is (e_h . x, z) in mm, e_h the picture's horizontal axis."""
    from deltalib.kinematics import elbow_positions, fk
    from deltalib.plotting import draw_robot_side

    robot = DeltaRobot()
    theta = np.array([t1, t2, t3])
    d = np.array([np.cos(azimuth), np.sin(azimuth), 0.7])  # the vertical part is ignored
    fig, ax = plt.subplots()
    draw_robot_side(robot, theta, d, ax=ax, horizontal_label="h")
    e_h = np.array([-np.sin(azimuth), np.cos(azimuth), 0.0])
    drawn = np.vstack([np.column_stack(line.get_data()) for line in ax.get_lines()])
    for point in np.vstack([elbow_positions(robot, theta), fk(robot, theta)[None]]):
        expected = 1e3 * np.array([point @ e_h, point[2]])
        assert np.min(np.linalg.norm(drawn - expected, axis=1)) < 1e-6
    assert ax.get_xlabel() == "h [mm]" and ax.get_ylabel() == "z [mm]"
    plt.close(fig)


def test_side_view_refuses_a_vertical_direction():
    from deltalib.plotting import draw_robot_side

    with pytest.raises(ValueError, match="horizontal part"):
        draw_robot_side(DeltaRobot(), np.zeros(3), [0.0, 0.0, 1.0])


def test_side_view_gives_coinciding_joints_one_label():
    """Seen along x, the joints of arms 2 and 3 are one above the other: one label."""
    from deltalib.plotting import draw_robot_side

    fig, ax = plt.subplots()
    draw_robot_side(DeltaRobot(), np.zeros(3), [1.0, 0.0, 0.0], ax=ax)
    assert sorted(t.get_text() for t in ax.texts) == ["1", "2, 3"]
    plt.close(fig)
