"""The exercise checks of chapters 10 and 11 accept the reference answers, reject typical
wrong ones with a useful message, and never raise."""

from __future__ import annotations

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from deltalib.exercises import (
    FIG5_SPEC,
    check_fig5_tuning,
    check_prediction_matrices,
    check_settling_time,
    check_unconstrained_gain,
)
from deltalib.exercises.ch10_mpc import unconstrained_gain
from deltalib.mpc import LinearMPC
from deltalib.paper import paper_model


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
    (_sx_from_zero, "starts at C A^0"),
    (lambda A, B, C, p, m: None, "return the pair"),
    (lambda A, B, C, p, m: (None, None), "Sx for the double integrator"),
    (lambda A, B, C, p, m: (np.zeros((3, 2)), np.zeros((3, 3))), "Theta for the double"),
    (lambda A, B, C, p, m: (np.full((3, 2), np.nan), np.zeros((3, 2))), "NaN"),
    (lambda A, B, C, p, m: 1 / 0, "ZeroDivisionError"),
    (lambda A, B, C, p, m: ("a", "b"), "numbers"),
])
def test_prediction_matrices_rejects_typical_mistakes(capsys, wrong, fragment):
    assert_rejected(check_prediction_matrices(wrong), capsys, fragment)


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
    (lambda mpc: np.zeros((3, 30)), "differs from the expected gain"),
    (lambda mpc: None, "is None"),
    (lambda mpc: np.zeros((3, 3)), "has shape (3, 3)"),
    (lambda mpc: mpc.nonexistent, "AttributeError"),
])
def test_unconstrained_gain_rejects_typical_mistakes(capsys, wrong, fragment):
    assert_rejected(check_unconstrained_gain(wrong), capsys, fragment)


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
    (lambda t, y, r: 12.0, "expected"),
    (lambda t, y, r: [][0], "IndexError"),
])
def test_settling_time_rejects_typical_mistakes(capsys, wrong, fragment):
    assert_rejected(check_settling_time(wrong), capsys, fragment)


def test_tuning_rejects_the_scaffold_and_forbidden_settings(capsys):
    assert_rejected(check_fig5_tuning({}), capsys, "settling time 0.5 s")
    assert_rejected(check_fig5_tuning(None), capsys, "settling time")
    assert_rejected(check_fig5_tuning({"du_max": 10.0}), capsys, "may not change du_max")
    assert_rejected(check_fig5_tuning({"horizon": 0}), capsys, "could not run")
    assert_rejected(check_fig5_tuning("fast"), capsys, "should be a dict")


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
    for check in (check_prediction_matrices, check_unconstrained_gain, check_settling_time):
        assert check(lambda *args, v=value: v) is False
        assert check(value) is False
    capsys.readouterr()
