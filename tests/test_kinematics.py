"""Unit and property tests of the robot and its kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import deltalib as dl
from deltalib import DeltaRobot, UnreachableError
from deltalib.kinematics import fk, fk_both, ik, jacobian, reachable, singularity_measures

ROBOTS = {name: DeltaRobot.preset(name) for name in DeltaRobot.PRESETS}
SAMPLES = {name: dl.sample_workspace(r, 3000, seed=1) for name, r in ROBOTS.items()}

robot_names = st.sampled_from(sorted(ROBOTS))


@st.composite
def workspace_pose(draw):
    """A robot and one of its reachable poses (knee-out, within the joint limits)."""
    name = draw(robot_names)
    k = draw(st.integers(0, len(SAMPLES[name][0]) - 1))
    p, theta = SAMPLES[name]
    return ROBOTS[name], p[k], theta[k]


# ----------------------------------------------------------------------------- robot
def test_default_robot_is_the_book_default():
    assert DeltaRobot() == DeltaRobot.book_default()
    assert DeltaRobot.preset("book_default") == DeltaRobot()


def test_geometry_alone_builds_a_robot():
    r = DeltaRobot(base_radius=0.2, platform_radius=0.05, upper_arm=0.3, forearm=0.7)
    assert r.upper_arm == 0.3 and r.platform_mass == DeltaRobot().platform_mass


def test_irb360_geometry_follows_williams():
    r = DeltaRobot.abb_irb360()
    assert r.base_radius == pytest.approx(0.567 * math.sqrt(3) / 6)
    assert r.platform_radius == pytest.approx(0.076 * math.sqrt(3) / 3)
    assert (r.upper_arm, r.forearm) == (0.524, 1.244)
    assert "Williams" in r.source and "assumed" in r.source


def test_every_preset_states_its_source():
    for r in ROBOTS.values():
        assert len(r.source) > 40


def test_unknown_preset_lists_the_known_ones():
    with pytest.raises(ValueError, match="book_default, abb_irb360"):
        DeltaRobot.preset("irb 999")


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"upper_arm": 0.0}, "upper_arm must be positive"),
        ({"forearm": -1.0}, "forearm must be positive"),
        ({"base_radius": float("nan")}, "base_radius must be a finite number"),
        ({"platform_mass": -0.1}, "platform_mass must not be negative"),
        ({"forearm_mass_split": 1.5}, "fraction"),
        ({"theta_min": 1.0, "theta_max": 0.5}, "must be below theta_max"),
        ({"forearm": 0.3}, "forearms are too short"),
        ({"platform_radius": 0.5}, "platform_radius must be smaller"),
        ({"theta_max": 4.0}, "strictly inside"),
    ],
)
def test_impossible_geometry_is_rejected(changes, message):
    with pytest.raises(ValueError, match=message):
        DeltaRobot(**changes)


def test_replace_validates_and_payload():
    r = DeltaRobot().with_payload(0.5)
    assert r.moving_platform_mass == pytest.approx(0.8)
    with pytest.raises(ValueError):
        r.with_payload(-1)


def test_frames_follow_the_contract():
    r = DeltaRobot()
    np.testing.assert_allclose(np.degrees(r.azimuths), [-90, 30, 150])
    np.testing.assert_allclose(r.base_joints[0], [0, -r.base_radius, 0], atol=1e-15)
    # theta = 0: upper arm horizontal and radially outward
    e = dl.elbow_positions(r, [0, 0, 0])
    np.testing.assert_allclose(e, (r.base_radius + r.upper_arm) * r.arm_directions, atol=1e-15)
    # positive theta swings the elbow down
    assert np.all(dl.elbow_positions(r, [0.3, 0.3, 0.3])[:, 2] < 0)
    np.testing.assert_allclose(dl.platform_joints(r, [0, 0, -0.4])[:, 2], -0.4)


# ----------------------------------------------------------------------- kinematics
@settings(max_examples=100, deadline=None)
@given(workspace_pose())
def test_fk_of_ik_is_identity(pose):
    robot, p, _ = pose
    np.testing.assert_allclose(fk(robot, ik(robot, p)), p, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(workspace_pose())
def test_ik_of_fk_returns_the_knee_out_angles(pose):
    robot, _, theta = pose
    np.testing.assert_allclose(ik(robot, fk(robot, theta)), theta, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(workspace_pose())
def test_closure_holds_for_every_arm(pose):
    robot, p, theta = pose
    lengths = np.linalg.norm(dl.platform_joints(robot, p) - dl.elbow_positions(robot, theta),
                             axis=1)
    np.testing.assert_allclose(lengths, robot.forearm, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(workspace_pose())
def test_ik_is_knee_out(pose):
    """The elbow lies on the outer side of the line from joint to platform joint."""
    robot, p, theta = pose
    e = dl.elbow_positions(robot, theta) - robot.base_joints
    q = dl.platform_joints(robot, p) - robot.base_joints
    u = robot.arm_directions
    # 2-D cross product in each arm's (radial, z) plane
    cross = np.einsum("ij,ij->i", q, u) * e[:, 2] - q[:, 2] * np.einsum("ij,ij->i", e, u)
    assert np.all(cross > 0)


@settings(max_examples=50, deadline=None)
@given(workspace_pose(), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_jacobian_equals_central_differences(pose, a, b, c):
    robot, _, theta = pose
    h = 1e-6
    numeric = np.column_stack([
        (fk(robot, theta + h * e) - fk(robot, theta - h * e)) / (2 * h) for e in np.eye(3)
    ])
    jac = jacobian(robot, theta)
    np.testing.assert_allclose(jac, numeric, atol=1e-7 * max(1.0, np.abs(jac).max()))
    # and as a velocity map along any direction
    d = np.array([a, b, c])
    fd = (fk(robot, theta + h * d) - fk(robot, theta - h * d)) / (2 * h)
    np.testing.assert_allclose(jac @ d, fd, atol=1e-6)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_vectorised_calls_equal_row_by_row_calls(name):
    robot = ROBOTS[name]
    p, theta = SAMPLES[name]
    p, theta = p[:25], theta[:25]
    np.testing.assert_array_equal(ik(robot, p), np.array([ik(robot, row) for row in p]))
    # one pose takes the hand-written path (same formulas on floats): equal to round-off
    np.testing.assert_allclose(fk(robot, theta), np.array([fk(robot, row) for row in theta]),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(jacobian(robot, theta),
                               np.array([jacobian(robot, row) for row in theta]), atol=1e-14)
    np.testing.assert_array_equal(dl.elbow_positions(robot, theta),
                                  np.array([dl.elbow_positions(robot, t) for t in theta]))
    assert ik(robot, p[0]).shape == (3,) and ik(robot, p).shape == (25, 3)
    assert jacobian(robot, theta[0]).shape == (3, 3)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_symmetry_of_the_home_pose(name):
    """On the central axis all three arms take the same angle (120-degree symmetry)."""
    robot = ROBOTS[name]
    z = SAMPLES[name][0][:, 2].mean()
    theta = ik(robot, [0.0, 0.0, z])
    np.testing.assert_allclose(theta, theta[0], atol=1e-12)
    np.testing.assert_allclose(fk(robot, np.full(3, theta[0]))[:2], 0.0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(workspace_pose(), st.integers(1, 2))
def test_rotating_a_point_by_120_degrees_permutes_the_arms(pose, k):
    robot, p, theta = pose
    a = 2 * np.pi / 3 * k
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    theta_rot = ik(robot, rot @ p, check_limits=False)
    np.testing.assert_allclose(theta_rot, np.roll(theta, k), atol=1e-9)


def test_fk_both_gives_the_mirror_solution():
    robot = DeltaRobot()
    theta = np.radians([20.0, 30.0, 40.0])
    low, high = fk_both(robot, theta)
    np.testing.assert_allclose(low, fk(robot, theta))
    assert high[2] > low[2]
    for sol in (low, high):
        lengths = np.linalg.norm(dl.platform_joints(robot, sol) - dl.elbow_positions(robot, theta),
                                 axis=1)
        np.testing.assert_allclose(lengths, robot.forearm, atol=1e-12)


def test_reachable_agrees_with_ik():
    robot = DeltaRobot()
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.5, -0.5, -0.9], [0.5, 0.5, -0.1], size=(400, 3))
    mask = dl.reachable(robot, pts)
    assert 0 < mask.sum() < len(pts)
    for p, ok in zip(pts, mask, strict=True):
        try:
            ik(robot, p)
            assert ok
        except UnreachableError:
            assert not ok


def test_sample_workspace_is_reproducible_and_valid():
    robot = DeltaRobot()
    p1, t1 = dl.sample_workspace(robot, 100, seed=5)
    p2, t2 = dl.sample_workspace(robot, 100, seed=5)
    np.testing.assert_array_equal(p1, p2)
    assert p1.shape == (100, 3) and t1.shape == (100, 3)
    assert np.all(p1[:, 2] < 0)
    assert np.all((t1 >= robot.theta_min) & (t1 <= robot.theta_max))
    with pytest.raises(ValueError, match="positive integer"):
        dl.sample_workspace(robot, 0)


def test_singularity_measures():
    robot = DeltaRobot()
    m = dl.singularity_measures(robot, [0.2, 0.2, 0.2])
    assert m["serial"] > 0 and m["parallel"] > 0 and np.isfinite(m["condition"])
    # a serial singularity: move away from arm 1 until it is stretched out, in line
    # with its forearm (the edge of its reach); bisect on reachability
    z = SAMPLES["book_default"][0][:, 2].mean()
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = dl.reachable(robot, [0.0, mid, z], check_limits=False)
        lo, hi = (mid, hi) if ok else (lo, mid)
    theta = ik(robot, [0.0, lo, z], check_limits=False)
    stretched = dl.singularity_measures(robot, theta)
    assert stretched["serial"] < 1e-4
    assert stretched["condition"] > 1e3


# ---------------------------------------------------------------------------- errors
def test_unreachable_point_names_the_arm_and_the_shortfall():
    robot = DeltaRobot()
    message = r"arm 2 cannot reach .* \d+\.\d\d mm beyond"
    with pytest.raises(UnreachableError, match=message) as info:
        ik(robot, [0.0, -0.8, -0.4])
    assert info.value.arm == 2
    assert isinstance(info.value, ValueError)


def test_too_close_point_is_explained():
    with pytest.raises(UnreachableError, match="too close"):
        ik(DeltaRobot(), [0.0, 0.0, -0.2])


def test_joint_limit_is_explained_and_can_be_ignored():
    robot = DeltaRobot()
    p = fk(robot, np.radians([95.0, 40.0, 40.0]))
    with pytest.raises(UnreachableError, match=r"arm 1 would need theta = 95.00 deg"):
        ik(robot, p)
    np.testing.assert_allclose(np.degrees(ik(robot, p, check_limits=False)), [95, 40, 40])
    with pytest.raises(UnreachableError, match="limit"):
        fk(robot, np.radians([95.0, 40.0, 40.0]), check_limits=True)


def test_platform_above_the_base_is_rejected():
    with pytest.raises(UnreachableError, match="below the base plane"):
        ik(DeltaRobot(), [0.0, 0.0, 0.1])


def test_batch_errors_name_the_row():
    robot = DeltaRobot()
    pts = np.array([[0.0, 0.0, -0.45], [0.0, -0.8, -0.4]])
    with pytest.raises(UnreachableError, match="point 1: arm 2") as info:
        ik(robot, pts)
    assert info.value.index == 1


def test_fk_reports_forearms_that_cannot_meet():
    robot = DeltaRobot(base_radius=0.15, platform_radius=0.04, upper_arm=0.25, forearm=0.37)
    with pytest.raises(UnreachableError, match="forearms cannot meet"):
        fk(robot, np.radians([48.7, -81.8, -163.1]))


@pytest.mark.parametrize("func", [ik, fk, jacobian, dl.elbow_positions, dl.reachable])
@pytest.mark.parametrize(
    "bad, message",
    [
        ([0.0, np.nan, -0.4], "finite"),
        ([0.0, np.inf, -0.4], "finite"),
        ([0.0, -0.4], "shape"),
        (np.zeros((2, 4)), "shape"),
        (np.zeros((2, 3, 1)), "shape"),
    ],
)
def test_bad_inputs_raise_value_error(func, bad, message):
    with pytest.raises(ValueError, match=message):
        func(DeltaRobot(), bad)


@pytest.mark.parametrize("func", [ik, fk, jacobian, dl.elbow_positions, dl.reachable])
@pytest.mark.parametrize("bad", ["abc", [1.0, "x", 2.0], [[1.0, 2.0, 3.0], [1.0]], None])
def test_not_numbers_raise_type_error(func, bad):
    """The library's policy (deltalib.validation): a wrong type is a TypeError."""
    with pytest.raises(TypeError, match="numbers"):
        func(DeltaRobot(), bad)


# ------------------------------------------------------------ the one-pose path
@settings(max_examples=200, deadline=None)
@given(workspace_pose())
def test_one_pose_fk_and_jacobian_agree_with_a_batch_of_one(case):
    """A pose of shape (3,) takes the hand-written float path; (1, 3) the NumPy one."""
    robot, p, theta = case
    np.testing.assert_allclose(fk(robot, theta), fk(robot, theta[None])[0], rtol=0, atol=1e-15)
    j1, jb = jacobian(robot, theta), jacobian(robot, theta[None])[0]
    np.testing.assert_allclose(j1, jb, rtol=0, atol=1e-12 * np.abs(jb).max())
    np.testing.assert_allclose(fk(robot, list(theta), check_limits=True), p, atol=1e-12)


def test_one_triple_checks_take_the_cheap_path_and_keep_their_messages():
    from deltalib.kinematics import _as_point, _one_pose

    assert _one_pose(np.array([1e308, 1e308, 0.0])) is None  # overflow: the batched path
    np.testing.assert_array_equal(_as_point([1e308, 1e308, 0.0], "theta"), [1e308, 1e308, 0])
    for bad in ([0.0, np.nan, 1.0], [np.inf, -np.inf, 0.0]):
        assert _one_pose(np.array(bad)) is None
        with pytest.raises(ValueError, match="theta must be finite"):
            _as_point(bad, "theta")


# ------------------------------------------------------------- bad input, careless users
def test_a_preset_name_stands_for_its_robot():
    robot = DeltaRobot.preset("book_default")
    p = np.array([0.02, -0.01, -0.45])
    np.testing.assert_array_equal(ik("book_default", p), ik(robot, p))
    theta = dl.sample_workspace("abb_irb360", 3)[1]
    np.testing.assert_array_equal(fk("abb_irb360", theta),
                                  fk(DeltaRobot.preset("abb_irb360"), theta))
    with pytest.raises(TypeError, match="preset name"):
        ik(None, p)


def test_reachable_agrees_with_ik_at_the_joint_limits():
    robot = DeltaRobot.preset("book_default")
    theta = np.array([robot.theta_max, 0.3, 0.2])
    p = fk(robot, theta)
    ok = bool(reachable(robot, p))
    try:
        ik(robot, p)
        raised = False
    except UnreachableError:
        raised = True
    assert ok == (not raised)


def _parallel_singular_pose(robot):
    """A symmetric pose where the three forearms lie in one plane (type II)."""
    from scipy.optimize import minimize_scalar

    from deltalib import kinematics as kin

    def measure(t):
        th = np.array([[t, t, t]])
        jx, _ = kin.jacobian_parts(robot, th, kin.fk_unchecked(robot, th)[0])
        return abs(np.linalg.det(jx[0] / robot.forearm))

    t = minimize_scalar(measure, bounds=(1.9, 2.1), method="bounded",
                        options={"xatol": 1e-14}).x
    return np.array([t, t, t])


def test_a_parallel_singularity_is_an_error_not_huge_numbers():
    from deltalib import forward_dynamics, mass_matrix

    robot = DeltaRobot()
    theta = _parallel_singular_pose(robot)
    for func in (lambda: jacobian(robot, theta), lambda: mass_matrix(robot, theta),
                 lambda: forward_dynamics(robot, theta, np.zeros(3), np.zeros(3))):
        with pytest.raises(UnreachableError, match="parallel .type II. singularity"):
            func()
    assert singularity_measures(robot, theta)["condition"] == np.inf


def test_stretched_arms_have_an_infinite_condition_number():
    robot = DeltaRobot()
    R, r, L, l = robot.base_radius, robot.platform_radius, robot.upper_arm, robot.forearm
    t = np.arccos((r - R) / (L + l))  # upper arm and forearm in line, platform on axis
    m = singularity_measures(robot, np.array([t, t, t]))
    assert m["serial"] == pytest.approx(0.0, abs=1e-9)
    assert m["condition"] == np.inf


def test_coinciding_sphere_centres_are_a_circle_of_poses_not_a_line():
    """Two arms whose sphere centres coincide leave the platform free on a circle: the
    error says so (three distinct centres on a line would have no common point)."""
    robot = DeltaRobot()
    t = np.arccos(-(robot.base_radius - robot.platform_radius) / robot.upper_arm)
    for theta in ([t, t, 0.3], [[0.0, 0.0, 0.0], [t, t, -0.2]]):
        with pytest.raises(dl.UnreachableError, match="coincide.*circle"):
            fk(robot, np.array(theta))
