"""The checks of chapters 6 and 7 accept the reference answers and explain wrong ones."""

from __future__ import annotations

import numpy as np
import pytest

from deltalib import DeltaRobot, jacobian
from deltalib.dynamics import gravity_torque, mass_matrix, potential_energy
from deltalib.exercises import (
    check_gravity_torque,
    check_mass_matrix,
    check_operating_torque,
    check_state_matrix,
)

ROBOTS = [DeltaRobot(), DeltaRobot.abb_irb360(), DeltaRobot().with_payload(0.7)]


# ---------------------------------------------------------------- reference answers
def ref_gravity(robot, theta):
    h = 1e-6
    grad = np.zeros(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        v_plus, v_minus = potential_energy(robot, theta + e), potential_energy(robot, theta - e)
        grad[i] = (v_plus - v_minus) / (2 * h)
    return grad


def ref_mass(robot, theta):
    m_e = robot.elbow_mass + robot.forearm_mass_split * robot.forearm_mass
    m_p = (robot.platform_mass + robot.payload
           + 3 * (1 - robot.forearm_mass_split) * robot.forearm_mass)
    i_arm = robot.upper_arm_joint_inertia + robot.motor_inertia + m_e * robot.upper_arm**2
    jac = jacobian(robot, theta)
    return i_arm * np.eye(3) + m_p * jac.T @ jac


def ref_torque(robot, theta):
    g = robot.gravity
    m_e = robot.elbow_mass + robot.forearm_mass_split * robot.forearm_mass
    m_p = robot.moving_platform_mass + 3 * (1 - robot.forearm_mass_split) * robot.forearm_mass
    arm = -g * (robot.upper_arm_mass * robot.upper_arm_com + m_e) * robot.upper_arm
    return arm * np.cos(theta) + m_p * g * jacobian(robot, theta)[2, :]


def ref_state_matrix(robot, theta0):
    h = 1e-6
    dg = np.column_stack([
        (gravity_torque(robot, theta0 + h * e) - gravity_torque(robot, theta0 - h * e)) / (2 * h)
        for e in np.eye(3)
    ])
    k = -np.linalg.solve(mass_matrix(robot, theta0), dg)
    z, eye = np.zeros((3, 3)), np.eye(3)
    return np.block([[z, eye], [k, z]])


def _rejected(result, capsys, *words):
    out = capsys.readouterr().out
    assert result is False, out
    assert "Not yet:" in out and "Hint:" in out, out
    for w in words:
        assert w in out, out


# ---------------------------------------------------------------- chapter 6
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_gravity_accepts_reference(robot, capsys):
    assert check_gravity_torque(ref_gravity, robot) is True
    assert "Correct:" in capsys.readouterr().out
    assert check_gravity_torque(gravity_torque, robot) is True


@pytest.mark.parametrize(
    "answer, words",
    [
        (lambda r, t: np.zeros(3), ["zero"]),  # the scaffold
        (lambda r, t: -gravity_torque(r, t), ["wrong sign"]),
        (lambda r, t: ref_torque(r, t) - (r.platform_mass + r.payload + 3 * (
            1 - r.forearm_mass_split) * r.forearm_mass) * r.gravity * jacobian(r, t)[2],
         ["not the platform"]),
        (lambda r, t: np.array([(potential_energy(r, t + 0.05 * e) - potential_energy(r, t))
                                / 0.05 for e in np.eye(3)]), ["central differences"]),
        (lambda r, t: gravity_torque(r, t)[:2], ["shape"]),
        (lambda r, t: None, ["None"]),
        (lambda r, t: 1 / 0, ["ZeroDivisionError"]),
        (lambda r, t: np.full(3, np.nan), ["NaN"]),
        (lambda r, t: "torque", ["numbers"]),
        ("not a function", ["should be a function"]),
    ],
)
def test_gravity_rejects_wrong_answers(answer, words, capsys):
    _rejected(check_gravity_torque(answer, DeltaRobot()), capsys, *words)


def test_gravity_detects_missing_payload(capsys):
    def no_payload(r, t):
        return gravity_torque(r.with_payload(0.0), t)

    assert check_gravity_torque(no_payload, DeltaRobot()) is False
    assert "payload" in capsys.readouterr().out


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_mass_accepts_reference(robot, capsys):
    assert check_mass_matrix(ref_mass, robot) is True
    assert "Correct:" in capsys.readouterr().out


def _mp(r):
    return r.moving_platform_mass + 3 * (1 - r.forearm_mass_split) * r.forearm_mass


def _ia(r):
    return (r.upper_arm_joint_inertia + r.motor_inertia
            + (r.elbow_mass + r.forearm_mass_split * r.forearm_mass) * r.upper_arm**2)


@pytest.mark.parametrize(
    "answer, words",
    [
        (lambda r, t: None, ["None"]),  # the scaffold
        (lambda r, t: _ia(r) * np.eye(3) + _mp(r) * jacobian(r, t) @ jacobian(r, t).T,
         ["J J^T"]),
        (lambda r, t: ref_mass(r, t) - r.motor_inertia * np.eye(3), ["motor inertia"]),
        (lambda r, t: ref_mass(r, t) - r.elbow_mass * r.upper_arm**2 * np.eye(3)
         - r.forearm_mass_split * r.forearm_mass * r.upper_arm**2 * np.eye(3), ["elbow"]),
        (lambda r, t: _ia(r) * np.eye(3) + r.moving_platform_mass * jacobian(r, t).T
         @ jacobian(r, t), ["forearms' share"]),
        (lambda r, t: ref_mass(r.with_payload(0.0), t), ["payload"]),
        (lambda r, t: np.eye(3), ["expected"]),
        (lambda r, t: np.eye(2), ["shape"]),
        (lambda r, t: [[1, 2], "x"], ["numbers"]),
        (lambda r, t: r.nonexistent, ["AttributeError"]),
    ],
)
def test_mass_rejects_wrong_answers(answer, words, capsys):
    _rejected(check_mass_matrix(answer, DeltaRobot()), capsys, *words)


def test_checks_reject_a_non_robot(capsys):
    for check in (check_gravity_torque, check_mass_matrix, check_state_matrix):
        _rejected(check(ref_mass, 42), capsys, "DeltaRobot")
        _rejected(check(ref_mass, "book default robot"), capsys, "DeltaRobot", "preset")


# ---------------------------------------------------------------- chapter 7
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_torque_accepts_reference(robot, capsys):
    assert check_operating_torque(ref_torque, robot) is True
    assert "Correct:" in capsys.readouterr().out
    theta0 = np.radians([20.0, 35.0, 10.0])
    assert check_operating_torque(ref_torque(robot, theta0), robot, theta0) is True
    assert "Correct:" in capsys.readouterr().out


@pytest.mark.parametrize(
    "answer, words",
    [
        (lambda r, t: np.zeros(3), ["zero"]),
        (lambda r, t: -ref_torque(r, t), ["wrong sign"]),
        (lambda r, t: ref_torque(r, t) - _mp(r) * r.gravity * jacobian(r, t)[2],
         ["not the platform"]),
        (lambda r, t: _mp(r) * r.gravity * jacobian(r, t)[2], ["not the arms"]),
        (lambda r, t: ref_torque(r, t) - _mp(r) * r.gravity * (
            jacobian(r, t)[2] - jacobian(r, t)[:, 2]), ["column"]),
        (lambda r, t: ref_torque(r, t) - 3 * (1 - r.forearm_mass_split) * r.forearm_mass
         * r.gravity * jacobian(r, t)[2], ["forearms' share"]),
        (lambda r, t: np.degrees(ref_torque(r, t)), ["180/pi"]),
        (lambda r, t: ref_torque(r, t) * 1.01, ["expected"]),
        (lambda r, t: None, ["None"]),
        (lambda r, t: [1, 2], ["shape"]),
        (lambda r, t: {}["x"], ["KeyError"]),
    ],
)
def test_torque_rejects_wrong_functions(answer, words, capsys):
    _rejected(check_operating_torque(answer, DeltaRobot()), capsys, *words)


def test_torque_rejects_wrong_values(capsys):
    robot = DeltaRobot()
    theta0 = np.radians([20.0, 35.0, 10.0])
    tau0 = ref_torque(robot, theta0)
    _rejected(check_operating_torque(None, robot, theta0), capsys, "None")
    _rejected(check_operating_torque(-tau0, robot, theta0), capsys, "wrong sign")
    _rejected(check_operating_torque(tau0, robot), capsys, "theta0")
    _rejected(check_operating_torque(tau0, robot, [0.1, np.nan, 0]), capsys, "theta0")
    _rejected(check_operating_torque(tau0, robot, [0.0, 0.0, 3.1]), capsys, "not valid")
    _rejected(check_operating_torque("abc", robot, theta0), capsys, "numbers")


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_state_matrix_accepts_reference(robot, capsys):
    assert check_state_matrix(ref_state_matrix, robot) is True
    assert "Correct:" in capsys.readouterr().out


def _blocks(r, t, which):
    m = mass_matrix(r, t)
    a = ref_state_matrix(r, t)
    dg = -m @ a[3:, :3]
    z, eye = np.zeros((3, 3)), np.eye(3)
    minv = np.linalg.inv(m)
    return {
        "sign": np.block([[z, eye], [minv @ dg, z]]),
        "M": np.block([[z, eye], [-m @ dg, z]]),
        "order": np.block([[z, eye], [-dg @ minv, z]]),
        "noinv": np.block([[z, eye], [-dg, z]]),
        "noI": np.block([[z, z], [-minv @ dg, z]]),
        "swap": np.block([[eye, z], [z, -minv @ dg]]),
    }[which]


@pytest.mark.parametrize(
    "answer, words",
    [
        (lambda r, t: np.zeros((6, 6)), ["all zeros"]),  # the scaffold
        (lambda r, t: _blocks(r, t, "sign"), ["wrong sign"]),
        (lambda r, t: _blocks(r, t, "M"), ["instead of M^-1"]),
        (lambda r, t: _blocks(r, t, "order"), ["wrong order"]),
        (lambda r, t: _blocks(r, t, "noinv"), ["inverse mass"]),
        (lambda r, t: _blocks(r, t, "noI"), ["identity"]),
        (lambda r, t: _blocks(r, t, "swap"), ["wrong places"]),
        (lambda r, t: np.eye(6), ["expected"]),
        (lambda r, t: np.eye(3), ["shape"]),
        (lambda r, t: None, ["None"]),
        (lambda r, t: np.linalg.inv(np.zeros((3, 3))), ["LinAlgError"]),
    ],
)
def test_state_matrix_rejects_wrong_answers(answer, words, capsys):
    _rejected(check_state_matrix(answer, DeltaRobot()), capsys, *words)
