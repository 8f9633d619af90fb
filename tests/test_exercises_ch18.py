"""The checks of chapter 18 accept the reference answers, reject typical wrong ones with
their hint, never raise, and never print a passing value."""

from __future__ import annotations

import re

import control as ct
import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib.exercises import (
    OUTPUT_MODEL_OPTIONS,
    check_kalman_gains,
    check_offset_free_condition,
    check_output_model_choice,
    check_separation_loop,
    check_slowest_time_constant,
    offset_free_condition,
    slowest_time_constant,
)
from deltalib.exercises.ch18_estimator import (
    _condition_cases,
    _filter_cases,
    _separation_case,
    _time_constant_cases,
)


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    printed = _numbers(out)
    for v in np.ravel(values):
        for p in printed:
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


# ------------------------------------------------------------------ Kalman gains
def kalman_gains(A, C, W, R, iterations=20000):
    """Reference answer: iterate the Riccati recursion."""
    A, C, W, R = (np.asarray(M, dtype=float) for M in (A, C, W, R))
    P = W.copy() + np.eye(A.shape[0])
    for _ in range(iterations):
        M = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
        P_next = A @ (P - M @ C @ P) @ A.T + W
        if np.abs(P_next - P).max() <= 1e-13 * max(1.0, np.abs(P).max()):
            P = P_next
            break
        P = P_next
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
    return P, M, A @ M


def filtered_P(A, C, W, R):
    P, M, L = kalman_gains(A, C, W, R)
    return P - M @ C @ P, M, L


def swapped(A, C, W, R):
    P, M, L = kalman_gains(A, C, W, R)
    return P, L, L


def l_is_m(A, C, W, R):
    P, M, L = kalman_gains(A, C, W, R)
    return P, M, M


def no_process_noise(A, C, W, R):
    return kalman_gains(A, C, np.zeros_like(np.asarray(W, dtype=float)), R, iterations=200)


def too_few_iterations(A, C, W, R):
    return kalman_gains(A, C, W, R, iterations=2)


def test_kalman_reference_accepted(capsys):
    assert_accepted(check_kalman_gains(kalman_gains), capsys)


def test_kalman_reference_matches_dlqe():
    for _, A, C, W, R in _filter_cases():
        P, M, L = kalman_gains(A, C, W, R)
        L_ref, P_ref, _ = ct.dlqe(A, np.eye(A.shape[0]), C, W, R)
        assert np.allclose(L, L_ref, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("wrong, words", [
    (filtered_P, "filtered covariance"),
    (swapped, "predictor gain"),
    (l_is_m, "equals M"),
    (no_process_noise, "shrinks to zero"),
    (too_few_iterations, "not the steady state"),
    (lambda A, C, W, R: None, "returned None"),
    (lambda A, C, W, R: (1, 2), "not three matrices"),
    (lambda A, C, W, R: (np.eye(2), np.eye(2), np.eye(2)), "shape"),
])
def test_kalman_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_kalman_gains(wrong), capsys, words)
    values = [kalman_gains(*case[1:]) for case in _filter_cases()]
    _assert_no_passing_value(out, np.concatenate([np.ravel(m) for v in values for m in v]))


def test_kalman_hint_levels_differ(capsys):
    check_kalman_gains(filtered_P, hint=1)
    short = capsys.readouterr().out
    check_kalman_gains(filtered_P, hint=2)
    long = capsys.readouterr().out
    assert short != long and "A P_f A^T" in long and "A P_f A^T" not in short


# ------------------------------------------------------------------ conceptual choice
def test_choice_right_option_accepted(capsys):
    assert_accepted(check_output_model_choice("b"), capsys)
    assert_accepted(check_output_model_choice(" B "), capsys)


@pytest.mark.parametrize("letter, words", [("a", "PBH"), ("c", "same measurement"),
                                           ("d", "nd = ny")])
def test_choice_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_output_model_choice(letter), capsys, words, f"option {letter!r}")


@pytest.mark.parametrize("junk", ["e", 2, None, ["b"], ""])
def test_choice_junk_rejected(junk, capsys):
    assert_rejected(check_output_model_choice(junk), capsys, "letters")


def test_choice_options_are_four():
    assert sorted(OUTPUT_MODEL_OPTIONS) == ["a", "b", "c", "d"]


# ------------------------------------------------------------------ rank condition
def only_count(A, C, Bd, Dd):
    return np.asarray(Bd).shape[1] <= np.asarray(C).shape[0]


def forgot_identity(A, C, Bd, Dd):
    A, C, Bd, Dd = (np.asarray(M, dtype=float) for M in (A, C, Bd, Dd))
    M = np.block([[A, -Bd], [C, Dd]])
    return bool(np.linalg.matrix_rank(M) == A.shape[0] + Bd.shape[1])


def rows_not_columns(A, C, Bd, Dd):
    A, C, Bd, Dd = (np.asarray(M, dtype=float) for M in (A, C, Bd, Dd))
    M = np.block([[np.eye(A.shape[0]) - A, -Bd], [C, Dd]])
    return bool(np.linalg.matrix_rank(M) == M.shape[0])


def test_condition_reference_accepted(capsys):
    assert_accepted(check_offset_free_condition(offset_free_condition), capsys)


def test_condition_cases_include_both_answers():
    answers = [offset_free_condition(*args) for _, args in _condition_cases()]
    assert answers == [True, True, False, False, False, True]


@pytest.mark.parametrize("wrong, words", [
    (only_count, "meets the condition"),
    (forgot_identity, "condition"),
    (rows_not_columns, "meets the condition"),
    (lambda A, C, Bd, Dd: "yes", "True or False"),
])
def test_condition_wrong_answers_rejected(wrong, words, capsys):
    assert_rejected(check_offset_free_condition(wrong), capsys, words)


# ------------------------------------------------------------------ time constant
def test_time_constant_reference_accepted(capsys):
    assert_accepted(check_slowest_time_constant(slowest_time_constant), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda kf, dt: -dt / np.log(np.abs(kf.poles).min()), "fastest pole"),
    (lambda kf, dt: -1 / np.log(np.abs(kf.poles).max()), "in samples"),
    (lambda kf, dt: dt / np.log(np.abs(kf.poles).max()), "negative"),
    (lambda kf, dt: dt / (1 - np.abs(kf.poles).max()), "not -dt / ln|z|"),
    (lambda kf, dt: "slow", "one number"),
    (lambda kf, dt: float("inf"), "finite"),
])
def test_time_constant_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_slowest_time_constant(wrong), capsys, words)
    _assert_no_passing_value(out, [slowest_time_constant(kf, dt)
                                   for _, kf, dt in _time_constant_cases()])


def test_time_constant_hint_levels_differ(capsys):
    wrong = lambda kf, dt: dt / (1 - np.abs(kf.poles).max())  # noqa: E731
    check_slowest_time_constant(wrong, hint=2)
    assert "approximation" in capsys.readouterr().out
    check_slowest_time_constant(wrong)
    assert "approximation" not in capsys.readouterr().out


# ------------------------------------------------------------------ separation
def closed_loop(plant, kf, K):
    """Reference answer."""
    n, nu = plant.nstates, plant.ninputs
    gain = ct.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((nu, 0)), -K, plant.dt,
                 inputs=[f"xhat[{i}]" for i in range(n)],
                 outputs=[f"u[{i}]" for i in range(nu)], name="lqr")
    return ct.interconnect([plant, kf.as_statespace(plant.dt), gain], inplist=[],
                           outlist=plant.output_labels)


def positive_feedback(plant, kf, K):
    return closed_loop(plant, kf, -K)


def true_state_feedback(plant, kf, K):
    return ct.ss(plant.A - plant.B @ K, np.zeros((plant.nstates, 0)), plant.C,
                 np.zeros((plant.noutputs, 0)), plant.dt)


def estimator_without_u(plant, kf, K):
    """Forgets to feed the torques into the estimator."""
    n, nu = plant.nstates, plant.ninputs
    est = kf.as_statespace(plant.dt)[:, :plant.noutputs]
    gain = ct.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((nu, 0)), -K, plant.dt,
                 inputs=[f"xhat[{i}]" for i in range(n)],
                 outputs=[f"u[{i}]" for i in range(nu)], name="lqr")
    est = ct.ss(est.A, est.B, est.C, est.D, plant.dt,
                inputs=[f"y[{i}]" for i in range(plant.noutputs)],
                outputs=[f"xhat[{i}]" for i in range(n)], name="est")
    return ct.interconnect([plant, est, gain], inplist=[], outlist=plant.output_labels)


def test_separation_reference_accepted(capsys):
    assert_accepted(check_separation_loop(closed_loop), capsys)
    plant, kf, K = _separation_case()
    poles = np.sort_complex(closed_loop(plant, kf, K).poles())
    union = np.sort_complex(np.r_[np.linalg.eigvals(plant.A - plant.B @ K), kf.poles])
    assert np.abs(poles - union).max() < 1e-9


@pytest.mark.parametrize("wrong, words", [
    (positive_feedback, "positive feedback"),
    (true_state_feedback, "states"),
    (estimator_without_u, "u[i] inputs"),
    (lambda plant, kf, K: np.eye(3), "control.StateSpace"),
])
def test_separation_wrong_answers_rejected(wrong, words, capsys):
    assert_rejected(check_separation_loop(wrong, hint=2), capsys, words)


@pytest.mark.parametrize("check", [check_kalman_gains, check_offset_free_condition,
                                   check_slowest_time_constant, check_separation_loop,
                                   check_output_model_choice])
@pytest.mark.parametrize("junk", [None, 3, "abc", lambda *a: 1 / 0, lambda *a: np.nan])
def test_junk_never_raises(check, junk, capsys):
    assert check(junk) is False
    assert "Not yet" in capsys.readouterr().out
    assert check(junk, hint=2) is False
    assert check(junk, hint="junk") is False
