"""The exercise checks of chapter 14 accept the reference answers, reject typical wrong
ones with their hint, never raise on junk, and never print a passing value."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

import deltalib as dl
from deltalib.exercises.ch14_tracking import (
    _ERROR_CASES,
    LAG_OPTIONS,
    _error_case,
    _speed_cases,
    check_cartesian_error,
    check_lag_choice,
    check_path_in_workspace,
    check_peak_joint_speed,
    check_time_scaling,
)
from deltalib.kinematics import reachable
from deltalib.robot_mpc import joint_trajectory
from deltalib.tracking import peak_joint_speed, standard_cycle
from deltalib.trajectory import joint_reference

ROBOTS = [dl.DeltaRobot(), dl.DeltaRobot.abb_irb360()]
JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)}


def _assert_no_passing_value(out, values, rel=1e-2):
    """No number printed is within ``rel`` of one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= rel * abs(v)), (p, v, out)


# ----------------------------------------------------------------- references
def reference_error(robot, theta, p_ref):
    return 1e3 * np.linalg.norm(dl.fk(robot, theta) - p_ref, axis=1)


def reference_in_workspace(robot, path, margin):
    t = np.linspace(0.0, path.duration, 400)
    p = path.position(t)
    offsets = np.vstack([np.zeros(3), margin * np.eye(3), -margin * np.eye(3)])
    pts = (p[:, None, :] + offsets[None]).reshape(-1, 3)
    return bool(np.all(reachable(robot, pts)))


def reference_speed(robot, path):
    t = np.linspace(0.0, path.duration, 4001)
    _, theta_dot = joint_reference(robot, path, t, derivatives=True)
    return float(np.degrees(np.abs(theta_dot).max()))


# ------------------------------------------------------------ cartesian error
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_cartesian_error_accepts_the_reference(robot, capsys):
    assert_accepted(check_cartesian_error(reference_error, robot), capsys)


@pytest.mark.parametrize("wrong, fragments", [
    (lambda r, th, p: np.linalg.norm(dl.fk(r, th) - p, axis=1), ("in m, not mm",)),
    (lambda r, th, p: 1e3 * (dl.fk(r, th) - p), ("one error per axis",)),
    (lambda r, th, p: 1e6 * np.sum((dl.fk(r, th) - p) ** 2, axis=1), ("squared",)),
    (lambda r, th, p: float(np.max(1e3 * np.linalg.norm(dl.fk(r, th) - p, axis=1))),
     ("one number",)),
    (lambda r, th, p: 1e3 * np.linalg.norm(dl.fk(r, th), axis=1), ("wrong at sample",)),
    (lambda r, th, p: 1.001 * reference_error(r, th, p), ("the check allows",)),
    (lambda r, th, p: None, ("None",)),
    (lambda r, th, p: 1 / 0, ("ZeroDivisionError",)),
    (lambda r, th, p: np.full(len(th), np.nan), ("NaN",)),
    (lambda r, th, p: "error", ("numbers",)),
    (lambda r, th, p: np.ones(5), ("shape",)),
], ids=["metres", "per-axis", "squared", "max-only", "no-reference", "close", "none",
        "raises", "nan", "string", "shape"])
def test_cartesian_error_rejects_wrong_answers(wrong, fragments, capsys):
    out = assert_rejected(check_cartesian_error(wrong), capsys, *fragments)
    passing = np.concatenate([_error_case(dl.DeltaRobot(), n, seed)[2] for n, seed in _ERROR_CASES])
    _assert_no_passing_value(out, passing, rel=1e-4)


def test_cartesian_error_hard_coded_value_fails(capsys):
    """The right errors of the first set of poses, returned whatever the input, fail."""
    value = _error_case(dl.DeltaRobot())[2]
    assert_rejected(check_cartesian_error(lambda r, th, p: value), capsys, "shape")


@pytest.mark.parametrize("junk", JUNK)
def test_cartesian_error_junk_never_raises(junk, capsys):
    assert check_cartesian_error(lambda r, th, p: junk) is False
    assert check_cartesian_error(junk) is False
    capsys.readouterr()


def test_cartesian_error_hint_levels_differ(capsys):
    wrong = lambda r, th, p: 1e3 * np.linalg.norm(dl.fk(r, th), axis=1)  # noqa: E731
    check_cartesian_error(wrong)
    short = capsys.readouterr().out
    check_cartesian_error(wrong, hint=2)
    assert capsys.readouterr().out != short


def test_cartesian_error_rejects_a_bad_robot(capsys):
    assert_rejected(check_cartesian_error(reference_error, robot="robot"), capsys, "DeltaRobot")


# ---------------------------------------------------------- peak joint speed
def _speed_values(robot=ROBOTS[0]):
    path = standard_cycle(robot)
    return [math.degrees(peak_joint_speed(r, p)) for _, r, p in _speed_cases(robot, path)]


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_peak_joint_speed_accepts_the_reference(robot, capsys):
    assert_accepted(check_peak_joint_speed(reference_speed, robot, standard_cycle(robot)),
                    capsys)
    assert_accepted(check_peak_joint_speed(reference_speed, robot), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda r, p: math.radians(reference_speed(r, p)), "rad/s"),
    (lambda r, p: -reference_speed(r, p), "sign"),
    (lambda r, p: float(np.linalg.norm(p.evaluate(np.linspace(0, p.duration, 2001))[1],
                                       axis=1).max()), "platform's peak speed"),
    (lambda r, p: 0.8 * reference_speed(r, p), "the check allows"),
    (lambda r, p: None, "None"),
    (lambda r, p: "fast", "one number"),
    (lambda r, p: [1.0, 2.0], "one number"),
    (lambda r, p: float("nan"), "one number"),
    (lambda r, p: 1 / 0, "ZeroDivisionError"),
])
def test_peak_joint_speed_rejects_wrong_answers(wrong, words, capsys):
    robot = ROBOTS[0]
    out = assert_rejected(check_peak_joint_speed(wrong, robot, standard_cycle(robot)), capsys,
                          words)
    _assert_no_passing_value(out, _speed_values())


def test_peak_joint_speed_hard_coded_number_fails(capsys):
    """The right number of the notebook's cycle passes neither as a value nor as a constant."""
    robot = ROBOTS[0]
    path = standard_cycle(robot)
    right = reference_speed(robot, path)
    out = assert_rejected(check_peak_joint_speed(right, robot, path), capsys, "give a function")
    _assert_no_passing_value(out, _speed_values())
    out = assert_rejected(check_peak_joint_speed(lambda r, p: right, robot, path), capsys)
    _assert_no_passing_value(out, _speed_values())


def test_peak_joint_speed_bad_arguments(capsys):
    assert_rejected(check_peak_joint_speed(reference_speed, ROBOTS[0], "path"), capsys,
                    "CartesianPath")
    assert_rejected(check_peak_joint_speed(reference_speed, "robot"), capsys, "DeltaRobot")


def test_peak_joint_speed_of_an_unreachable_path_is_feedback(capsys):
    robot = ROBOTS[0]
    path = standard_cycle(robot, across=3.0)
    assert_rejected(check_peak_joint_speed(reference_speed, robot, path), capsys,
                    "not reachable")


@pytest.mark.parametrize("junk", JUNK)
def test_peak_joint_speed_junk_never_raises(junk, capsys):
    assert check_peak_joint_speed(lambda r, p: junk) is False
    assert check_peak_joint_speed(junk) is False
    capsys.readouterr()


def test_peak_joint_speed_hint_levels_differ(capsys):
    check_peak_joint_speed(lambda r, p: 0.8 * reference_speed(r, p))
    short = capsys.readouterr().out
    check_peak_joint_speed(lambda r, p: 0.8 * reference_speed(r, p), hint=2)
    assert capsys.readouterr().out != short


# --------------------------------------------------------------- time scaling
def test_time_scaling_is_true():
    """The facts the check grades: halving the time doubles speeds, quadruples accelerations."""
    robot = ROBOTS[0]
    slow, fast = standard_cycle(robot, move_time=0.5), standard_cycle(robot, move_time=0.25)
    assert peak_joint_speed(robot, fast) / peak_joint_speed(robot, slow) == pytest.approx(2.0,
                                                                                        rel=1e-3)
    acc = [np.abs(joint_trajectory(robot, p).samples(1e-3)[3]).max() for p in (slow, fast)]
    assert acc[1] / acc[0] == pytest.approx(4.0, rel=2e-2)


def test_time_scaling_accepts_the_right_prediction(capsys):
    assert_accepted(check_time_scaling(2, 4), capsys)
    assert_accepted(check_time_scaling(2.0, 4.01), capsys)


@pytest.mark.parametrize("speed, acc, words", [
    (0.5, 0.25, "inverted"), (1, 1, "nothing changes"), (4, 16, "second derivative"),
    (3, 4, "not right"), (2, 2, "one more time derivative"), (2, 0.25, "inverted"),
    (2, 8, "too many"), (2, 5, "not right"), ("two", 4, "one number"), (2, None, "one number"),
])
def test_time_scaling_wrong_predictions_rejected(speed, acc, words, capsys):
    out = assert_rejected(check_time_scaling(speed, acc), capsys, words)
    _assert_no_passing_value(out, [2.0, 4.0], rel=1e-2)


def test_time_scaling_hint_levels_differ(capsys):
    check_time_scaling(1, 1)
    short = capsys.readouterr().out
    check_time_scaling(1, 1, hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_time_scaling_junk_never_raises(junk, capsys):
    assert check_time_scaling(junk, junk) is False
    assert check_time_scaling(2, junk) is False
    capsys.readouterr()


# --------------------------------------------------------------- choice
def test_lag_choice_right_option_accepted(capsys):
    assert_accepted(check_lag_choice("b"), capsys)
    assert_accepted(check_lag_choice(" B "), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "Gamma(y)"), ("c", "ltv kind"), ("d", "nominal robot")])
def test_lag_choice_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_lag_choice(letter), capsys, words, f"({letter})")


def test_lag_choice_hint_levels_differ(capsys):
    check_lag_choice("c")
    short = capsys.readouterr().out
    check_lag_choice("c", hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", ["", "e", *JUNK, ["b"]])
def test_lag_choice_junk_rejected(junk, capsys):
    assert_rejected(check_lag_choice(junk), capsys, "letters")


def test_lag_options_are_four():
    assert sorted(LAG_OPTIONS) == ["a", "b", "c", "d"]


# --------------------------------------------------------- path in workspace
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_path_in_workspace_accepts_the_reference(robot, capsys):
    assert_accepted(check_path_in_workspace(reference_in_workspace, robot), capsys)


def test_path_in_workspace_rejects_wrong_answers(capsys):
    def no_margin(robot, path, margin):
        return reference_in_workspace(robot, path, 0.0)

    def endpoints_only(robot, path, margin):
        return bool(np.all(reachable(robot, path.waypoints)))

    def per_point(robot, path, margin):
        return reachable(robot, path.position(np.linspace(0, path.duration, 50)))

    assert_rejected(check_path_in_workspace(no_margin), capsys, "30 mm", "expected False")
    assert_rejected(check_path_in_workspace(endpoints_only), capsys, "expected")
    assert_rejected(check_path_in_workspace(per_point), capsys, "np.all")
    assert_rejected(check_path_in_workspace(lambda r, p, m: None), capsys, "None")
    assert_rejected(check_path_in_workspace(lambda r, p, m: True), capsys, "expected False")
    assert_rejected(check_path_in_workspace(lambda r, p, m: [][1]), capsys, "IndexError")


@pytest.mark.parametrize("junk", JUNK)
def test_path_in_workspace_junk_never_raises(junk, capsys):
    check_path_in_workspace(lambda r, p, m: junk)
    assert check_path_in_workspace(junk) is False
    capsys.readouterr()


def test_path_in_workspace_hint_levels_differ(capsys):
    check_path_in_workspace(lambda r, p, m: None)
    short = capsys.readouterr().out
    check_path_in_workspace(lambda r, p, m: None, hint=2)
    assert capsys.readouterr().out != short
