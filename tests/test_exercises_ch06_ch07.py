"""The checks of chapters 6 and 7 accept the reference answers, explain wrong ones with
their hint, never raise on junk, and never print a passing value."""

from __future__ import annotations

import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib import DeltaRobot, jacobian, sample_workspace
from deltalib.dynamics import (
    coriolis,
    gravity_stiffness,
    gravity_torque,
    mass_matrix,
    potential_energy,
)
from deltalib.exercises import (
    MOVE_TIME_OPTIONS,
    POLE_PATTERN_OPTIONS,
    check_error_growth,
    check_gravity_torque,
    check_mass_matrix,
    check_move_time_choice,
    check_operating_torque,
    check_pole_pattern_choice,
    check_rod_energy,
    check_state_matrix,
)
from deltalib.exercises.ch06_dynamics import _rod_cases
from deltalib.exercises.ch06_dynamics import _test_poses as _poses6
from deltalib.exercises.ch07_linear import _test_poses as _poses7
from deltalib.linear import linearize

ROBOTS = [DeltaRobot(), DeltaRobot.abb_irb360(), DeltaRobot().with_payload(0.7)]
JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


def _values(func, poses, robot=None):
    robot = robot or DeltaRobot()
    robots = (robot, robot.with_payload(robot.payload + 0.5 * robot.platform_mass + 0.1))
    return np.concatenate([np.ravel(func(r, t)) for r in robots for t in poses(r)])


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
    return assert_rejected(result, capsys, *words)


# ---------------------------------------------------------------- chapter 6
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_gravity_accepts_reference(robot, capsys):
    assert_accepted(check_gravity_torque(ref_gravity, robot), capsys)
    assert_accepted(check_gravity_torque(gravity_torque, robot), capsys)


@pytest.mark.parametrize(
    "answer, words",
    [
        (lambda r, t: np.zeros(3), ["zero"]),  # the scaffold
        (lambda r, t: -gravity_torque(r, t), ["wrong sign"]),
        (lambda r, t: ref_torque(r, t) - (r.platform_mass + r.payload + 3 * (
            1 - r.forearm_mass_split) * r.forearm_mass) * r.gravity * jacobian(r, t)[2],
         ["not the platform"]),
        (lambda r, t: (r.platform_mass + r.payload + 3 * (1 - r.forearm_mass_split)
                       * r.forearm_mass) * r.gravity * jacobian(r, t)[2], ["not the arms"]),
        (lambda r, t: np.array([(potential_energy(r, t + 0.05 * e) - potential_energy(r, t))
                                / 0.05 for e in np.eye(3)]),
         ["not accurate enough", "allows 0.01 %"]),
        (lambda r, t: gravity_torque(r, t)[::-1] + 1.0, ["not the gradient"]),
        (lambda r, t: gravity_torque(r, t)[:2], ["shape"]),
        (lambda r, t: None, ["None"]),
        (lambda r, t: 1 / 0, ["ZeroDivisionError"]),
        (lambda r, t: np.full(3, np.nan), ["NaN"]),
        (lambda r, t: "torque", ["numbers"]),
        ("not a function", ["should be a function"]),
    ],
)
def test_gravity_rejects_wrong_answers(answer, words, capsys):
    out = _rejected(check_gravity_torque(answer, DeltaRobot()), capsys, *words)
    _assert_no_passing_value(out, _values(gravity_torque, _poses6))


def test_gravity_detects_missing_payload(capsys):
    def no_payload(r, t):
        return gravity_torque(r.with_payload(0.0), t)

    _rejected(check_gravity_torque(no_payload, DeltaRobot()), capsys, "ignores the payload")


def test_gravity_hint_levels_differ(capsys):
    check_gravity_torque(lambda r, t: -gravity_torque(r, t))
    short = capsys.readouterr().out
    check_gravity_torque(lambda r, t: -gravity_torque(r, t), hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_mass_accepts_reference(robot, capsys):
    assert_accepted(check_mass_matrix(ref_mass, robot), capsys)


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
        (lambda r, t: np.eye(3), ["not the lumped-mass matrix"]),
        (lambda r, t: ref_mass(r, t) * 1.001, ["close"]),
        (lambda r, t: ref_mass(r, t) + np.triu(np.ones((3, 3)), 1) * 1e-3, ["symmetric"]),
        (lambda r, t: np.eye(2), ["shape"]),
        (lambda r, t: [[1, 2], "x"], ["numbers"]),
        (lambda r, t: r.nonexistent, ["AttributeError"]),
    ],
)
def test_mass_rejects_wrong_answers(answer, words, capsys):
    out = _rejected(check_mass_matrix(answer, DeltaRobot()), capsys, *words)
    _assert_no_passing_value(out, _values(mass_matrix, _poses6))


def test_mass_hint_levels_differ(capsys):
    def wrong(r, t):
        return ref_mass(r, t) - r.motor_inertia * np.eye(3)

    check_mass_matrix(wrong)
    short = capsys.readouterr().out
    check_mass_matrix(wrong, hint=2)
    assert capsys.readouterr().out != short


def test_checks_reject_a_non_robot(capsys):
    for check in (check_gravity_torque, check_mass_matrix, check_state_matrix,
                  check_operating_torque):
        _rejected(check(ref_mass, 42), capsys, "DeltaRobot")
        _rejected(check(ref_mass, "book default robot"), capsys, "DeltaRobot", "preset")


# ---------------------------------------------------------------- rod energy
def rod_energy(mass, v_a, v_b):
    return mass / 6 * (v_a @ v_a + v_a @ v_b + v_b @ v_b)


def _rod_values():
    return [rod_energy(m, a, b) for _, m, a, b in _rod_cases()]


def test_rod_energy_reference_accepted(capsys):
    assert_accepted(check_rod_energy(rod_energy), capsys)

    def simpson(m, a, b):  # the integral by Simpson's rule, exact for a quadratic
        mid = (a + b) / 2
        return m / 2 * (a @ a + 4 * mid @ mid + b @ b) / 6

    assert_accepted(check_rod_energy(simpson), capsys)


def test_rod_energy_is_the_lumped_energy_minus_a_twelfth():
    """The chapter's statement: the lumped rod overestimates by m |v_a - v_b|^2 / 12."""
    for _, m, a, b in _rod_cases():
        lumped = m / 4 * (a @ a + b @ b)
        assert lumped - rod_energy(m, a, b) == pytest.approx(m * (a - b) @ (a - b) / 12)


@pytest.mark.parametrize("wrong, words", [
    (lambda m, a, b: m / 4 * (a @ a + b @ b), "lumped"),
    (lambda m, a, b: m / 8 * (a + b) @ (a + b), "translation"),
    (lambda m, a, b: m / 3 * (a @ a + a @ b + b @ b), "twice"),
    (lambda m, a, b: m / 6 * (a @ a + b @ b), "cross term"),
    (lambda m, a, b: 1.01 * m / 6 * (a @ a + a @ b + b @ b), "allows"),
    (lambda m, a, b: m * (a @ a + b @ b), "not the rod's"),
    (lambda m, a, b: m / 6 * (a + b), "one finite number"),
    (lambda m, a, b: None, "None"),
    (lambda m, a: 0.0, "TypeError"),
])
def test_rod_energy_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_rod_energy(wrong), capsys, words)
    _assert_no_passing_value(out, _rod_values())


def test_rod_energy_hard_coded_number_does_not_pass(capsys):
    for value in _rod_values():
        assert_rejected(check_rod_energy(value), capsys, "should be a function")
        assert_rejected(check_rod_energy(lambda m, a, b, v=value: v), capsys)


def test_rod_energy_hint_levels_differ(capsys):
    def lumped(m, a, b):
        return m / 4 * (a @ a + b @ b)

    check_rod_energy(lumped)
    short = capsys.readouterr().out
    check_rod_energy(lumped, hint=2)
    assert capsys.readouterr().out != short


# ---------------------------------------------------------------- move-time choice
def test_move_time_right_option_accepted(capsys):
    assert_accepted(check_move_time_choice("c"), capsys)
    assert_accepted(check_move_time_choice(" C "), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "four times"), ("b", "quadratic"), ("d", "pose only")])
def test_move_time_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_move_time_choice(letter), capsys, words, f"({letter})")
    check_move_time_choice(letter)
    short = capsys.readouterr().out
    check_move_time_choice(letter, hint=2)
    assert capsys.readouterr().out != short


def test_move_time_answer_is_what_the_model_does():
    """The graded option is true: twice the rates give four times P thd."""
    robot = DeltaRobot()
    theta = _poses6(robot)[0]
    rate = np.array([0.3, -0.2, 0.5])
    assert np.allclose(coriolis(robot, theta, 2 * rate) @ (2 * rate),
                       4 * coriolis(robot, theta, rate) @ rate)
    assert sorted(MOVE_TIME_OPTIONS) == ["a", "b", "c", "d"]


# ---------------------------------------------------------------- chapter 7
@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_torque_accepts_reference(robot, capsys):
    assert_accepted(check_operating_torque(ref_torque, robot), capsys)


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
        (lambda r, t: ref_torque(r, t) * 1.001, ["close"]),
        (lambda r, t: ref_torque(r, t) * 1.5, ["does not hold"]),
        (lambda r, t: None, ["None"]),
        (lambda r, t: [1, 2], ["shape"]),
        (lambda r, t: {}["x"], ["KeyError"]),
    ],
)
def test_torque_rejects_wrong_functions(answer, words, capsys):
    out = _rejected(check_operating_torque(answer, DeltaRobot()), capsys, *words)
    _assert_no_passing_value(out, [gravity_torque(DeltaRobot(), t)
                                   for t in _poses7(DeltaRobot())])


def test_torque_hard_coded_values_do_not_pass(capsys):
    """The torques of one pose, even the right ones, are not the function."""
    robot = DeltaRobot()
    for theta0 in _poses7(robot):
        out = _rejected(check_operating_torque(ref_torque(robot, theta0), robot), capsys,
                        "should be a function")
        _assert_no_passing_value(out, ref_torque(robot, theta0))
    tau0 = ref_torque(robot, _poses7(robot)[0])
    _rejected(check_operating_torque(lambda r, t: tau0, robot), capsys)


def test_torque_hint_levels_differ(capsys):
    check_operating_torque(lambda r, t: -ref_torque(r, t))
    short = capsys.readouterr().out
    check_operating_torque(lambda r, t: -ref_torque(r, t), hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"{r.name}-{r.payload}")
def test_state_matrix_accepts_reference(robot, capsys):
    assert_accepted(check_state_matrix(ref_state_matrix, robot), capsys)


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


def _k_inaccurate(r, t):
    a = ref_state_matrix(r, t)
    a[3:, :3] *= 1.001
    return a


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
        (_k_inaccurate, ["not accurate enough"]),
        (lambda r, t: np.eye(6), ["not the linearised"]),
        (lambda r, t: np.eye(3), ["shape"]),
        (lambda r, t: None, ["None"]),
        (lambda r, t: np.linalg.inv(np.zeros((3, 3))), ["LinAlgError"]),
    ],
)
def test_state_matrix_rejects_wrong_answers(answer, words, capsys):
    out = _rejected(check_state_matrix(answer, DeltaRobot()), capsys, *words)
    values = np.concatenate([linearize(DeltaRobot(), t).A[3:, :3].ravel()
                             for t in _poses7(DeltaRobot())])
    _assert_no_passing_value(out, values)


def test_state_matrix_hint_levels_differ(capsys):
    check_state_matrix(lambda r, t: _blocks(r, t, "sign"))
    short = capsys.readouterr().out
    check_state_matrix(lambda r, t: _blocks(r, t, "sign"), hint=2)
    assert capsys.readouterr().out != short


# ---------------------------------------------------------------- pole-pattern choice
def test_pole_pattern_right_option_accepted(capsys):
    assert_accepted(check_pole_pattern_choice("b"), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "pairs s and -s"), ("c", "real"), ("d", "real eigenvalues")])
def test_pole_pattern_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_pole_pattern_choice(letter), capsys, words, f"({letter})")


def test_pole_pattern_answer_is_what_linearize_gives():
    """Where dGamma/dtheta has one negative eigenvalue: one real pair, two imaginary."""
    robot = DeltaRobot()
    seen = 0
    for theta in sample_workspace(robot, 60, seed=2)[1]:
        if np.sum(np.linalg.eigvalsh(gravity_stiffness(robot, theta)) < 0) != 1:
            continue
        seen += 1
        poles = linearize(robot, theta).poles()
        real = poles[np.abs(poles.imag) < 1e-9 * np.abs(poles).max()]
        assert len(real) == 2 and real.real.max() > 0
        assert real.real.min() == pytest.approx(-real.real.max())
    assert seen > 0
    assert sorted(POLE_PATTERN_OPTIONS) == ["a", "b", "c", "d"]


@pytest.mark.parametrize("junk", JUNK + ["", "e", ["b"]])
@pytest.mark.parametrize("check", [check_move_time_choice, check_pole_pattern_choice])
def test_choices_reject_junk(check, junk, capsys):
    assert_rejected(check(junk), capsys, "letters")


# ---------------------------------------------------------------- error growth
@pytest.mark.parametrize("value", [100, 100.0, 80, 150, np.float64(120)])
def test_error_growth_right_order_accepted(value, capsys):
    assert_accepted(check_error_growth(value), capsys)


@pytest.mark.parametrize("value, words", [
    (10, "like the step itself"), (1000, "cube"), (1, "hardly grows"),
    (-100, "positive"), (1e6, "order of magnitude"), (0, "positive"), (30, "order")])
def test_error_growth_wrong_predictions_rejected(value, words, capsys):
    out = assert_rejected(check_error_growth(value), capsys, words)
    assert not re.search(r"\b(100|50|200)\b", out), out


def test_error_growth_hint_levels_differ(capsys):
    check_error_growth(10)
    short = capsys.readouterr().out
    check_error_growth(10, hint=2)
    assert capsys.readouterr().out != short


# ---------------------------------------------------------------- junk never raises
@pytest.mark.parametrize("junk", JUNK)
@pytest.mark.parametrize("check", [check_gravity_torque, check_mass_matrix,
                                   check_operating_torque, check_state_matrix,
                                   check_rod_energy])
def test_junk_never_raises(check, junk, capsys):
    assert check(junk) is False
    assert check(lambda *args: junk) is False
    assert capsys.readouterr().out.count("Not yet:") == 2


@pytest.mark.parametrize("junk", JUNK)
def test_error_growth_junk_never_raises(junk, capsys):
    assert check_error_growth(junk) is False
    assert check_error_growth(lambda: junk) is False
    assert capsys.readouterr().out.count("Not yet:") == 2


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-3, 10.0), st.lists(st.floats(-5.0, 5.0), min_size=6, max_size=6))
def test_rod_energy_reference_is_the_integral_and_never_above_the_lumped(mass, v):
    """For any end velocities: the reference is the exact integral (Simpson's rule is
    exact for the quadratic |v(s)|^2), and the lumped energy exceeds it by
    m |v_a - v_b|^2 / 12 >= 0."""
    from deltalib.exercises.ch06_dynamics import _rod_energy

    v_a, v_b = np.array(v[:3]), np.array(v[3:])
    mid = (v_a + v_b) / 2
    simpson = mass / 2 * (v_a @ v_a + 4 * mid @ mid + v_b @ v_b) / 6
    ref = _rod_energy(mass, v_a, v_b)
    assert ref == pytest.approx(simpson, rel=1e-9, abs=1e-12)
    lumped = mass / 4 * (v_a @ v_a + v_b @ v_b)
    assert lumped - ref == pytest.approx(mass * (v_a - v_b) @ (v_a - v_b) / 12, abs=1e-9)
    assert lumped >= ref - 1e-12
