"""The exercise checks of chapters 3 (inverse kinematics) and 4 (forward kinematics).

Each check accepts the reference answer, rejects typical wrong answers with a hint
that names the mistake, and never raises, whatever the student hands in.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from deltalib import DeltaRobot, elbow_positions, fk
from deltalib.exercises import (
    check_axis_bottom,
    check_fk,
    check_ik_arm,
    check_sphere_centres,
)
from deltalib.exercises.ch03_ik import _axis_bottom_reference
from deltalib.exercises.ch04_fk import _sphere_intersections

ROBOTS = [DeltaRobot.preset(name) for name in DeltaRobot.PRESETS]


# ----------------------------------------------------------- reference answers
def arm_frame(robot, p, i, shift=None):
    """x, y, z of the platform joint seen from arm i's actuated joint."""
    a = robot.azimuths[i]
    u = np.array([np.cos(a), np.sin(a), 0.0])
    v = np.array([-np.sin(a), np.cos(a), 0.0])
    shift = robot.base_radius - robot.platform_radius if shift is None else shift
    q = np.asarray(p, dtype=float) - shift * u
    return q @ u, q @ v, q[2]


def ik_arm(robot, p, i, *, knee_out=True, use_y=True, z_sign=1.0, shift=None):
    """Reference IK of one arm, with switches for the typical mistakes."""
    L, ell = robot.upper_arm, robot.forearm
    x, y, z = arm_frame(robot, p, i, shift)
    leff2 = ell**2 - y**2 if use_y else ell**2
    rho = np.hypot(x, z)
    alpha = np.arccos((rho**2 + L**2 - leff2) / (2 * rho * L))
    beta = np.arctan2(-z_sign * z, x)
    return beta - alpha if knee_out else beta + alpha


def sphere_centres(robot, theta):
    return elbow_positions(robot, theta) - robot.platform_radius * robot.arm_directions


def fk_elimination(robot, theta, *, lower=True, shift=-1.0):
    """Reference FK: linear elimination of x, y, then the quadratic in z."""
    c = elbow_positions(robot, theta) + shift * robot.platform_radius * robot.arm_directions
    m = 2 * (c[1:] - c[0])
    w = np.sum(c[1:] ** 2, axis=1) - np.sum(c[0] ** 2)
    e = np.linalg.solve(m[:, :2], w)
    f = np.linalg.solve(m[:, :2], -m[:, 2])
    g = e - c[0, :2]
    a = f @ f + 1
    b = 2 * (f @ g - c[0, 2])
    cc = g @ g + c[0, 2] ** 2 - robot.forearm**2
    root = np.sqrt(b * b - 4 * a * cc)
    z = (-b - root) / (2 * a) if lower else (-b + root) / (2 * a)
    return np.array([*(e + f * z), z])


def raises(*_args):
    raise RuntimeError("student bug")


# --------------------------------------------------------------- check_ik_arm
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_ik_arm_accepts_reference(robot, capsys):
    assert check_ik_arm(ik_arm, robot) is True
    assert capsys.readouterr().out.startswith("Correct:")


@pytest.mark.parametrize(
    ("answer", "expected_hint"),
    [
        (lambda r, p, i: ik_arm(r, p, i, knee_out=False), "knee-in"),
        (lambda r, p, i: np.degrees(ik_arm(r, p, i)), "degrees"),
        (lambda r, p, i: -ik_arm(r, p, i), "wrong sign"),
        (lambda r, p, i: ik_arm(r, p, i, z_sign=-1.0), "sign of z"),
        (lambda r, p, i: ik_arm(r, p, i, shift=r.base_radius), "platform radius"),
        (lambda r, p, i: ik_arm(r, p, i, shift=0.0), "origin"),
        (lambda r, p, i: ik_arm(r, p, i, use_y=False), "out-of-plane"),
        (lambda r, p, i: ik_arm(r, p, (i + 1) % 3), "another arm"),
        (lambda r, p, i: ik_arm(DeltaRobot(), p, i), "hard-code"),
        (lambda r, p, i: None, "None"),
        (lambda r, p, i: "30 degrees", "should be a number"),
        (lambda r, p, i: np.zeros(3), "only the angle"),
        (lambda r, p, i: np.zeros((2, 2)), "one number"),
        (lambda r, p, i: np.nan, "arccos"),
        (raises, "raised RuntimeError"),
        (42, "should be a function"),
    ],
)
def test_ik_arm_rejects_typical_mistakes(answer, expected_hint, capsys):
    assert check_ik_arm(answer, DeltaRobot()) is False
    out = capsys.readouterr().out
    assert out.startswith("Not yet:")
    assert expected_hint in out


def test_ik_arm_accepts_angles_off_by_a_full_turn(capsys):
    assert check_ik_arm(lambda r, p, i: ik_arm(r, p, i) + 2 * np.pi) is True


# ---------------------------------------------------------- check_axis_bottom
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_axis_bottom_accepts_reference(robot, capsys):
    z = _axis_bottom_reference(robot)
    assert reachable_on_axis(robot, z) and not reachable_on_axis(robot, z - 1e-6)
    assert check_axis_bottom(z, robot) is True
    assert capsys.readouterr().out.startswith("Correct:")


def reachable_on_axis(robot, z):
    from deltalib import reachable

    return bool(reachable(robot, [0.0, 0.0, z]))


def test_axis_bottom_matches_geometry():
    """With theta_max = 90 deg binding, the bottom is -L - sqrt(l^2 - (R - r)^2)."""
    robot = DeltaRobot()
    expected = -robot.upper_arm - np.sqrt(
        robot.forearm**2 - (robot.base_radius - robot.platform_radius) ** 2
    )
    assert _axis_bottom_reference(robot) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize(
    ("answer", "expected_hint"),
    [
        (lambda r: _axis_bottom_reference(r, check_limits=False), "check_limits"),
        (lambda r: 1e3 * _axis_bottom_reference(r), "millimetres"),
        (lambda r: -_axis_bottom_reference(r), "negative"),
        (lambda r: -(r.upper_arm + r.forearm), "starting guess"),
        (lambda r: float(fk(r, np.zeros(3))[2]), "home pose"),
        (lambda r: _axis_bottom_reference(r) + 0.002, "more than"),
        (lambda r: _axis_bottom_reference(r) - 0.002, "cannot reach"),
        (lambda r: None, "None"),
        (lambda r: "low", "should be a number"),
        (lambda r: [0.0, 0.0, _axis_bottom_reference(r)], "only z"),
        (lambda r: float("nan"), "nan"),
        (lambda r: _axis_bottom_reference, "function"),
    ],
)
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_axis_bottom_rejects_typical_mistakes(robot, answer, expected_hint, capsys):
    assert check_axis_bottom(answer(robot), robot) is False
    out = capsys.readouterr().out
    assert out.startswith("Not yet:")
    assert expected_hint in out


# ------------------------------------------------------- check_sphere_centres
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_sphere_centres_accept_reference(robot, capsys):
    assert check_sphere_centres(sphere_centres, robot) is True
    assert capsys.readouterr().out.startswith("Correct:")


@pytest.mark.parametrize(
    ("answer", "expected_hint"),
    [
        (elbow_positions, "elbows themselves"),
        (lambda r, t: elbow_positions(r, t) + r.platform_radius * r.arm_directions,
         "wrong sign"),
        (lambda r, t: sphere_centres(r, t) * np.array([1, 1, -1]) if np.any(t)
         else sphere_centres(r, t), "z component"),
        (lambda r, t: sphere_centres(r, t).T, "rows and columns"),
        (lambda r, t: sphere_centres(r, np.radians(t)), "radians"),
        (lambda r, t: 1e3 * sphere_centres(r, t), "millimetres"),
        (lambda r, t: sphere_centres(DeltaRobot(), t), "hard-code"),
        (lambda r, t: None, "None"),
        (lambda r, t: sphere_centres(r, t)[0], "shape"),
        (lambda r, t: "centres", "array of numbers"),
        (lambda r, t: np.full((3, 3), np.nan), "NaN"),
        (raises, "raised RuntimeError"),
    ],
)
def test_sphere_centres_reject_typical_mistakes(answer, expected_hint, capsys):
    assert check_sphere_centres(answer, DeltaRobot()) is False
    out = capsys.readouterr().out
    assert out.startswith("Not yet:")
    assert expected_hint in out


# ------------------------------------------------------------------- check_fk
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_fk_accepts_reference(robot, capsys):
    assert check_fk(fk_elimination, robot) is True
    assert capsys.readouterr().out.startswith("Correct:")


def nan_at_home(robot, theta):
    """An elimination that divides by z differences: NaN at the home pose."""
    return np.full(3, np.nan) if not np.any(theta) else fk(robot, theta)


def solve_for_xz(robot, theta):
    """Elimination keeping y as the parameter: a singular 2 x 2 system at home."""
    c = sphere_centres(robot, theta)
    m = 2 * (c[1:] - c[0])
    w = np.sum(c[1:] ** 2, axis=1) - np.sum(c[0] ** 2)
    np.linalg.solve(m[:, [0, 2]], w)  # raises LinAlgError when all z are equal
    return fk(robot, theta)


@pytest.mark.parametrize(
    ("answer", "expected_hint"),
    [
        (lambda r, t: fk_elimination(r, t, lower=False), "other intersection"),
        (lambda r, t: fk_elimination(r, t, shift=0.0), "elbows themselves"),
        (lambda r, t: fk_elimination(r, t, shift=1.0), "wrong sign"),
        (lambda r, t: 1e3 * fk_elimination(r, t), "millimetres"),
        (lambda r, t: fk_elimination(r, np.radians(t)) if np.any(t) else fk(r, t),
         "radians"),
        (lambda r, t: fk_elimination(DeltaRobot(), t), "hard-code"),
        (lambda r, t: np.vstack([fk(r, t), fk(r, t)]), "both solutions"),
        (nan_at_home, "same height"),
        (solve_for_xz, "same height"),
        (lambda r, t: None, "None"),
        (lambda r, t: "p", "array of numbers"),
        (lambda r, t: np.zeros(4), "shape"),
        (raises, "raised RuntimeError"),
        (None, "should be a function"),
    ],
)
def test_fk_rejects_typical_mistakes(answer, expected_hint, capsys):
    assert check_fk(answer, DeltaRobot()) is False
    out = capsys.readouterr().out
    assert out.startswith("Not yet:")
    assert expected_hint in out


# -------------------------------------------------------------- never raises
junk = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=10),
    st.lists(st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), max_size=4),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(value=junk)
def test_checks_never_raise_on_junk(value):
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()) as out:
        results = [
            check_ik_arm(lambda r, p, i: value),
            check_axis_bottom(value),
            check_sphere_centres(lambda r, t: value),
            check_fk(lambda r, t: value),
        ]
    assert results == [False] * 4
    assert out.getvalue().count("Not yet:") == 4


def test_sphere_intersections_lie_on_all_spheres():
    robot = DeltaRobot()
    theta = np.radians([10.0, 25.0, -5.0])
    centres = sphere_centres(robot, theta)
    low, high = _sphere_intersections(centres, robot.forearm)
    for point in (low, high):
        assert np.allclose(np.linalg.norm(point - centres, axis=1), robot.forearm)
    assert low[2] < high[2]
    assert np.allclose(low, fk(robot, theta))
    assert _sphere_intersections(centres, 0.01) is None
    assert _sphere_intersections(np.zeros((3, 3)), 1.0) is None


# ---------------------------------------------------------- a preset name as robot
def test_checks_take_a_preset_name_like_the_robot(capsys):
    robot = DeltaRobot.preset("abb_irb360")
    assert check_ik_arm(ik_arm, "abb_irb360") is True
    assert check_axis_bottom(_axis_bottom_reference(robot), "abb_irb360") is True
    assert check_sphere_centres(sphere_centres, "abb_irb360") is True
    assert check_fk(fk_elimination, "abb_irb360") is True
    out = capsys.readouterr().out
    assert out.count("Correct:") == 4 and "Not yet" not in out


@pytest.mark.parametrize("robot", [42, "no_such_robot", object()])
def test_checks_say_not_yet_for_a_junk_robot(robot, capsys):
    assert check_ik_arm(ik_arm, robot) is False
    assert check_axis_bottom(0.5, robot) is False
    assert check_sphere_centres(sphere_centres, robot) is False
    assert check_fk(fk_elimination, robot) is False
    assert capsys.readouterr().out.count("Not yet: robot") == 4
