"""The checks of chapter 5 accept the right answers, reject typical wrong ones with a
message and its hint, never raise on junk, and never print a passing value."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib import DeltaRobot, fk, ik, jacobian
from deltalib.exercises import (
    STRETCHED_ARM_OPTIONS,
    check_holding_torque,
    check_jacobian_fd,
    check_platform_speed,
    check_stretched_arm_choice,
)
from deltalib.exercises.ch05_velocity import _speed_cases, _test_poses

ROBOTS = [DeltaRobot.preset(name) for name in DeltaRobot.PRESETS]
JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


def fd_central(robot, theta, h=1e-6):
    """Reference answer: central differences, one column per joint."""
    jac = np.zeros((3, 3))
    for j in range(3):
        step = np.zeros(3)
        step[j] = h
        jac[:, j] = (fk(robot, theta + step) - fk(robot, theta - step)) / (2 * h)
    return jac


def holding(robot, theta, mass):
    """Reference answer: tau = J^T f with f pushing up."""
    return jacobian(robot, theta).T @ np.array([0.0, 0.0, mass * robot.gravity])


def fastest(robot, theta, omega):
    """Reference answer: the largest speed over the 8 corners of the cube."""
    jac = jacobian(robot, theta)
    return max(float(np.linalg.norm(jac @ (omega * np.array(s))))
               for s in itertools.product((-1, 1), repeat=3))


# ----------------------------------------------------------------- Jacobian by FD
def _jacobian_values(robot=None):
    robot = robot or DeltaRobot()
    return np.concatenate([jacobian(robot, th).ravel() for th in _test_poses(robot, 4, 5)])


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_jacobian_fd_accepts_reference(robot, capsys):
    assert_accepted(check_jacobian_fd(fd_central, robot), capsys)


def test_jacobian_fd_accepts_forward_differences_with_small_step(capsys):
    def forward(robot, theta, h=1e-7):
        p0 = fk(robot, theta)
        return np.column_stack([(fk(robot, theta + h * e) - p0) / h for e in np.eye(3)])

    assert_accepted(check_jacobian_fd(forward), capsys)


@pytest.mark.parametrize(
    ("answer", "phrase"),
    [
        (lambda robot, theta: None, "None"),  # the scaffold's placeholder
        (lambda robot, theta: fd_central(robot, theta).T, "transpose"),
        (lambda robot, theta: -fd_central(robot, theta), "wrong sign"),
        (lambda robot, theta: fd_central(robot, theta) * np.pi / 180, "per degree"),
        (lambda robot, theta: fd_central(robot, theta) * 1e3, "mm/rad"),
        (lambda robot, theta: np.column_stack(
            [(fk(robot, theta + 1e-2 * e) - fk(robot, theta)) / 1e-2 for e in np.eye(3)]),
         "not accurate enough"),
        (lambda robot, theta: fd_central(robot, theta)[:, ::-1], "column"),
        (lambda robot, theta: fd_central(robot, theta)[:2], "shape"),
        (lambda robot, theta: np.full((3, 3), np.nan), "NaN"),
        (lambda robot, theta: "J", "numbers"),
        (lambda robot, theta: 1 / 0, "ZeroDivisionError"),
        (np.eye(3), "should be a function"),
    ],
)
def test_jacobian_fd_rejects_wrong_answers(answer, phrase, capsys):
    out = assert_rejected(check_jacobian_fd(answer), capsys, phrase)
    _assert_no_passing_value(out, _jacobian_values())


def test_jacobian_fd_close_miss_states_the_tolerance(capsys):
    out = assert_rejected(check_jacobian_fd(lambda r, t: fd_central(r, t) + 5e-6), capsys,
                          "allows 1e-6 m/rad")
    assert "about 5e-06" in out


def test_jacobian_fd_hint_levels_differ(capsys):
    check_jacobian_fd(lambda r, t: fd_central(r, t).T)
    short = capsys.readouterr().out
    check_jacobian_fd(lambda r, t: fd_central(r, t).T, hint=2)
    assert capsys.readouterr().out != short


# ----------------------------------------------------------------- holding torque
def _holding_values():
    robot = DeltaRobot()
    return np.concatenate([holding(robot, th, m) for th, m in
                           zip(_test_poses(robot, 3, 11), (0.5, 2.0, 1.25), strict=True)])


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_holding_torque_accepts_reference(robot, capsys):
    assert_accepted(check_holding_torque(holding, robot), capsys)


@pytest.mark.parametrize(
    ("answer", "phrase"),
    [
        (lambda robot, theta, mass: None, "None"),  # the scaffold's placeholder
        (lambda robot, theta, mass: -holding(robot, theta, mass), "wrong sign"),
        (lambda robot, theta, mass: jacobian(robot, theta)
         @ np.array([0, 0, mass * robot.gravity]), "J^T"),
        (lambda robot, theta, mass: holding(robot, theta, 1.0), "mass"),
        (lambda robot, theta, mass: holding(robot, theta, mass) / robot.gravity, "kg m"),
        (lambda robot, theta, mass: 1.1 * holding(robot, theta, mass), "do not hold"),
        (lambda robot, theta, mass: np.zeros(4), "shape"),
        (lambda robot, theta: np.zeros(3), "TypeError"),  # forgot an argument
    ],
)
def test_holding_torque_rejects_wrong_answers(answer, phrase, capsys):
    out = assert_rejected(check_holding_torque(answer), capsys, phrase)
    _assert_no_passing_value(out, _holding_values())


def test_holding_torque_hint_levels_differ(capsys):
    check_holding_torque(lambda r, t, m: -holding(r, t, m))
    short = capsys.readouterr().out
    check_holding_torque(lambda r, t, m: -holding(r, t, m), hint=2)
    assert capsys.readouterr().out != short


# ----------------------------------------------------------------- the stretched arm
def test_stretched_arm_right_option_accepted(capsys):
    assert_accepted(check_stretched_arm_choice("b"), capsys)
    assert_accepted(check_stretched_arm_choice(" B "), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "type II"), ("c", "same singular values"), ("d", "factor kappa")])
def test_stretched_arm_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_stretched_arm_choice(letter), capsys, words, f"({letter})")
    check_stretched_arm_choice(letter, hint=2)
    assert capsys.readouterr().out != ""


@pytest.mark.parametrize("junk", JUNK + ["", "e", ["b"]])
def test_stretched_arm_junk_rejected(junk, capsys):
    assert_rejected(check_stretched_arm_choice(junk), capsys, "letters")


def test_stretched_arm_answer_is_what_the_svd_says():
    """The option graded right is true: towards a type I pose (arm 1 stretched) the
    torque per newton along the slow direction, |J^T u_min| = sigma_min, goes to zero."""
    robot = DeltaRobot()
    u1, t1 = robot.arm_directions[0], np.radians(100.0)
    costs = []
    for gap in (1e-2, 1e-4, 1e-6):
        p = ((robot.base_radius - robot.platform_radius) * u1 + (1 - gap)
             * (robot.upper_arm + robot.forearm) * (np.cos(t1) * u1 - np.sin(t1) * np.eye(3)[2]))
        jac = jacobian(robot, ik(robot, p, check_limits=False))
        u, s, _ = np.linalg.svd(jac)
        torques = [np.linalg.norm(jac.T @ u[:, k]) for k in range(3)]
        assert torques[2] == pytest.approx(s[-1]) and torques[2] == pytest.approx(min(torques))
        costs.append(torques[2])
    assert costs[0] > costs[1] > costs[2] and costs[2] < 0.05 * costs[0]
    assert sorted(STRETCHED_ARM_OPTIONS) == ["a", "b", "c", "d"]


# ----------------------------------------------------------------- platform speed
def _speed_values(robot=None):
    return [fastest(r, th, w) for r, th, w in _speed_cases(robot or DeltaRobot())]


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_platform_speed_accepts_reference(robot, capsys):
    assert_accepted(check_platform_speed(fastest, robot), capsys)


def test_platform_speed_cases_cover_other_robots_and_speeds():
    cases = _speed_cases(DeltaRobot())
    assert len({r.name for r, _, _ in cases}) == len(DeltaRobot.PRESETS)
    assert len({w for _, _, w in cases}) >= 3


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_platform_speed_hard_coded_number_does_not_pass(robot, capsys):
    for value in _speed_values(robot):
        out = assert_rejected(check_platform_speed(value, robot), capsys, "function")
        _assert_no_passing_value(out, _speed_values(robot))
    # nor a function returning one right number for every case
    value = _speed_values(robot)[0]
    assert_rejected(check_platform_speed(lambda r, t, w: value, robot), capsys)


@pytest.mark.parametrize(
    ("wrong", "phrase"),
    [
        (lambda robot, theta, w: None, "None"),  # the scaffold's placeholder
        (lambda robot, theta, w: 1e3 * fastest(robot, theta, w), "mm/s"),
        (lambda robot, theta, w: w * np.max(np.linalg.norm(jacobian(robot, theta), axis=0)),
         "one motor"),
        (lambda robot, theta, w: w * np.linalg.norm(jacobian(robot, theta), 2),
         "singular value"),
        (lambda robot, theta, w: fastest(robot, theta, 1.0), "scale with omega"),
        (lambda robot, theta, w: jacobian(robot, theta) @ np.full(3, w), "one finite number"),
        (lambda robot, theta, w: 1.01 * fastest(robot, theta, w), "allows 0.1 %"),
        (lambda robot, theta, w: float("nan"), "finite"),
        (lambda robot, theta, w: "fast", "one finite number"),
        (lambda robot, theta, w: 0.5 * fastest(robot, theta, w), "too low"),
    ],
)
def test_platform_speed_rejects_wrong_answers(wrong, phrase, capsys):
    out = assert_rejected(check_platform_speed(wrong), capsys, phrase)
    _assert_no_passing_value(out, _speed_values())


def test_platform_speed_close_miss_gives_size_not_value(capsys):
    assert_rejected(check_platform_speed(lambda r, t, w: 1.01 * fastest(r, t, w)),
                    capsys, "too high by about 1 %")


def test_platform_speed_hint_levels_differ(capsys):
    def ball(robot, theta, w):
        return w * np.linalg.norm(jacobian(robot, theta), 2)

    check_platform_speed(ball)
    short = capsys.readouterr().out
    check_platform_speed(ball, hint=2)
    assert capsys.readouterr().out != short


# ----------------------------------------------------------------- junk never raises
@pytest.mark.parametrize("junk", JUNK)
@pytest.mark.parametrize("check", [check_jacobian_fd, check_holding_torque,
                                   check_platform_speed])
def test_junk_never_raises(check, junk, capsys):
    assert check(junk) is False
    assert check(lambda *args: junk) is False
    out = capsys.readouterr().out
    assert out.count("Not yet:") == 2


# ----------------------------------------------------------------- a preset name as robot
def test_checks_take_a_preset_name_like_the_robot(capsys):
    assert check_jacobian_fd(fd_central, "abb_irb360") is True
    assert check_holding_torque(holding, "abb_irb360") is True
    assert check_platform_speed(fastest, "abb_irb360") is True
    out = capsys.readouterr().out
    assert out.count("Correct:") == 3 and "Not yet" not in out


@pytest.mark.parametrize("robot", [42, "no_such_robot", object()])
def test_checks_say_not_yet_for_a_junk_robot(robot, capsys):
    assert check_jacobian_fd(fd_central, robot) is False
    assert check_holding_torque(holding, robot) is False
    assert check_platform_speed(fastest, robot) is False
    assert capsys.readouterr().out.count("Not yet: robot") == 3
