"""The checks of chapter 5 accept the right answers, reject typical wrong ones with a
message, and never raise."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from deltalib import DeltaRobot, fk, jacobian
from deltalib.exercises import check_holding_torque, check_jacobian_fd, check_platform_speed

ROBOTS = [DeltaRobot.preset(name) for name in DeltaRobot.PRESETS]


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
    jac = jacobian(robot, theta)
    return max(np.linalg.norm(jac @ (omega * np.array(s)))
               for s in itertools.product((-1, 1), repeat=3))


# ----------------------------------------------------------------- Jacobian by FD
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_jacobian_fd_accepts_reference(robot, capsys):
    assert check_jacobian_fd(fd_central, robot) is True
    assert "Correct:" in capsys.readouterr().out


def test_jacobian_fd_accepts_forward_differences_with_small_step(capsys):
    def forward(robot, theta, h=1e-7):
        p0 = fk(robot, theta)
        return np.column_stack([(fk(robot, theta + h * e) - p0) / h for e in np.eye(3)])

    assert check_jacobian_fd(forward) is True


@pytest.mark.parametrize(
    ("answer", "phrase"),
    [
        (lambda robot, theta: None, "None"),  # the scaffold's placeholder
        (lambda robot, theta: fd_central(robot, theta).T, "transpose"),
        (lambda robot, theta: -fd_central(robot, theta), "sign"),
        (lambda robot, theta: fd_central(robot, theta) * np.pi / 180, "radians"),
        (lambda robot, theta: np.column_stack(
            [(fk(robot, theta + 1e-2 * e) - fk(robot, theta)) / 1e-2 for e in np.eye(3)]),
         "central differences"),
        (lambda robot, theta: fd_central(robot, theta)[:2], "shape"),
        (lambda robot, theta: np.full((3, 3), np.nan), "NaN"),
        (lambda robot, theta: "J", "numbers"),
        (lambda robot, theta: 1 / 0, "ZeroDivisionError"),
        (np.eye(3), "should be a function"),
    ],
)
def test_jacobian_fd_rejects_wrong_answers(answer, phrase, capsys):
    assert check_jacobian_fd(answer) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and "Hint:" in out
    assert phrase in out


# ----------------------------------------------------------------- holding torque
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_holding_torque_accepts_reference(robot, capsys):
    assert check_holding_torque(holding, robot) is True
    assert "Correct:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("answer", "phrase"),
    [
        (lambda robot, theta, mass: None, "None"),  # the scaffold's placeholder
        (lambda robot, theta, mass: -holding(robot, theta, mass), "sign"),
        (lambda robot, theta, mass: jacobian(robot, theta)
         @ np.array([0, 0, mass * robot.gravity]), "transpose"),
        (lambda robot, theta, mass: holding(robot, theta, 1.0), "mass"),
        (lambda robot, theta, mass: holding(robot, theta, mass) / robot.gravity, "gravity"),
        (lambda robot, theta, mass: np.zeros(4), "shape"),
        (lambda robot, theta: np.zeros(3), "TypeError"),  # forgot an argument
    ],
)
def test_holding_torque_rejects_wrong_answers(answer, phrase, capsys):
    assert check_holding_torque(answer) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and "Hint:" in out
    assert phrase in out


# ----------------------------------------------------------------- platform speed
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_platform_speed_accepts_reference(robot, capsys):
    theta = np.radians([10.0, 30.0, 50.0])
    assert check_platform_speed(fastest(robot, theta, 3.0), robot, theta, 3.0) is True
    assert "Correct:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("wrong", "phrase"),
    [
        (lambda robot, theta, w: None, "None"),  # the scaffold's placeholder
        (lambda robot, theta, w: 1e3 * fastest(robot, theta, w), "mm/s"),
        (lambda robot, theta, w: w * np.max(np.linalg.norm(jacobian(robot, theta), axis=0)),
         "only one motor"),
        (lambda robot, theta, w: w * np.linalg.norm(jacobian(robot, theta), 2), "corners"),
        (lambda robot, theta, w: jacobian(robot, theta) @ np.full(3, w), "one finite number"),
        (lambda robot, theta, w: float("nan"), "finite"),
        (lambda robot, theta, w: "fast", "one finite number"),
        (lambda robot, theta, w: 0.5 * fastest(robot, theta, w), "expected"),
    ],
)
def test_platform_speed_rejects_wrong_answers(wrong, phrase, capsys):
    robot = DeltaRobot()
    theta = np.radians([10.0, 30.0, 50.0])
    assert check_platform_speed(wrong(robot, theta, 2.0), robot, theta, 2.0) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and "Hint:" in out
    assert phrase in out


# ----------------------------------------------------------------- a preset name as robot
def test_checks_take_a_preset_name_like_the_robot(capsys):
    robot = DeltaRobot.preset("abb_irb360")
    theta = np.radians([10.0, 30.0, 50.0])
    assert check_jacobian_fd(fd_central, "abb_irb360") is True
    assert check_holding_torque(holding, "abb_irb360") is True
    assert check_platform_speed(fastest(robot, theta, 3.0), "abb_irb360", theta, 3.0) is True
    out = capsys.readouterr().out
    assert out.count("Correct:") == 3 and "Not yet" not in out


@pytest.mark.parametrize("robot", [42, "no_such_robot", object()])
def test_checks_say_not_yet_for_a_junk_robot(robot, capsys):
    theta = np.radians([10.0, 30.0, 50.0])
    assert check_jacobian_fd(fd_central, robot) is False
    assert check_holding_torque(holding, robot) is False
    assert check_platform_speed(1.0, robot, theta, 3.0) is False
    assert capsys.readouterr().out.count("Not yet: robot") == 3
