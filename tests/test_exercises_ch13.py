"""The checks of chapter 13 accept the reference answers, reject typical wrong ones with
their hint, never raise on junk, and never print a passing value."""

from __future__ import annotations

import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib import DeltaRobot, jacobian
from deltalib.dynamics import gravity_stiffness, gravity_torque
from deltalib.exercises import (
    DOUBLE_INTEGRATOR_OPTIONS,
    check_double_integrator_choice,
    check_gravity_feedforward,
    check_holding_torque_payload,
    check_model_error,
)
from deltalib.exercises.ch13_nonlinear import _model_error_cases, _payload_cases
from deltalib.robot_mpc import design_pose

JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]
ROBOT = DeltaRobot()


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


# ---------------------------------------------------------------- reference answers
def ref_compensation(robot, y, u_mpc):
    return gravity_torque(robot, y) + u_mpc


def ref_model_error(robot, theta0, theta):
    return (gravity_torque(robot, theta0) + gravity_stiffness(robot, theta0) @ (theta - theta0)
            - gravity_torque(robot, theta))


def ref_extra(robot, theta, m):
    return m * robot.gravity * jacobian(robot, theta)[2]


def _compensation_values():
    rng = np.random.default_rng(13)
    from deltalib.exercises.ch13_nonlinear import _poses
    return [gravity_torque(ROBOT, th) + rng.uniform(-1.0, 1.0, 3) for th in _poses(ROBOT)]


# ---------------------------------------------------------------- gravity compensation
@pytest.mark.parametrize("robot", [None, DeltaRobot.abb_irb360()])
def test_gravity_feedforward_accepts_the_reference(robot, capsys):
    assert_accepted(check_gravity_feedforward(ref_compensation, robot), capsys)


@pytest.mark.parametrize(
    ("func", "message"),
    [
        (lambda robot, y, u: None, "is None"),
        (lambda robot, y, u: u, "the MPC's torque alone"),
        (lambda robot, y, u: gravity_torque(robot, y), "the gravity torque alone"),
        (lambda robot, y, u: u - gravity_torque(robot, y), "subtracts the gravity torque"),
        (lambda robot, y, u: gravity_torque(robot, design_pose(robot)) + u,
         "holding torque of the design pose"),
        (lambda robot, y, u: 1.001 * (gravity_torque(robot, y) + u), "the check allows"),
        (lambda robot, y, u: 1 / 0, "raised ZeroDivisionError"),
        (lambda robot, y, u: np.zeros(2), "has shape"),
        (lambda robot, y, u: np.full(3, np.nan), "NaN"),
        (42, "should be a function"),
    ],
)
def test_gravity_feedforward_rejects_wrong_answers(func, message, capsys):
    out = assert_rejected(check_gravity_feedforward(func), capsys, message)
    _assert_no_passing_value(out, _compensation_values())


def test_gravity_feedforward_closed_loop_catches_a_function_that_fails_later(capsys):
    calls = {"n": 0}

    def flaky(robot, y, u):
        calls["n"] += 1
        if calls["n"] > 5:  # right at the test poses, wrong in the loop
            return None
        return gravity_torque(robot, y) + u

    assert_rejected(check_gravity_feedforward(flaky), capsys, "in the closed loop your function")


@pytest.mark.parametrize("junk", JUNK)
def test_gravity_feedforward_junk_never_raises(junk, capsys):
    assert check_gravity_feedforward(lambda r, y, u: junk) is False
    assert check_gravity_feedforward(junk) is False
    capsys.readouterr()


def test_gravity_feedforward_hint_levels_differ(capsys):
    check_gravity_feedforward(lambda r, y, u: u)
    short = capsys.readouterr().out
    check_gravity_feedforward(lambda r, y, u: u, hint=2)
    assert capsys.readouterr().out != short


def test_gravity_feedforward_rejects_a_bad_robot(capsys):
    assert check_gravity_feedforward(ref_compensation, robot="robot") is False
    assert "should be a DeltaRobot" in capsys.readouterr().out


# ---------------------------------------------------------------- model error
def _model_error_values(robot=ROBOT):
    return [ref_model_error(robot, a, b) for a, b in _model_error_cases(robot)]


@pytest.mark.parametrize("robot", [None, "abb_irb360"])
def test_model_error_accepts_the_reference(robot, capsys):
    assert_accepted(check_model_error(ref_model_error, robot), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda r, a, b: -ref_model_error(r, a, b), "wrong sign"),
    (lambda r, a, b: gravity_torque(r, a) - gravity_torque(r, b),
     "leaves out the gravity stiffness"),
    (lambda r, a, b: gravity_stiffness(r, a) @ (b - a) - gravity_torque(r, b),
     "holding torque of theta0"),
    (lambda r, a, b: gravity_torque(r, a) + gravity_stiffness(r, b) @ (b - a)
     - gravity_torque(r, b), "stiffness at theta"),
    (lambda r, a, b: gravity_torque(r, a) + gravity_stiffness(r, a) @ np.degrees(b - a)
     - gravity_torque(r, b), "degrees"),
    (lambda r, a, b: 1.01 * ref_model_error(r, a, b), "the check allows"),
    (lambda r, a, b: None, "is None"),
    (lambda r, a, b: np.ones(4), "has shape"),
])
def test_model_error_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_model_error(wrong), capsys, words)
    _assert_no_passing_value(out, _model_error_values())


def test_model_error_that_ignores_theta0_fails(capsys):
    """Right for the design pose only (theta0 replaced by it): the last pair catches it."""
    def fixed_design(r, a, b):
        return ref_model_error(r, design_pose(r), b)
    assert_rejected(check_model_error(fixed_design), capsys)


def test_model_error_hard_coded_value_fails(capsys):
    value = _model_error_values()[0]
    assert_rejected(check_model_error(lambda r, a, b: value), capsys)
    assert_rejected(check_model_error(value), capsys, "should be a function")


@pytest.mark.parametrize("junk", JUNK)
def test_model_error_junk_never_raises(junk, capsys):
    assert check_model_error(lambda r, a, b: junk) is False
    assert check_model_error(junk) is False
    capsys.readouterr()


def test_model_error_hint_levels_differ(capsys):
    check_model_error(lambda r, a, b: -ref_model_error(r, a, b))
    short = capsys.readouterr().out
    check_model_error(lambda r, a, b: -ref_model_error(r, a, b), hint=2)
    assert capsys.readouterr().out != short


# ---------------------------------------------------------------- payload
def _payload_values(robot=ROBOT):
    return [ref_extra(robot, th, m) for th, m in _payload_cases(robot)]


@pytest.mark.parametrize("robot", [None, DeltaRobot.abb_irb360()])
def test_payload_torque_accepts_the_reference(robot, capsys):
    assert_accepted(check_holding_torque_payload(ref_extra, robot), capsys)
    # the same numbers from the difference of two holding torques
    def diff(r, th, m):
        return gravity_torque(r.with_payload(r.payload + m), th) - gravity_torque(r, th)
    assert_accepted(check_holding_torque_payload(diff, robot), capsys)


@pytest.mark.parametrize(
    ("answer", "message"),
    [
        (lambda r, th, m: None, "is None"),
        (lambda r, th, m: np.zeros(3), "is zero"),
        (lambda r, th, m: -ref_extra(r, th, m), "wrong sign"),
        (lambda r, th, m: m * r.gravity * jacobian(r, th)[:, 2], "a column of J"),
        (lambda r, th, m: m * jacobian(r, th)[2], "factor g"),
        (lambda r, th, m: gravity_torque(r.with_payload(m), th), "whole holding torque"),
        (lambda r, th, m: np.degrees(ref_extra(r, th, m)), "180/pi"),
        (lambda r, th, m: ref_extra(r, th, m) * 1.1, "the check allows"),
        (lambda r, th, m: [1, 2], "has shape"),
        (lambda r, th, m: "abc", "should be three numbers"),
    ],
)
def test_payload_torque_rejects_wrong_functions(answer, message, capsys):
    out = assert_rejected(check_holding_torque_payload(answer), capsys, message)
    _assert_no_passing_value(out, _payload_values())


def test_payload_hard_coded_value_fails(capsys):
    """The right torques of the first pose, as an array or returned by a constant function."""
    value = _payload_values()[0]
    assert_rejected(check_holding_torque_payload(value), capsys, "give a function")
    assert_rejected(check_holding_torque_payload(lambda r, th, m: value), capsys)


@pytest.mark.parametrize("junk", JUNK)
def test_payload_junk_never_raises(junk, capsys):
    assert check_holding_torque_payload(lambda r, th, m: junk) is False
    assert check_holding_torque_payload(junk) is False
    capsys.readouterr()


def test_payload_hint_levels_differ(capsys):
    check_holding_torque_payload(lambda r, th, m: -ref_extra(r, th, m))
    short = capsys.readouterr().out
    check_holding_torque_payload(lambda r, th, m: -ref_extra(r, th, m), hint=2)
    assert capsys.readouterr().out != short


def test_payload_rejects_a_bad_robot(capsys):
    assert check_holding_torque_payload(ref_extra, "robot") is False
    assert "should be a DeltaRobot" in capsys.readouterr().out


# ---------------------------------------------------------------- choice
def test_choice_right_option_accepted(capsys):
    assert_accepted(check_double_integrator_choice("b"), capsys)
    assert_accepted(check_double_integrator_choice(" B "), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "Jordan block"), ("c", "gravity stiffness"), ("d", "no damping")])
def test_choice_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_double_integrator_choice(letter), capsys, words, f"({letter})")


def test_choice_hint_levels_differ(capsys):
    check_double_integrator_choice("a")
    short = capsys.readouterr().out
    check_double_integrator_choice("a", hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", ["", "e", *JUNK, ["b"]])
def test_choice_junk_rejected(junk, capsys):
    assert_rejected(check_double_integrator_choice(junk), capsys, "letters")


def test_choice_options_are_four():
    assert sorted(DOUBLE_INTEGRATOR_OPTIONS) == ["a", "b", "c", "d"]


def test_the_right_option_is_true():
    """The sampled double integrator: eigenvalues 1, and A^k grows linearly (Jordan)."""
    dt = 0.01
    a = np.block([[np.eye(3), dt * np.eye(3)], [np.zeros((3, 3)), np.eye(3)]])
    assert np.allclose(np.linalg.eigvals(a), 1.0)
    assert np.linalg.matrix_rank(a - np.eye(6)) == 3  # three Jordan blocks of size 2
    assert np.linalg.matrix_power(a, 100)[0, 3] == pytest.approx(100 * dt)
