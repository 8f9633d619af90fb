"""The exercise checks of chapters 3 (inverse kinematics) and 4 (forward kinematics).

Each check accepts the reference answer, rejects typical wrong answers with a hint
that names the mistake, never raises, whatever the student hands in, never prints a
value that passes, refuses hard-coded numbers, and gives a second, different hint
with ``hint=2``.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from deltalib import DeltaRobot, elbow_positions, fk, reachable, sample_workspace
from deltalib.exercises import (
    COLLINEAR_OPTIONS,
    IK_COUNT_OPTIONS,
    check_axis_bottom,
    check_axis_formula,
    check_collinear_choice,
    check_fk,
    check_ik_arm,
    check_ik_count_choice,
    check_shortest_forearm,
    check_sphere_centres,
)
from deltalib.exercises.ch03_ik import (
    _axis_bottom_reference,
    _axis_formula_robots,
    _axis_robots,
)
from deltalib.exercises.ch03_ik import _other_robot as _other_robot_ik
from deltalib.exercises.ch04_fk import _other_robot as _other_robot_fk
from deltalib.exercises.ch04_fk import _poses, _sphere_intersections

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


def axis_bottom(robot, tol=1e-6):
    """Reference bisection of the exercise."""
    z_in = float(fk(robot, np.zeros(3))[2])
    z_out = -(robot.upper_arm + robot.forearm)
    while z_in - z_out > tol:
        z_mid = 0.5 * (z_in + z_out)
        if reachable(robot, [0.0, 0.0, z_mid]):
            z_in = z_mid
        else:
            z_out = z_mid
    return z_in


def axis_bottom_formula(robot, *, limits=True, at_90=False):
    """Reference closed form: arm and forearm in line, or the upper arm at theta_max."""
    d = robot.base_radius - robot.platform_radius
    L, ell = robot.upper_arm, robot.forearm
    z_line = -math.sqrt((L + ell) ** 2 - d**2)
    if not limits or math.atan2(-z_line, -d) <= robot.theta_max:
        return z_line
    t = math.pi / 2 if at_90 else robot.theta_max
    return -L * math.sin(t) - math.sqrt(ell**2 - (d + L * math.cos(t)) ** 2)


def circumradius(c):
    a, b = c[0] - c[2], c[1] - c[2]
    n = np.cross(a, b)
    o = ((a @ a) * np.cross(b, n) + (b @ b) * np.cross(n, a)) / (2 * (n @ n))
    return float(np.linalg.norm(o))


def shortest_forearm(robot, theta):
    return circumradius(sphere_centres(robot, theta))


JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


def _ik_values(robot):
    """Every angle the IK check compares, in rad and deg."""
    vals = []
    for k, rob in enumerate((robot, _other_robot_ik(robot))):
        _, thetas = sample_workspace(rob, 8, seed=3 + k)
        vals += [thetas, np.degrees(thetas)]
    return np.concatenate([np.ravel(v) for v in vals])


def _axis_values(robot, robots):
    z = np.array([_axis_bottom_reference(r) for r in robots(robot)])
    return np.concatenate([z, 1e3 * z])


def _fk_values(robot, seed, func):
    vals = []
    for k, rob in enumerate((robot, _other_robot_fk(robot))):
        for theta in _poses(rob, 8, seed=seed + k):
            v = np.ravel(func(rob, theta))
            vals += [v, 1e3 * v]
    return np.concatenate(vals)


# --------------------------------------------------------------- check_ik_arm
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_ik_arm_accepts_reference(robot, capsys):
    assert_accepted(check_ik_arm(ik_arm, robot), capsys)


IK_MISTAKES = [
    (lambda r, p, i: ik_arm(r, p, i, knee_out=False), "knee-in"),
    (lambda r, p, i: np.degrees(ik_arm(r, p, i)), "degrees"),
    (lambda r, p, i: -ik_arm(r, p, i), "wrong sign"),
    (lambda r, p, i: ik_arm(r, p, i, z_sign=-1.0), "wrong way up"),
    (lambda r, p, i: ik_arm(r, p, i, shift=r.base_radius), "misses the platform radius"),
    (lambda r, p, i: ik_arm(r, p, i, shift=r.base_radius + r.platform_radius),
     "platform radius enters the shift with the wrong sign"),
    (lambda r, p, i: ik_arm(r, p, i, shift=0.0), "centre of the base"),
    (lambda r, p, i: ik_arm(r, p, i, use_y=False), "full length"),
    (lambda r, p, i: ik_arm(r, p, (i + 1) % 3), "another arm"),
    (lambda r, p, i: ik_arm(r, p, (i - 1) % 3), "another arm"),
    (lambda r, p, i: ik_arm(DeltaRobot(), p, i), "hard-code"),
    (lambda r, p, i: ik_arm(r, p, i) + 1e-3, "the check allows"),
    (lambda r, p, i: None, "is None"),
    (lambda r, p, i: np.zeros(3), "3 numbers"),
    (lambda r, p, i: float("nan"), "though the point is reachable"),
    (raises, "raised RuntimeError"),
]


@pytest.mark.parametrize(("answer", "expected_hint"), IK_MISTAKES)
def test_ik_arm_rejects_typical_mistakes(answer, expected_hint, capsys):
    out = assert_rejected(check_ik_arm(answer, DeltaRobot()), capsys, expected_hint)
    assert_no_passing_value(out, _ik_values(DeltaRobot()))


def test_ik_arm_accepts_angles_off_by_a_full_turn(capsys):
    assert_accepted(check_ik_arm(lambda r, p, i: ik_arm(r, p, i) + 2 * np.pi), capsys)


def test_ik_arm_tells_the_miss_and_the_tolerance_not_the_angle(capsys):
    assert_rejected(check_ik_arm(lambda r, p, i: ik_arm(r, p, i) + 0.004), capsys,
                          "too high by about 0.004 rad", "allows")


@pytest.mark.parametrize(("answer", "_words"), IK_MISTAKES[:10])
def test_ik_arm_second_hint_differs(answer, _words, capsys):
    check_ik_arm(answer)
    first = capsys.readouterr().out
    check_ik_arm(answer, hint=2)
    assert capsys.readouterr().out != first


# ---------------------------------------------------------- check_axis_bottom
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_axis_bottom_accepts_reference(robot, capsys):
    z = _axis_bottom_reference(robot)
    assert bool(reachable(robot, [0.0, 0.0, z])) and not reachable(robot, [0.0, 0.0, z - 1e-6])
    assert_accepted(check_axis_bottom(axis_bottom, robot), capsys)


def test_axis_bottom_matches_geometry():
    """With theta_max = 90 deg binding, the bottom is -L - sqrt(l^2 - (R - r)^2)."""
    robot = DeltaRobot()
    expected = -robot.upper_arm - np.sqrt(
        robot.forearm**2 - (robot.base_radius - robot.platform_radius) ** 2
    )
    assert _axis_bottom_reference(robot) == pytest.approx(expected, abs=1e-9)


AXIS_MISTAKES = [
    (lambda r: _axis_bottom_reference(r, check_limits=False), "joint limits are ignored"),
    (lambda r: 1e3 * _axis_bottom_reference(r), "millimetres"),
    (lambda r: -_axis_bottom_reference(r), "above the base"),
    (lambda r: -(r.upper_arm + r.forearm), "starting guess"),
    (lambda r: float(fk(r, np.zeros(3))[2]), "home pose"),
    (lambda r: axis_bottom(r, tol=1e-2), "the check allows"),
    (lambda r: _axis_bottom_reference(r) - 0.002, "too low"),
    (lambda r: None, "None"),
    (lambda r: "low", "one number"),
    (lambda r: [0.0, 0.0, _axis_bottom_reference(r)], "only z"),
    (lambda r: float("nan"), "nan"),
    (lambda r: _axis_bottom_reference(DeltaRobot.preset("book_default")), "same height"),
    (raises, "raised RuntimeError"),
]


@pytest.mark.parametrize(("answer", "expected_hint"), AXIS_MISTAKES)
def test_axis_bottom_rejects_typical_mistakes(answer, expected_hint, capsys):
    robot = DeltaRobot()
    out = assert_rejected(check_axis_bottom(answer, robot), capsys, expected_hint)
    assert_no_passing_value(out, _axis_values(robot, _axis_formula_robots))


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_axis_bottom_refuses_the_right_number(robot, capsys):
    """A hard-coded height does not pass, even the right one."""
    z = _axis_bottom_reference(robot)
    out = assert_rejected(check_axis_bottom(z, robot), capsys, "should be a function")
    assert_no_passing_value(out, _axis_values(robot, _axis_robots))
    assert_rejected(check_axis_bottom(lambda r: z, robot), capsys, "same height")


@pytest.mark.parametrize(("answer", "_words"), AXIS_MISTAKES[:7])
def test_axis_bottom_second_hint_differs(answer, _words, capsys):
    check_axis_bottom(answer)
    first = capsys.readouterr().out
    check_axis_bottom(answer, hint=2)
    assert capsys.readouterr().out != first


# ---------------------------------------------------------- check_axis_formula
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_axis_formula_accepts_reference(robot, capsys):
    for rob in _axis_formula_robots(robot):
        assert axis_bottom_formula(rob) == pytest.approx(_axis_bottom_reference(rob),
                                                         abs=1e-9)
    assert_accepted(check_axis_formula(axis_bottom_formula, robot), capsys)


@pytest.mark.parametrize(("answer", "expected_hint"), [
    (lambda r: axis_bottom_formula(r, at_90=True), "theta_max"),
    (lambda r: axis_bottom_formula(r, limits=False), "joint limits are ignored"),
    (lambda r: -r.upper_arm - math.sqrt(r.forearm**2 - r.base_radius**2), "the check allows"),
    (lambda r: -0.8398304841, "same height"),
    (axis_bottom, "the check allows"),  # a bisection to 1e-6 m is not a closed form
    (lambda r: None, "None"),
])
def test_axis_formula_rejects_typical_mistakes(answer, expected_hint, capsys):
    robot = DeltaRobot()
    out = assert_rejected(check_axis_formula(answer, robot), capsys, expected_hint)
    assert_no_passing_value(out, _axis_values(robot, _axis_formula_robots))


def test_axis_formula_second_hint_differs(capsys):
    wrong = lambda r: axis_bottom_formula(r, at_90=True)  # noqa: E731
    check_axis_formula(wrong)
    first = capsys.readouterr().out
    check_axis_formula(wrong, hint=2)
    assert capsys.readouterr().out != first


# ---------------------------------------------------------- check_ik_count_choice
def test_ik_count_right_option_accepted(capsys):
    assert_accepted(check_ik_count_choice("c"), capsys)
    assert_accepted(check_ik_count_choice(" C "), capsys)


@pytest.mark.parametrize(("letter", "words"), [
    ("a", "another angle"), ("b", "nothing ties"), ("d", "moves neither")])
def test_ik_count_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_ik_count_choice(letter), capsys, words, f"({letter})")
    check_ik_count_choice(letter, hint=2)
    second = capsys.readouterr().out
    check_ik_count_choice(letter)
    assert capsys.readouterr().out != second


@pytest.mark.parametrize("value", [*JUNK, "", "e", ["c"]])
def test_ik_count_junk_rejected(value, capsys):
    assert_rejected(check_ik_count_choice(value), capsys, "letters")


def test_ik_count_options_are_four():
    assert sorted(IK_COUNT_OPTIONS) == ["a", "b", "c", "d"]


def test_ik_count_answer_is_true():
    """Knee-out and knee-in of each arm combine: eight triples close on one point."""
    robot = DeltaRobot()
    p = fk(robot, np.radians([20.0, 35.0, 5.0]))
    for signs in np.ndindex(2, 2, 2):
        theta = [ik_arm(robot, p, i, knee_out=bool(s)) for i, s in enumerate(signs)]
        assert np.allclose(fk(robot, np.array(theta)), p, atol=1e-9) or any(
            np.allclose(q, p, atol=1e-9) for q in _both(robot, np.array(theta)))


def _both(robot, theta):
    from deltalib import fk_both
    return fk_both(robot, theta)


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
         else sphere_centres(r, t), "heights have the wrong sign"),
        (lambda r, t: sphere_centres(r, t) + 1e-4, "the check allows"),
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
    out = assert_rejected(check_sphere_centres(answer, DeltaRobot()), capsys, expected_hint)
    assert_no_passing_value(out, _fk_values(DeltaRobot(), 11, sphere_centres))


def test_sphere_centres_second_hint_differs(capsys):
    for wrong in (elbow_positions, lambda r, t: sphere_centres(r, t) + 1e-4):
        check_sphere_centres(wrong)
        first = capsys.readouterr().out
        check_sphere_centres(wrong, hint=2)
        assert capsys.readouterr().out != first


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
    out = assert_rejected(check_fk(answer, DeltaRobot()), capsys, expected_hint)
    assert_no_passing_value(out, _fk_values(DeltaRobot(), 21, lambda r, t: fk(r, t)))


def test_fk_tells_the_miss_not_the_point(capsys):
    out = assert_rejected(check_fk(lambda r, t: fk(r, t) + 1e-3), capsys, "off by about",
                          "the check allows")
    assert_no_passing_value(out, _fk_values(DeltaRobot(), 21, lambda r, t: fk(r, t)))


def test_fk_second_hint_differs(capsys):
    for wrong in (nan_at_home, lambda r, t: fk_elimination(r, t, lower=False),
                  lambda r, t: fk(r, t) + 1e-3):
        check_fk(wrong)
        first = capsys.readouterr().out
        check_fk(wrong, hint=2)
        assert capsys.readouterr().out != first


# ---------------------------------------------------------- check_collinear_choice
def test_collinear_right_option_accepted(capsys):
    assert_accepted(check_collinear_choice("c"), capsys)


@pytest.mark.parametrize(("letter", "words"), [
    ("a", "mirror images"), ("b", "same place along the line"), ("d", "middle centre")])
def test_collinear_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_collinear_choice(letter), capsys, words, f"({letter})")
    check_collinear_choice(letter, hint=2)
    second = capsys.readouterr().out
    check_collinear_choice(letter)
    assert capsys.readouterr().out != second


@pytest.mark.parametrize("value", JUNK)
def test_collinear_junk_rejected(value, capsys):
    assert_rejected(check_collinear_choice(value), capsys, "letters")


def test_collinear_options_are_four():
    assert sorted(COLLINEAR_OPTIONS) == ["a", "b", "c", "d"]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3, unique=True),
       st.floats(0.01, 2.0))
def test_collinear_centres_have_no_equidistant_point(positions, radius):
    """The fact behind the answer: no point is at one distance from three distinct
    points of a line (the bisecting planes of two pairs are parallel and distinct)."""
    s = np.sort(positions)
    assume_distinct = np.min(np.diff(s)) > 1e-6
    if not assume_distinct:
        return
    direction = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    centres = s[:, None] * direction
    # equidistance from c0, c1 fixes the position along the line; from c1, c2 another
    along_01 = (s[0] + s[1]) / 2
    along_12 = (s[1] + s[2]) / 2
    assert abs(along_01 - along_12) > 1e-7
    assert _sphere_intersections(centres, radius) is None


# ---------------------------------------------------------- check_shortest_forearm
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_shortest_forearm_accepts_reference(robot, capsys):
    assert_accepted(check_shortest_forearm(shortest_forearm, robot), capsys)


def test_shortest_forearm_is_where_the_spheres_stop_meeting():
    robot = DeltaRobot()
    theta = np.radians([20.0, 35.0, 5.0])
    c = sphere_centres(robot, theta)
    ell = shortest_forearm(robot, theta)
    assert _sphere_intersections(c, ell * (1 + 1e-9)) is not None
    assert _sphere_intersections(c, ell * (1 - 1e-6)) is None


def _centroid_radius(r, t):
    c = sphere_centres(r, t)
    return float(np.max(np.linalg.norm(c - c.mean(axis=0), axis=1)))


def _flat_radius(r, t):
    c = sphere_centres(r, t).copy()
    c[:, 2] = 0.0
    return circumradius(c)


FOREARM_MISTAKES = [
    (_centroid_radius, "centroid"),
    (lambda r, t: circumradius(elbow_positions(r, t)), "elbows"),
    (lambda r, t: circumradius(elbow_positions(r, t) + r.platform_radius * r.arm_directions),
     "wrong way"),
    (_flat_radius, "projected"),
    (lambda r, t: 2 * shortest_forearm(r, t), "diameter"),
    (lambda r, t: r.forearm, "robot's own forearm"),
    (lambda r, t: 1e3 * shortest_forearm(r, t), "millimetres"),
    (lambda r, t: 1.01 * shortest_forearm(r, t), "too high by about 1 %"),
    (lambda r, t: shortest_forearm(DeltaRobot(), t), "hard-code"),
    (lambda r, t: 0.36, "earlier pose"),  # right at home only
    (lambda r, t: None, "None"),
    (lambda r, t: [0.1, 0.2], "one number"),
    (lambda r, t: float("inf"), "inf"),
    (raises, "raised RuntimeError"),
]


@pytest.mark.parametrize(("answer", "expected_hint"), FOREARM_MISTAKES)
def test_shortest_forearm_rejects_typical_mistakes(answer, expected_hint, capsys):
    robot = DeltaRobot()
    out = assert_rejected(check_shortest_forearm(answer, robot), capsys, expected_hint)
    assert_no_passing_value(out, _fk_values(robot, 31, shortest_forearm))


@pytest.mark.parametrize(("answer", "_words"), FOREARM_MISTAKES[:6])
def test_shortest_forearm_second_hint_differs(answer, _words, capsys):
    check_shortest_forearm(answer)
    first = capsys.readouterr().out
    check_shortest_forearm(answer, hint=2)
    assert capsys.readouterr().out != first


# -------------------------------------------------------------- never raises
junk = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=10),
    st.lists(st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), max_size=4),
)


FUNCTION_CHECKS = [check_ik_arm, check_axis_bottom, check_axis_formula,
                   check_sphere_centres, check_fk, check_shortest_forearm]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(value=junk)
def test_checks_never_raise_on_junk(value):
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()) as out:
        results = [
            check_ik_arm(lambda r, p, i: value),
            check_axis_bottom(lambda r: value),
            check_axis_formula(lambda r: value),
            check_sphere_centres(lambda r, t: value),
            check_fk(lambda r, t: value),
            check_shortest_forearm(lambda r, t: value),
            check_ik_count_choice(value),
            check_collinear_choice(value),
        ]
    assert results == [False] * 8
    assert out.getvalue().count("Not yet:") == 8


@pytest.mark.parametrize("value", JUNK)
@pytest.mark.parametrize("check", FUNCTION_CHECKS, ids=lambda c: c.__name__)
def test_function_checks_never_raise_on_listed_junk(check, value, capsys):
    n_args = {check_ik_arm: 3, check_axis_bottom: 1, check_axis_formula: 1}.get(check, 2)
    assert check(lambda *args: value) is False
    assert check(value) is False
    assert check(lambda *args: (lambda: value)) is False  # a function returning a function
    out = capsys.readouterr().out
    assert out.count("Not yet:") == 3
    assert n_args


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
    assert check_ik_arm(ik_arm, "abb_irb360") is True
    assert check_axis_bottom(axis_bottom, "abb_irb360") is True
    assert check_axis_formula(axis_bottom_formula, "abb_irb360") is True
    assert check_sphere_centres(sphere_centres, "abb_irb360") is True
    assert check_fk(fk_elimination, "abb_irb360") is True
    assert check_shortest_forearm(shortest_forearm, "abb_irb360") is True
    out = capsys.readouterr().out
    assert out.count("Correct:") == 6 and "Not yet" not in out


@pytest.mark.parametrize("robot", [42, "no_such_robot", object()])
def test_checks_say_not_yet_for_a_junk_robot(robot, capsys):
    assert check_ik_arm(ik_arm, robot) is False
    assert check_axis_bottom(axis_bottom, robot) is False
    assert check_axis_formula(axis_bottom_formula, robot) is False
    assert check_sphere_centres(sphere_centres, robot) is False
    assert check_fk(fk_elimination, robot) is False
    assert check_shortest_forearm(shortest_forearm, robot) is False
    assert capsys.readouterr().out.count("Not yet: robot") == 6
