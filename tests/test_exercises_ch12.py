"""The checks of chapter 12 accept the reference answers, reject typical wrong ones with
a message, and never raise."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from deltalib.exercises import (
    check_limits_respected,
    check_output_disturbance_estimate,
    check_tuning,
)
from deltalib.paper import DISTURBANCE, paper_model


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
    assert check_limits_respected(limits_respected) is True
    assert "Correct:" in capsys.readouterr().out


@pytest.mark.parametrize("wrong, words", [
    (scaffold, "limits held"),
    (forgets_first_move, "first move"),
    (scalar_limits, "per-joint"),
    (no_tolerance, "rounding"),
    (only_torque, "jump"),
])
def test_limits_wrong_answers_rejected(wrong, words, capsys):
    assert check_limits_respected(wrong) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and "Hint:" in out
    assert words in out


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
def test_dc_gain_reference_accepted(capsys):
    d_hat = ct.dcgain(paper_model()) @ DISTURBANCE
    assert check_output_disturbance_estimate(d_hat, DISTURBANCE) is True
    assert "Correct:" in capsys.readouterr().out
    # the discrete model has the same DC gain
    sysd = ct.c2d(paper_model(), 0.05)
    assert check_output_disturbance_estimate(ct.dcgain(sysd) @ DISTURBANCE, DISTURBANCE)


@pytest.mark.parametrize("make, words", [
    (lambda G, w: np.zeros(3), "not the steady-state"),  # the scaffold
    (lambda G, w: w, "input"),
    (lambda G, w: -G @ w, "sign"),
    (lambda G, w: np.linalg.solve(G, w), "solve"),
    (lambda G, w: np.radians(G @ w), "radians"),
    (lambda G, w: G.T @ w, "off by"),
])
def test_dc_gain_wrong_answers_rejected(make, words, capsys):
    G = ct.dcgain(paper_model())
    assert check_output_disturbance_estimate(make(G, DISTURBANCE), DISTURBANCE) is False
    out = capsys.readouterr().out
    assert "Not yet:" in out and "Hint:" in out and words in out


@pytest.mark.parametrize("d_hat, w", [
    (None, DISTURBANCE), ("abc", DISTURBANCE), ([1.0, 2.0], DISTURBANCE),
    ([np.nan, 0.0, 0.0], DISTURBANCE), (np.zeros(3), None), (np.zeros(3), [1.0, np.inf, 0]),
    (np.zeros((3, 3)), DISTURBANCE),
])
def test_dc_gain_bad_answers_never_raise(d_hat, w, capsys):
    assert check_output_disturbance_estimate(d_hat, w) is False
    assert "Not yet:" in capsys.readouterr().out
