"""The exercise checks of chapters 10 and 11 accept the reference answers, reject typical
wrong ones with a useful message and their hint, never raise, and never print a passing
value."""

from __future__ import annotations

import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from deltalib.exercises import (
    FIG5_SPEC,
    QP_DATA_OPTIONS,
    SLOW_ESTIMATE_OPTIONS,
    check_fig5_tuning,
    check_overshoot,
    check_prediction_matrices,
    check_qp_data_choice,
    check_settling_time,
    check_slow_estimate_choice,
    check_soft_limit_slack,
    check_unconstrained_gain,
)
from deltalib.exercises.ch10_mpc import (
    _gain_cases,
    _prediction_cases,
    _slack_cases,
    soft_limit_slack,
    unconstrained_gain,
)
from deltalib.exercises.ch11_paper_runs import _overshoot_cases, _response_cases
from deltalib.metrics import settling_time, step_metrics
from deltalib.mpc import LinearMPC, prediction_matrices
from deltalib.paper import paper_model

JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


def _prediction_values():
    refs = [prediction_matrices(*case[1:]) for case in _prediction_cases()]
    return np.concatenate([np.r_[r.Sx.ravel(), r.Theta.ravel()] for r in refs])


def _gain_values():
    return np.concatenate([unconstrained_gain(mpc).ravel() for _, mpc in _gain_cases()])


# ----------------------------------------------------------------- references
def reference_prediction(A, B, C, p, m):
    """Sx and Theta built block by block, as the chapter derives them."""
    nx, nu = B.shape
    ny = C.shape[0]
    Sx = np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(1, p + 1)])
    Theta = np.zeros((p * ny, m * nu))
    for i in range(1, p + 1):  # y(k+i)
        for j in range(m):  # du(k+j) acts on u(k+j), ..., u(k+p-1) ...
            block = np.zeros((ny, nu))
            for ell in range(j, i):  # ... of which u(k+j) .. u(k+i-1) reach y(k+i)
                block += C @ np.linalg.matrix_power(A, i - 1 - ell) @ B
            Theta[(i - 1) * ny:i * ny, j * nu:(j + 1) * nu] = block
    return Sx, Theta


def reference_gain(mpc):
    p, m, nu = mpc.horizon, mpc.control_horizon, mpc.nu
    theta = mpc.prediction.Theta
    qy = np.tile(mpc.output_weight, p) ** 2
    qdu = np.tile(mpc.rate_weight, m) ** 2
    H = theta.T @ np.diag(qy) @ theta + np.diag(qdu)
    return np.linalg.solve(H, theta.T @ np.diag(qy))[:nu]


def reference_settling_time(t, y, reference):
    outside = np.flatnonzero(np.abs(y - reference) >= 0.02 * abs(reference - y[0]))
    if outside.size == 0:
        return 0.0
    return float(t[outside[-1] + 1] - t[0])


# ----------------------------------------------------------------- chapter 10
def test_prediction_matrices_accepts_reference(capsys):
    assert_accepted(check_prediction_matrices(reference_prediction), capsys)


def _inputs_not_moves(A, B, C, p, m):
    Sx, _ = reference_prediction(A, B, C, p, m)
    nu = B.shape[1]
    G = np.zeros((p * C.shape[0], m * nu))
    for i in range(1, p + 1):
        for j in range(min(i, m)):
            G[(i - 1) * C.shape[0]:i * C.shape[0], j * nu:(j + 1) * nu] = (
                C @ np.linalg.matrix_power(A, i - 1 - j) @ B)
    return Sx, G


def _sx_from_zero(A, B, C, p, m):
    _, Theta = reference_prediction(A, B, C, p, m)
    return np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(p)]), Theta


@pytest.mark.parametrize(("wrong", "fragment"), [
    (_inputs_not_moves, "maps inputs, not moves"),
    (_sx_from_zero, "starts at y(k)"),
    (lambda A, B, C, p, m: None, "return the pair"),
    (lambda A, B, C, p, m: (None, None), "Sx for the double integrator"),
    (lambda A, B, C, p, m: (np.zeros((3, 2)), np.zeros((3, 3))), "Theta for the double"),
    (lambda A, B, C, p, m: (np.full((3, 2), np.nan), np.zeros((3, 2))), "NaN"),
    (lambda A, B, C, p, m: 1 / 0, "ZeroDivisionError"),
    (lambda A, B, C, p, m: ("a", "b"), "numbers"),
])
def test_prediction_matrices_rejects_typical_mistakes(capsys, wrong, fragment):
    out = assert_rejected(check_prediction_matrices(wrong), capsys, fragment)
    _assert_no_passing_value(out, _prediction_values())


def test_prediction_matrices_names_the_block_that_differs(capsys):
    def last_block_off(A, B, C, p, m):
        Sx, Theta = reference_prediction(A, B, C, p, m)
        Theta = Theta.copy()
        Theta[-1, -1] += 1.0
        return Sx, Theta

    out = assert_rejected(check_prediction_matrices(last_block_off), capsys,
                          "block (3, 1)", "du(k+1) on y(k+3)")
    _assert_no_passing_value(out, _prediction_values())


def test_prediction_matrices_hint_levels_differ(capsys):
    check_prediction_matrices(_inputs_not_moves)
    short = capsys.readouterr().out
    check_prediction_matrices(_inputs_not_moves, hint=2)
    long = capsys.readouterr().out
    assert long != short and "eq-mpc-condensed" in long


@pytest.mark.parametrize("junk", JUNK)
def test_prediction_matrices_junk_never_raises(junk, capsys):
    assert check_prediction_matrices(lambda A, B, C, p, m: junk) is False
    assert check_prediction_matrices(junk) is False
    capsys.readouterr()


def test_prediction_matrices_scaffold_and_non_function_are_rejected(capsys):
    def scaffold(A, B, C, p, m):
        Sx = None  # replace
        Theta = None  # replace
        return Sx, Theta

    assert_rejected(check_prediction_matrices(scaffold), capsys, "is None")
    assert_rejected(check_prediction_matrices(42), capsys, "should be a function")


def test_prediction_matrices_not_held_after_m_moves(capsys):
    def no_hold(A, B, C, p, m):
        Sx, G = _inputs_not_moves(A, B, C, p, m)
        nu = B.shape[1]
        return Sx, G @ np.kron(np.tril(np.ones((m, m))), np.eye(nu))

    assert_rejected(check_prediction_matrices(no_hold), capsys, "held after the m moves")


def test_unconstrained_gain_accepts_reference(capsys):
    assert_accepted(check_unconstrained_gain(reference_gain), capsys)


def test_unconstrained_gain_is_the_first_move_of_step_when_no_limit_binds():
    """The library reference equals LinearMPC.step's first move without limits."""
    mpc = LinearMPC(paper_model(), 0.05, horizon=8, control_horizon=3, rate_weight=0.2)
    rng = np.random.default_rng(3)
    for _ in range(3):
        y, r = rng.normal(size=3), rng.normal(size=3) * 5
        x_pred, u_prev = mpc.predicted_state, mpc.last_input
        x_hat = x_pred + mpc.kalman_gain @ (y - mpc.C @ x_pred)
        pm = mpc.prediction
        free = pm.Sx @ x_hat + pm.Su @ u_prev
        expected = u_prev + unconstrained_gain(mpc) @ (np.tile(r, mpc.horizon) - free)
        np.testing.assert_allclose(mpc.step(y, r), expected, atol=1e-8)


@pytest.mark.parametrize(("wrong", "fragment"), [
    (lambda mpc: np.linalg.solve(
        mpc.prediction.Theta.T @ mpc.prediction.Theta + 0.01 * np.eye(6),
        mpc.prediction.Theta.T), "all 6 rows"),
    (lambda mpc: -reference_gain(mpc), "wrong sign"),
    (lambda mpc: np.linalg.pinv(mpc.prediction.Theta)[:3], "leaves out the rate weight"),
    (lambda mpc: np.zeros((3, 30)), "differs from the unconstrained"),
    (lambda mpc: 1.001 * reference_gain(mpc), "check allows"),
    (lambda mpc: unconstrained_gain(_gain_cases()[0][1]), "has shape"),  # hard-coded
    (lambda mpc: None, "is None"),
    (lambda mpc: np.zeros((3, 3)), "has shape (3, 3)"),
    (lambda mpc: mpc.nonexistent, "AttributeError"),
])
def test_unconstrained_gain_rejects_typical_mistakes(capsys, wrong, fragment):
    out = assert_rejected(check_unconstrained_gain(wrong), capsys, fragment)
    _assert_no_passing_value(out, _gain_values())


def test_unconstrained_gain_hint_levels_differ(capsys):
    check_unconstrained_gain(lambda mpc: -reference_gain(mpc))
    short = capsys.readouterr().out
    check_unconstrained_gain(lambda mpc: -reference_gain(mpc), hint=2)
    long = capsys.readouterr().out
    assert long != short and "normal equations" in long
    assert "normal equations" not in short  # the first tier does not give the method


@pytest.mark.parametrize("junk", JUNK)
def test_unconstrained_gain_junk_never_raises(junk, capsys):
    assert check_unconstrained_gain(lambda mpc: junk) is False
    assert check_unconstrained_gain(junk) is False
    capsys.readouterr()


# ----------------------------------------------------------------- chapter 10: choice
def test_qp_data_choice_right_letter_accepted(capsys):
    assert_accepted(check_qp_data_choice("b"), capsys)
    assert_accepted(check_qp_data_choice(" B"), capsys)


@pytest.mark.parametrize("letter", sorted(set(QP_DATA_OPTIONS) - {"b"}))
def test_qp_data_choice_wrong_letters_get_their_own_feedback(letter, capsys):
    out = assert_rejected(check_qp_data_choice(letter), capsys, f"({letter})")
    assert "(b)" not in out
    check_qp_data_choice(letter, hint=2)
    assert capsys.readouterr().out != out


@pytest.mark.parametrize("junk", JUNK + ["", "z"])
def test_qp_data_choice_junk_never_raises(junk, capsys):
    assert check_qp_data_choice(junk) is False
    assert "Not yet" in capsys.readouterr().out


# ----------------------------------------------------------------- chapter 10: slack
def reference_slack(r, y_max, rho):
    lam = 2.0 * max(r - y_max, 0.0)
    return max(lam - rho, 0.0) / (2.0 * (1.0 + rho))


def test_soft_limit_slack_reference_accepted(capsys):
    assert_accepted(check_soft_limit_slack(reference_slack), capsys)


def test_soft_limit_slack_is_the_optimum_of_the_soft_problem():
    """The closed form equals a brute-force minimisation over eps (y = min(r, y_max + eps))."""
    eps = np.linspace(0.0, 20.0, 400001)
    for r, ymax, rho in _slack_cases():
        y = np.minimum(r, ymax + eps)
        cost = (y - r) ** 2 + rho * (eps**2 + eps)
        assert abs(eps[np.argmin(cost)] - soft_limit_slack(r, ymax, rho)) <= 1e-4


def _slack_values():
    return [soft_limit_slack(*case) for case in _slack_cases()]


@pytest.mark.parametrize(("wrong", "fragment"), [
    (lambda r, ymax, rho: 0.0, "slack is zero"),                        # the scaffold
    (lambda r, ymax, rho: 2.0 * max(r - ymax, 0) / (2 * (1 + rho)), "linear term"),
    (lambda r, ymax, rho: (2.0 * (r - ymax) - rho) / (2 * (1 + rho)), "negative"),
    (lambda r, ymax, rho: 1.001 * reference_slack(r, ymax, rho), "check allows"),
    (lambda r, ymax, rho: 2.25, "positive"),                            # a hard-coded number
    (lambda r, ymax, rho: reference_slack(r, ymax, rho) + 0.5, "not the optimum"),
    (lambda r, ymax, rho: None, "forget to return"),
    (lambda r, ymax, rho: 1 / 0, "ZeroDivisionError"),
])
def test_soft_limit_slack_rejects_typical_mistakes(capsys, wrong, fragment):
    out = assert_rejected(check_soft_limit_slack(wrong), capsys, fragment)
    _assert_no_passing_value(out, _slack_values())


def test_soft_limit_slack_hint_levels_differ(capsys):
    check_soft_limit_slack(lambda r, ymax, rho: 0.0)
    short = capsys.readouterr().out
    check_soft_limit_slack(lambda r, ymax, rho: 0.0, hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_soft_limit_slack_junk_never_raises(junk, capsys):
    assert check_soft_limit_slack(lambda r, ymax, rho: junk) is False
    assert check_soft_limit_slack(junk) is False
    capsys.readouterr()


def test_unconstrained_gain_rejects_unsquared_weights(capsys):
    def unsquared(mpc):
        p, m, nu = mpc.horizon, mpc.control_horizon, mpc.nu
        theta = mpc.prediction.Theta
        wy, wdu = np.tile(mpc.output_weight, p), np.tile(mpc.rate_weight, m)
        return np.linalg.solve(theta.T @ np.diag(wy) @ theta + np.diag(wdu),
                               theta.T @ np.diag(wy))[:nu]

    assert_rejected(check_unconstrained_gain(unsquared), capsys, "unsquared")


# ----------------------------------------------------------------- chapter 11
def test_settling_time_accepts_reference(capsys):
    assert_accepted(check_settling_time(reference_settling_time), capsys)


@pytest.mark.parametrize(("wrong", "fragment"), [
    (lambda t, y, r: float(t[np.argmax(np.abs(y - r) < 0.02 * abs(r - y[0]))]),
     "first time the response enters"),
    (lambda t, y, r: float(t[np.flatnonzero(np.abs(y - r) >= 0.02 * abs(r))[-1] + 1]),
     "2 % of the reference"),
    (lambda t, y, r: float(t[np.flatnonzero(np.abs(y - r) >= 0.02 * abs(r - y[0]))[-1]]),
     "last sample still outside"),
    (lambda t, y, r: None, "not a number"),
    (lambda t, y, r: float("nan"), "does settle"),
    (lambda t, y, r: "soon", "not a number"),
    (lambda t, y, r: 12.0, "too late"),
    (lambda t, y, r: 0.45, "too early"),  # hard-coded: fails on another response
    (lambda t, y, r: [][0], "IndexError"),
])
def test_settling_time_rejects_typical_mistakes(capsys, wrong, fragment):
    out = assert_rejected(check_settling_time(wrong), capsys, fragment)
    _assert_no_passing_value(out, [settling_time(t, y, r) for _, t, y, r in _response_cases()])


def test_settling_time_hint_levels_differ(capsys):
    check_settling_time(lambda t, y, r: 12.0)
    short = capsys.readouterr().out
    check_settling_time(lambda t, y, r: 12.0, hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_settling_time_junk_never_raises(junk, capsys):
    assert check_settling_time(lambda t, y, r: junk) is False
    assert check_settling_time(junk) is False
    capsys.readouterr()


# ----------------------------------------------------------------- chapter 11: overshoot
def reference_overshoot(y, reference):
    y = np.asarray(y)
    step = reference - y[0]
    peak = np.max(np.sign(step) * (y - y[0]))
    return max(0.0, 100.0 * (peak - abs(step)) / abs(step))


def _overshoot_values():
    return [reference_overshoot(y, r) for _, _, y, r in _overshoot_cases()]


def test_overshoot_reference_accepted_and_equal_to_step_metrics(capsys):
    assert_accepted(check_overshoot(reference_overshoot), capsys)
    for _, t, y, r in _overshoot_cases():
        assert abs(step_metrics(t, y, r).overshoot - reference_overshoot(y, r)) < 1e-9


def _step(y, r):
    return r - y[0]


@pytest.mark.parametrize(("wrong", "fragment"), [
    (lambda y, r: 0.0, "no overshoot"),                                   # the scaffold
    (lambda y, r: 100 * max(0.0, np.max(y) - r) / abs(_step(y, r)), "as a rise"),
    (lambda y, r: 100 * (np.max(np.sign(_step(y, r)) * (y - y[0])) - abs(_step(y, r)))
     / abs(_step(y, r)), "negative"),
    (lambda y, r: reference_overshoot(y, r) * abs(_step(y, r)) / abs(r), "relative to the"),
    (lambda y, r: reference_overshoot(y, r) / 100, "fraction"),
    (lambda y, r: reference_overshoot(y, r) * abs(_step(y, r)) / 100, "degrees"),
    (lambda y, r: 1.001 * reference_overshoot(y, r), "check allows"),
    (lambda y, r: 44.39, "never passes"),                                # a hard-coded number
    (lambda y, r: "big", "not a number"),
    (lambda y, r: 1 / 0, "ZeroDivisionError"),
])
def test_overshoot_rejects_typical_mistakes(capsys, wrong, fragment):
    out = assert_rejected(check_overshoot(wrong), capsys, fragment)
    _assert_no_passing_value(out, _overshoot_values())


def test_overshoot_hint_levels_differ(capsys):
    check_overshoot(lambda y, r: 0.0)
    short = capsys.readouterr().out
    check_overshoot(lambda y, r: 0.0, hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_overshoot_junk_never_raises(junk, capsys):
    assert check_overshoot(lambda y, r: junk) is False
    assert check_overshoot(junk) is False
    capsys.readouterr()


# ----------------------------------------------------------------- chapter 11: choice
def test_slow_estimate_choice_right_letter_accepted(capsys):
    assert_accepted(check_slow_estimate_choice("b"), capsys)


@pytest.mark.parametrize("letter", sorted(set(SLOW_ESTIMATE_OPTIONS) - {"b"}))
def test_slow_estimate_choice_wrong_letters_get_their_own_feedback(letter, capsys):
    out = assert_rejected(check_slow_estimate_choice(letter), capsys, f"({letter})")
    assert "(b)" not in out
    check_slow_estimate_choice(letter, hint=2)
    assert capsys.readouterr().out != out


@pytest.mark.parametrize("junk", JUNK + ["", "q"])
def test_slow_estimate_choice_junk_never_raises(junk, capsys):
    assert check_slow_estimate_choice(junk) is False
    assert "Not yet" in capsys.readouterr().out


def test_tuning_rejects_the_scaffold_and_forbidden_settings(capsys):
    assert_rejected(check_fig5_tuning({}), capsys, "settling time 0.5 s")
    assert_rejected(check_fig5_tuning(None), capsys, "settling time")
    assert_rejected(check_fig5_tuning({"du_max": 10.0}), capsys, "may not change du_max")
    assert_rejected(check_fig5_tuning({"horizon": 0}), capsys, "could not run")
    assert_rejected(check_fig5_tuning("fast"), capsys, "should be a dict")


def test_fig5_tuning_hint_levels_differ(capsys):
    check_fig5_tuning({})
    short = capsys.readouterr().out
    check_fig5_tuning({}, hint=2)
    assert capsys.readouterr().out != short


def test_tuning_rejects_an_overshooting_design(capsys):
    # a very short horizon overshoots and saturates the torque
    assert_rejected(check_fig5_tuning({"horizon": 3}), capsys, "overshoot")


@pytest.mark.parametrize("good", [{"horizon": 5}, {"control_horizon": 3}])
def test_tuning_accepts_designs_that_meet_the_spec(capsys, good):
    assert_accepted(check_fig5_tuning(good), capsys)
    assert FIG5_SPEC["settling_time"] < 0.5  # the default design does not meet it


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.none(), st.integers(), st.floats(allow_nan=True), st.text(max_size=5),
                 st.lists(st.floats(allow_nan=True), max_size=4)))
def test_checks_never_raise_on_garbage(capsys, value):
    assume(not (isinstance(value, float) and abs(value - 0.8) < 1e-6))  # the right answer
    for check in (check_prediction_matrices, check_unconstrained_gain, check_settling_time,
                  check_overshoot, check_soft_limit_slack):
        assert check(lambda *args, v=value: v) is False
        assert check(value) is False
    capsys.readouterr()
