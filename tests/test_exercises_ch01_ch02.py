"""The exercise checks of chapters 1 and 2 accept right answers, reject typical wrong
ones with a useful message, never raise, never print a value that passes, refuse
hard-coded numbers, and give a different hint with ``hint=2``."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib import AZIMUTHS_DEG, DeltaRobot
from deltalib.exercises import (
    RECEDING_OPTIONS,
    SIDEWAYS_OPTIONS,
    TRANSLATION_OPTIONS,
    check_base_joint,
    check_c_factor,
    check_deg_to_rad,
    check_elbow,
    check_irb360_radii,
    check_receding_choice,
    check_sideways_choice,
    check_translation_choice,
)
from deltalib.exercises.ch01_intro import _TRIANGLES
from deltalib.exercises.ch02_robot import _elbow_cases, _robots
from deltalib.kinematics import elbow_positions

EZ = np.array([0.0, 0.0, 1.0])
S3 = math.sqrt(3.0)
JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


def _raise(*_args):
    raise RuntimeError("a student's bug")


# ---------------------------------------------------------------- chapter 1
def test_deg_to_rad_accepts_reference(capsys):
    assert_accepted(check_deg_to_rad(lambda a: np.asarray(a) * np.pi / 180), capsys)
    assert_accepted(check_deg_to_rad(np.radians), capsys)


DEG_VALUES = np.radians([90.0, -40.0, 10.0, 30.0, -20.0, 180.0])


@pytest.mark.parametrize(
    ("func", "fragment"),
    [
        (lambda a: a, "unchanged"),  # the scaffold's placeholder
        (lambda a: None, "returned None"),
        (np.degrees, "180 / pi"),
        (lambda a: math.radians(a), "raised TypeError"),
        (lambda a: "one radian", "not a number"),
        (lambda a: a * 3.14 / 180, "the check allows"),
        (lambda a: 1.5708, "the check allows"),
        (42, "should be a function"),
    ],
)
def test_deg_to_rad_rejects(func, fragment, capsys):
    out = assert_rejected(check_deg_to_rad(func), capsys, fragment)
    assert_no_passing_value(out, DEG_VALUES)


def test_deg_to_rad_second_hint_differs(capsys):
    for wrong in (lambda a: a, np.degrees, lambda a: a * 3.14 / 180):
        check_deg_to_rad(wrong)
        first = capsys.readouterr().out
        check_deg_to_rad(wrong, hint=2)
        assert capsys.readouterr().out != first


def radii(sb, sp):
    return sb * S3 / 6, sp * S3 / 3


RADII_VALUES = np.ravel([radii(sb, sp) for sb, sp in _TRIANGLES])


def test_irb360_radii_accepts_reference(capsys):
    assert_accepted(check_irb360_radii(radii), capsys)
    assert_accepted(check_irb360_radii(lambda sb, sp: np.array(radii(sb, sp))), capsys)


@pytest.mark.parametrize(
    ("func", "fragment"),
    [
        (lambda sb, sp: None, "not two numbers"),  # the scaffold's placeholder
        (lambda sb, sp: (sb / S3, sp * S3 / 3), "to a vertex"),  # base circumradius
        (lambda sb, sp: (sb * S3 / 6, sp * S3 / 6), "to a side"),  # platform inradius
        (lambda sb, sp: radii(sb, sp)[::-1], "swapped"),
        (lambda sb, sp: tuple(1e3 * x for x in radii(sb, sp)), "millimetres"),
        (lambda sb, sp: (sb / 2, sp * S3 / 3), "half the side"),
        (lambda sb, sp: (0.1, 0.02), "neither"),
        (lambda sb, sp: (0.1637, 0.04388), "the check allows"),  # rounded by hand
        (lambda sb, sp: radii(SIDE_B, SIDE_P), "same radii"),
        (lambda sb, sp: (radii(sb, sp)[0] * 1.001, radii(sb, sp)[1]), "the check allows"),
        (lambda sb, sp: ("big", 0.04), "two finite numbers"),
        (lambda sb, sp: (float("nan"), 0.04), "two finite numbers"),
        (lambda sb, sp: 0.16, "not two numbers"),
        (_raise, "raised RuntimeError"),
        (0.1637, "should be a function"),
    ],
)
def test_irb360_radii_rejects(func, fragment, capsys):
    out = assert_rejected(check_irb360_radii(func), capsys, fragment)
    assert_no_passing_value(out, RADII_VALUES)


SIDE_B, SIDE_P = _TRIANGLES[0]


def test_irb360_radii_second_hint_differs(capsys):
    wrong = lambda sb, sp: (sb / S3, sp * S3 / 3)  # noqa: E731
    check_irb360_radii(wrong)
    first = capsys.readouterr().out
    check_irb360_radii(wrong, hint=2)
    assert capsys.readouterr().out != first


def test_c_factor_accepts_reference(capsys):
    assert_accepted(check_c_factor(180 / np.pi, lambda y: y / (180 / np.pi)), capsys)
    assert_accepted(check_c_factor(np.degrees(1.0), np.radians), capsys)


@pytest.mark.parametrize(
    ("factor", "x1", "fragment"),
    [
        (None, None, "one finite number"),  # the scaffold's placeholder
        (np.pi / 180, np.radians, "inverse"),
        (57.2958, np.radians, "rounded"),  # the printed value is not the exact one
        (57.0, np.radians, "not the number printed"),
        (180 / np.pi, lambda y: y * 180 / np.pi, "multiplies"),
        (180 / np.pi, lambda y: y, "reading itself"),
        (180 / np.pi, lambda y: np.radians(10.0), "whatever the reading"),
        (180 / np.pi, lambda y: y / 57.2958, "the check allows"),
        (180 / np.pi, 0.174533, "should be a function"),  # a number instead of a function
        (180 / np.pi, lambda y: None, "one finite number"),
        (180 / np.pi, _raise, "raised RuntimeError"),
        (float("inf"), np.radians, "one finite number"),
        ("fifty-seven", np.radians, "one finite number"),
    ],
)
def test_c_factor_rejects(factor, x1, fragment, capsys):
    out = assert_rejected(check_c_factor(factor, x1), capsys, fragment)
    assert_no_passing_value(out, [180 / np.pi, *np.radians([10.0, -20.0, 0.5])])


def test_c_factor_second_hint_differs(capsys):
    check_c_factor(57.2958, np.radians)
    first = capsys.readouterr().out
    check_c_factor(57.2958, np.radians, hint=2)
    assert capsys.readouterr().out != first


def test_receding_right_option_accepted(capsys):
    assert_accepted(check_receding_choice("b"), capsys)
    assert_accepted(check_receding_choice(" B"), capsys)


@pytest.mark.parametrize(("letter", "words"), [
    ("a", "open-loop"), ("c", "average"), ("d", "whole plan")])
def test_receding_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_receding_choice(letter), capsys, words, f"({letter})")
    check_receding_choice(letter, hint=2)
    second = capsys.readouterr().out
    check_receding_choice(letter)
    assert capsys.readouterr().out != second


@pytest.mark.parametrize("value", [*JUNK, "", "e"])
def test_receding_junk_rejected(value, capsys):
    assert_rejected(check_receding_choice(value), capsys, "letters")
    assert sorted(RECEDING_OPTIONS) == ["a", "b", "c", "d"]


@pytest.mark.parametrize("value", JUNK)
def test_chapter1_function_checks_never_raise_on_listed_junk(value, capsys):
    for check in (check_deg_to_rad, check_irb360_radii):
        assert check(value) is False
        assert check(lambda *args: value) is False
        assert check(lambda *args: (lambda: value)) is False
    assert check_c_factor(value, np.radians) is False
    assert check_c_factor(180 / np.pi, value) is False
    assert check_c_factor(180 / np.pi, lambda y: value) is False
    assert capsys.readouterr().out.count("Not yet:") == 9


@settings(max_examples=100, deadline=None)
@given(
    st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3)),
    st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True), st.integers()),
)
def test_chapter1_checks_never_raise(a, b):
    assert check_irb360_radii(lambda sb, sp: (a, b)) is False
    assert check_c_factor(a, lambda y: b) is False
    assert check_deg_to_rad(lambda x: a) in (True, False)


# ---------------------------------------------------------------- chapter 2
def ref_base_joint(robot, i):
    a = np.radians(AZIMUTHS_DEG[i])
    return robot.base_radius * np.array([np.cos(a), np.sin(a), 0.0])


def ref_elbows(robot, theta):
    u = robot.arm_directions
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    return robot.base_joints + robot.upper_arm * (c * u - s * EZ)


def test_base_joint_accepts_reference(capsys):
    assert_accepted(check_base_joint(ref_base_joint), capsys)
    assert_accepted(check_base_joint(lambda robot, i: robot.base_joints[i]), capsys)
    assert_accepted(check_base_joint(lambda robot, i: list(robot.base_joints[i])), capsys)


def _degrees_mistake(robot, i):
    a = AZIMUTHS_DEG[i]
    return robot.base_radius * np.array([np.cos(a), np.sin(a), 0.0])


def _raises(robot, i):
    raise RuntimeError("student bug")


@pytest.mark.parametrize(
    ("func", "fragment"),
    [
        (lambda robot, i: None, "returned None"),  # the scaffold's placeholder
        (_degrees_mistake, "radians"),
        (lambda robot, i: ref_base_joint(robot, (i + 1) % 3), "i = 0, 1, 2"),
        (lambda robot, i: ref_base_joint(robot, i - 1), "i = 0, 1, 2"),
        (lambda robot, i: robot.arm_directions[i], "scale it"),
        (lambda robot, i: robot.platform_radius * robot.arm_directions[i], "platform radius"),
        (lambda robot, i: ref_base_joint(robot, i) + [0, 0, 0.1], "z = 0"),
        (lambda robot, i: -ref_base_joint(robot, i), "sign"),
        (lambda robot, i: 0.15 * robot.arm_directions[i], DeltaRobot.abb_irb360().name),
        (lambda robot, i: ref_base_joint(robot, i)[:2], "shape (2,)"),
        (lambda robot, i: "here", "should be numbers"),
        (lambda robot, i: np.full(3, np.nan), "NaN"),
        (_raises, "raised RuntimeError"),
        ("base_joint", "should be a function"),
    ],
)
def test_base_joint_rejects(func, fragment, capsys):
    out = assert_rejected(check_base_joint(func), capsys, fragment)
    values = [robot.base_joints for robot in _robots()]
    assert_no_passing_value(out, [values, 1e3 * np.asarray(values)])


def test_elbow_accepts_reference(capsys):
    assert_accepted(check_elbow(ref_elbows), capsys)
    assert_accepted(check_elbow(elbow_positions), capsys)


def _elbows_up(robot, theta):
    u = robot.arm_directions
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    return robot.base_joints + robot.upper_arm * (c * u + s * EZ)


def _elbows_forearm(robot, theta):
    u = robot.arm_directions
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    return robot.base_joints + robot.forearm * (c * u - s * EZ)


def _elbows_in_place(robot, theta):
    theta *= 2  # modifies the caller's array: the check must not be fooled by it
    return None


@pytest.mark.parametrize(
    ("func", "fragment"),
    [
        (lambda robot, theta: None, "returned None"),  # the scaffold's placeholder
        (_elbows_up, "DOWN"),
        (lambda robot, theta: ref_elbows(robot, theta) - robot.base_joints, "R u_i"),
        (lambda robot, theta: ref_elbows(robot, np.radians(theta)), "already in radians"),
        (lambda robot, theta: ref_elbows(robot, theta).T, "transposed"),
        (lambda robot, theta: np.roll(ref_elbows(robot, theta), 1, axis=0), "wrong order"),
        (_elbows_forearm, "robot.forearm"),
        (lambda robot, theta: ref_elbows(robot, theta)[0], "shape (3,)"),
        (lambda robot, theta: ref_elbows(robot, theta) * 1e3, "the check allows"),
        (lambda robot, theta: 1 / 0, "raised ZeroDivisionError"),
        (_elbows_in_place, "returned None"),
    ],
)
def test_elbow_rejects(func, fragment, capsys):
    out = assert_rejected(check_elbow(func), capsys, fragment)
    values = np.concatenate([np.ravel(elbow_positions(robot, theta)) for robot in _robots()
                             for theta in _elbow_cases(robot)])
    assert_no_passing_value(out, [values, 1e3 * values])


def test_elbow_hard_coded_robot_is_caught(capsys):
    default = DeltaRobot()
    assert_rejected(check_elbow(lambda robot, theta: ref_elbows(default, theta)), capsys,
                    DeltaRobot.abb_irb360().name)


@settings(max_examples=60, deadline=None)
@given(
    st.one_of(
        st.none(),
        st.floats(allow_nan=True, allow_infinity=True),
        st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=10),
        st.lists(st.lists(st.floats(width=32), min_size=3, max_size=3), min_size=3,
                 max_size=3),
        st.text(max_size=4),
    )
)
def test_chapter2_checks_never_raise(answer):
    assert check_base_joint(lambda robot, i: answer) is False
    assert check_elbow(lambda robot, theta: answer) is False
    assert check_deg_to_rad(lambda a: answer) is False


def test_chapter2_function_checks_second_hint_differs(capsys):
    for check, wrong in ((check_base_joint, _degrees_mistake), (check_elbow, _elbows_up),
                         (check_elbow, lambda robot, theta: ref_elbows(robot, theta) * 2)):
        check(wrong)
        first = capsys.readouterr().out
        check(wrong, hint=2)
        assert capsys.readouterr().out != first


@pytest.mark.parametrize("value", JUNK)
def test_chapter2_function_checks_never_raise_on_listed_junk(value, capsys):
    for check in (check_base_joint, check_elbow):
        assert check(value) is False
        assert check(lambda *args: value) is False
        assert check(lambda *args: (lambda: value)) is False
    assert capsys.readouterr().out.count("Not yet:") == 6


CHOICES = [
    (check_translation_choice, TRANSLATION_OPTIONS, "b",
     {"a": "mechanism", "c": "gravity", "d": "rotate freely"}),
    (check_sideways_choice, SIDEWAYS_OPTIONS, "b",
     {"a": "up or down", "c": "reversed", "d": "point partly away"}),
]


@pytest.mark.parametrize(("check", "options", "right", "feedback"), CHOICES,
                         ids=lambda x: getattr(x, "__name__", ""))
def test_chapter2_choices(check, options, right, feedback, capsys):
    assert sorted(options) == ["a", "b", "c", "d"]
    assert_accepted(check(right), capsys)
    for letter, words in feedback.items():
        assert_rejected(check(letter), capsys, words, f"({letter})")
    for value in [*JUNK, "", "e"]:
        assert_rejected(check(value), capsys, "letters")


def test_chapter2_choice_hints_differ(capsys):
    for check in (check_translation_choice, check_sideways_choice):
        check("a")
        first = capsys.readouterr().out
        check("a", hint=2)
        assert capsys.readouterr().out != first


@pytest.mark.parametrize("robot", [DeltaRobot.preset(n) for n in DeltaRobot.PRESETS],
                         ids=lambda r: r.name)
def test_sideways_answer_is_what_ik_gives(robot):
    """The right option is true: a small move towards -y lowers theta_1 and raises
    theta_2 = theta_3."""
    from deltalib import fk, ik

    home = fk(robot, np.zeros(3))
    theta = ik(robot, home + [0.0, -0.02, 0.0])
    assert theta[0] < 0 < theta[1]
    assert theta[1] == pytest.approx(theta[2], abs=1e-12)
