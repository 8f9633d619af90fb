"""Paths: derivatives consistent, the pick-and-place geometry, joint references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import deltalib as dl
from deltalib.trajectory import (
    circle,
    joint_reference,
    joint_reference_function,
    pick_and_place,
    quintic,
)

ROBOT = dl.DeltaRobot()
START = np.array([-0.1525, 0.0, -0.5])


def _fd(path, t, h=1e-6):
    p_plus, v_plus, _ = path.evaluate(t + h)
    p_minus, v_minus, _ = path.evaluate(t - h)
    return (p_plus - p_minus) / (2 * h), (v_plus - v_minus) / (2 * h)


def test_quintic_boundary_conditions():
    s, ds, dds = quintic(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(s, [0, 0.5, 1])
    np.testing.assert_allclose(ds[[0, 2]], 0)
    np.testing.assert_allclose(dds, 0, atol=1e-12)


@pytest.mark.parametrize("path", [
    pick_and_place(START),
    pick_and_place(START, direction=(1, 1, 0), return_trip=False, move_time=0.3),
    circle([0.0, 0.0, -0.5], 0.1, 1.0, turns=2),
], ids=["pnp", "pnp-diagonal", "circle"])
@settings(max_examples=40, deadline=None)
@given(frac=st.floats(0.001, 0.999))
def test_velocity_and_acceleration_are_derivatives(path, frac):
    t = frac * path.duration
    _, v, a = path.evaluate(t)
    v_fd, a_fd = _fd(path, t)
    np.testing.assert_allclose(v, v_fd, atol=1e-6)
    np.testing.assert_allclose(a, a_fd, atol=1e-3)


def test_pick_and_place_geometry():
    path = pick_and_place(START)
    np.testing.assert_allclose(path.position(0.0), START)
    np.testing.assert_allclose(path.position(path.duration), START)
    half = path.position(path.durations[:3].sum())
    np.testing.assert_allclose(half - START, [0.305, 0, 0], atol=1e-15)
    top = path.evaluate(np.linspace(0, path.duration, 2001))[0]
    assert top[:, 2].max() == pytest.approx(START[2] + 0.025)
    # starts and stops at rest, smoothly
    for t in (0.0, path.duration):
        _, v, a = path.evaluate(t)
        np.testing.assert_allclose(v, 0, atol=1e-12)
        np.testing.assert_allclose(a, 0, atol=1e-12)


def test_circle_closes_and_keeps_its_radius():
    c = np.array([0.02, -0.01, -0.5])
    path = circle(c, 0.08, 0.8, turns=1.5)
    p = path.position(np.linspace(0, path.duration, 500))
    np.testing.assert_allclose(np.linalg.norm(p - c, axis=1), 0.08)
    np.testing.assert_allclose(path.position(0.0), c + [0.08, 0, 0], atol=1e-12)
    # 1.5 turns end on the opposite side
    np.testing.assert_allclose(path.position(path.duration), c + [-0.08, 0, 0], atol=1e-12)


def test_joint_reference_follows_the_path():
    path = pick_and_place(START)
    t = np.linspace(0, path.duration, 50)
    theta, theta_dot = joint_reference(ROBOT, path, t, derivatives=True)
    np.testing.assert_allclose(dl.fk(ROBOT, theta), path.position(t), atol=1e-12)
    h = 1e-6
    fd = (joint_reference(ROBOT, path, t + h) - joint_reference(ROBOT, path, t - h)) / (2 * h)
    np.testing.assert_allclose(theta_dot, fd, atol=1e-6)
    ref = joint_reference_function(ROBOT, path)
    np.testing.assert_allclose(ref(0.3), theta_at := joint_reference(ROBOT, path, [0.3])[0])
    assert theta_at.shape == (3,)


def test_a_path_out_of_reach_says_when():
    path = pick_and_place([0.3, 0.0, -0.5], across=0.5)
    with pytest.raises(dl.UnreachableError, match=r"leaves the workspace at t = "):
        joint_reference(ROBOT, path, np.linspace(0, path.duration, 100))


@pytest.mark.parametrize("kwargs, message", [
    ({"up": 0.0}, "up must be a positive number"),
    ({"move_time": -1.0}, "move_time must be a positive number"),
    ({"direction": (0, 0, 1)}, "horizontal"),
])
def test_bad_paths_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        pick_and_place(START, **kwargs)
    with pytest.raises(ValueError, match="shape"):
        pick_and_place([0.0, 0.0])


def test_animation_has_one_frame_per_sample():
    from deltalib.plotting import animate_robot

    path = pick_and_place(START, return_trip=False)
    t = np.linspace(0, path.duration, 30)
    anim = animate_robot(ROBOT, t, joint_reference(ROBOT, path, t), frames=5,
                         target=path.position(t))
    html = anim.to_jshtml()
    assert html.count("data:image/png;base64") == 5
    with pytest.raises(ValueError, match="shape"):
        animate_robot(ROBOT, t, np.zeros((3, 3)))
