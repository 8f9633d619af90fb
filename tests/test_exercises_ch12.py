"""The checks of chapter 12 accept the reference answers, reject typical wrong ones with
their hint, never raise on junk, and never print a passing value."""

from __future__ import annotations

import re

import control as ct
import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib.exercises import (
    CLIPPED_LQR_OPTIONS,
    check_clipped_lqr_choice,
    check_limits_respected,
    check_output_offset,
    check_tuning,
)
from deltalib.exercises.ch12_constraints import _offset_cases
from deltalib.paper import joint_coordinate_transform
from deltalib.tuning import run_step

JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


# ------------------------------------------------------------------ limits checker
def limits_respected(result, controller, tol=1e-9):
    """Reference answer."""
    u = result.u
    moves = np.diff(np.vstack([np.zeros(u.shape[1]), u]), axis=0)
    return bool(np.all(u <= controller.u_max + tol) and np.all(u >= controller.u_min - tol)
                and np.all(np.abs(moves) <= controller.du_max + tol))


def scaffold(result, controller):
    return True


def forgets_first_move(result, controller, tol=1e-9):
    u = result.u
    return bool(np.all(np.abs(u) <= controller.u_max + tol)
                and np.all(np.abs(np.diff(u, axis=0)) <= controller.du_max + tol))


def scalar_limits(result, controller, tol=1e-9):
    u = result.u
    moves = np.diff(np.vstack([np.zeros(3), u]), axis=0)
    return bool(np.all(np.abs(u) <= controller.u_max[0] + tol)
                and np.all(np.abs(moves) <= controller.du_max[0] + tol))


def no_tolerance(result, controller):
    return limits_respected(result, controller, tol=0.0)


def only_torque(result, controller):
    u = result.u
    return bool(np.all(u <= controller.u_max) and np.all(u >= controller.u_min - 1e-9)
                and np.all(u <= controller.u_max + 1e-9))


def test_limits_reference_accepted(capsys):
    assert_accepted(check_limits_respected(limits_respected), capsys)


@pytest.mark.parametrize("wrong, words", [
    (scaffold, "limits held"),
    (forgets_first_move, "first move"),
    (scalar_limits, "per-joint"),
    (no_tolerance, "rounding"),
    (only_torque, "jump"),
])
def test_limits_wrong_answers_rejected(wrong, words, capsys):
    assert_rejected(check_limits_respected(wrong), capsys, words)


@pytest.mark.parametrize("junk", JUNK)
def test_limits_junk_never_raises(junk, capsys):
    assert check_limits_respected(lambda r, c: junk) is False
    assert check_limits_respected(junk) is False
    capsys.readouterr()


def test_limits_hint_levels_differ(capsys):
    check_limits_respected(forgets_first_move)
    short = capsys.readouterr().out
    check_limits_respected(forgets_first_move, hint=2)
    long = capsys.readouterr().out
    assert long != short and "0 N m before the run" in long


@pytest.mark.parametrize("bad", [
    None, 3, "limits", lambda r, c: None, lambda r, c: [True, False],
    lambda r, c: 1 / 0, lambda r: True, lambda r, c: np.array([True, True]),
])
def test_limits_bad_answers_never_raise(bad, capsys):
    assert check_limits_respected(bad) is False
    assert "Not yet:" in capsys.readouterr().out


# ------------------------------------------------------------------ tuning
def test_tuning_reference_accepted(capsys):
    assert check_tuning({"horizon": 10, "control_horizon": 2, "rate_weight": 10.0}) is True
    out = capsys.readouterr().out
    assert "Correct:" in out and "settling time" in out


def test_tuning_hint_levels_differ(capsys):
    check_tuning({})
    short = capsys.readouterr().out
    check_tuning({}, hint=2)
    assert capsys.readouterr().out != short


def test_tuning_other_solution_accepted(capsys):
    assert check_tuning({"horizon": 20, "control_horizon": 4}) is True


@pytest.mark.parametrize("wrong, words", [
    ({}, "settle within"),  # the scaffold: the paper's defaults settle in 0.65 s
    ({"horizon": 5, "control_horizon": 4}, "overshoot"),
    ({"horizon": 5, "rate_weight": 300.0}, "unstable"),
    ({"horizon": 20, "control_horizon": 1}, "settle within"),
])
def test_tuning_wrong_answers_rejected(wrong, words, capsys):
    assert check_tuning(wrong) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and "Hint:" in out
    assert words in out


@pytest.mark.parametrize("bad, words", [
    (None, "dict"),
    ([10, 2], "dict"),
    ({"u_max": 5.0}, "fixes"),
    ({"dt": 0.01}, "fixes"),
    ({"horizon": 0}, "horizon"),
    ({"horizon": 2.5}, "horizon"),
    ({"horizon": 1000}, "horizon"),
    ({"horizont": 10}, "does not accept"),
    ({"control_horizon": 20}, "could not"),
    ({"rate_weight": -1.0}, "could not"),
    ({"rate_weight": float("nan")}, "could not"),
])
def test_tuning_bad_answers_never_raise(bad, words, capsys):
    assert check_tuning(bad) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and words in out


# ------------------------------------------------------------------ DC gain
def my_output_offset(model, w):
    """Reference answer."""
    return ct.dcgain(model) @ np.asarray(w, dtype=float)


def _offset_values():
    return np.concatenate([my_output_offset(m, w) for _, m, w in _offset_cases()])


def test_output_offset_reference_accepted(capsys):
    assert_accepted(check_output_offset(my_output_offset), capsys)
    # the discrete model has the same DC gain
    assert_accepted(check_output_offset(
        lambda m, w: ct.dcgain(ct.c2d(m, 0.05)) @ w), capsys)
    # and so has -C A^-1 B
    assert_accepted(check_output_offset(
        lambda m, w: -m.C @ np.linalg.solve(m.A, m.B) @ w), capsys)


_PAPER_ANSWER = my_output_offset(*_offset_cases()[0][1:])


@pytest.mark.parametrize("wrong, words", [
    (lambda m, w: np.zeros(m.noutputs), "not the steady-state"),  # the scaffold
    (lambda m, w: w, "input"),
    (lambda m, w: -ct.dcgain(m) @ w, "sign"),
    (lambda m, w: np.linalg.solve(ct.dcgain(m), w), "solve"),
    (lambda m, w: np.radians(ct.dcgain(m) @ w), "radians"),
    (lambda m, w: m.C @ np.linalg.solve(m.A, m.B) @ w, "sign"),
    (lambda m, w: ct.dcgain(m).T @ w, "furthest off"),
    (lambda m, w: 1.001 * ct.dcgain(m) @ w, "check allows"),
    (lambda m, w: _PAPER_ANSWER, "copied"),           # a hard-coded number
    (lambda m, w: np.zeros(2), "shape"),
    (lambda m, w: 1 / 0, "ZeroDivisionError"),
])
def test_output_offset_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_output_offset(wrong), capsys, words)
    _assert_no_passing_value(out, _offset_values())


@pytest.mark.parametrize("junk", JUNK)
def test_output_offset_junk_never_raises(junk, capsys):
    assert check_output_offset(lambda m, w: junk) is False
    assert check_output_offset(junk) is False
    capsys.readouterr()


def test_output_offset_hint_levels_differ(capsys):
    check_output_offset(lambda m, w: w)
    short = capsys.readouterr().out
    check_output_offset(lambda m, w: w, hint=2)
    assert capsys.readouterr().out != short


# ------------------------------------------------------------------ the clipped LQR
def test_clipped_choice_right_letter_accepted(capsys):
    assert_accepted(check_clipped_lqr_choice("c"), capsys)
    assert_accepted(check_clipped_lqr_choice(" C "), capsys)


@pytest.mark.parametrize("letter", sorted(set(CLIPPED_LQR_OPTIONS) - {"c"}))
def test_clipped_choice_wrong_letters_get_their_own_feedback(letter, capsys):
    out = assert_rejected(check_clipped_lqr_choice(letter), capsys, f"({letter})")
    assert "(c)" not in out
    check_clipped_lqr_choice(letter, hint=2)
    assert capsys.readouterr().out != out


@pytest.mark.parametrize("junk", JUNK + ["", "e"])
def test_clipped_choice_junk_never_raises(junk, capsys):
    assert check_clipped_lqr_choice(junk) is False
    assert "Not yet" in capsys.readouterr().out


# ------------------------------------------------ run_step starts from the measurement
def test_run_step_starts_the_estimate_from_the_first_measurement():
    """Chapter 12's run that starts 3 deg above a soft limit (issue 14): the estimate
    starts at rest at the measured angles, so the first disturbance estimate is zero
    and the slack is the violation one sample ahead, a few degrees, not 1e3 deg."""
    T = joint_coordinate_transform()
    x0 = np.linalg.solve(T, np.r_[np.radians([28.0, 0.0, 0.0]), np.zeros(3)])
    res, rec = run_step(30.0, 1.0, record=True, x0=x0, y_max=[25.0, np.inf, np.inf],
                        u_min=-0.6, u_max=0.6, du_max=0.4)
    assert np.abs(rec.disturbance[0]).max() < 1e-9
    assert 0 < rec.slack[0] < 3.0
    # the slack is the violation the next measurement shows
    assert np.isclose(rec.slack[0], res.y[1, 0] - 25.0, atol=1e-6)
    # and without x0 nothing changes: the estimate starts at zero, as before
    _, rec0 = run_step(10.0, 0.2, record=True)
    assert np.abs(rec0.disturbance[0]).max() < 1e-9
