"""Checks for the exercises of chapter 10 (MPC design).

* :func:`check_prediction_matrices`: the condensed prediction ``Y = S_x x + ... +
  Theta dU`` of a small discrete model, with the control horizon's blocking;
* :func:`check_unconstrained_gain`: the gain of the first move of an unconstrained MPC,
  from the normal equations of its least-squares cost;
* :func:`check_qp_data_choice`: which data of the QP change from sample to sample (a
  choice among :data:`QP_DATA_OPTIONS`);
* :func:`check_soft_limit_slack`: the optimal slack of a one-limit soft-constrained
  problem, below and above the exact-penalty threshold.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False; ``hint=2`` gives a more detailed hint. None of them
raises on a wrong answer, and no message gives the expected answer.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import paper as _paper
from ..mpc import LinearMPC, prediction_matrices
from ._common import (
    as_array,
    call_student,
    close,
    fail,
    grade_choice,
    miss_text,
    succeed,
    tiered_hint,
)

__all__ = [
    "QP_DATA_OPTIONS",
    "check_prediction_matrices",
    "check_qp_data_choice",
    "check_soft_limit_slack",
    "check_unconstrained_gain",
    "soft_limit_slack",
    "unconstrained_gain",
]


def _first_block(diff: NDArray, rows: int, cols: int) -> tuple[int, int]:
    """The (row block, column block) of the first entry of ``diff`` that is True."""
    i, j = np.argwhere(diff)[0]
    return int(i) // rows, int(j) // cols


def _prediction_cases() -> list[tuple[str, NDArray, NDArray, NDArray, int, int]]:
    """Small test systems: a double integrator, and two random multivariable ones."""
    rng = np.random.default_rng(10)
    cases = [(
        "the double integrator A = [[1, 1], [0, 1]], B = [[1/2], [1]], C = [[1, 0]]"
        " with p = 3, m = 2",
        np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]]), np.array([[1.0, 0.0]]),
        3, 2,
    )]
    for nx, nu, ny, p, m in ((3, 2, 2, 4, 2), (4, 2, 3, 5, 5)):
        A = rng.normal(size=(nx, nx)) * 0.5
        cases.append((
            f"a random system with {nx} states, {nu} inputs, {ny} outputs, p = {p}, m = {m}",
            A, rng.normal(size=(nx, nu)), rng.normal(size=(ny, nx)), p, m,
        ))
    return cases


def check_prediction_matrices(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check a student's ``func(A, B, C, p, m) -> (Sx, Theta)``.

    For ``x(k+1) = A x(k) + B u(k)``, ``y = C x``, inputs held after ``m`` moves, the
    stacked predictions ``Y = [y(k+1); ...; y(k+p)]`` are
    ``Y = Sx x(k) + Su u(k-1) + Theta dU`` with ``dU = [du(k); ...; du(k+m-1)]``.

    Parameters
    ----------
    func : callable
        ``func(A, B, C, p, m)`` returning the pair ``(Sx, Theta)`` of shapes
        ``(p ny, nx)`` and ``(p ny, m nu)``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if both agree with :func:`deltalib.mpc.prediction_matrices` on three
        small systems (a double integrator and two random ones) to 1e-6.
    """
    sx_hint = tiered_hint((
        "Sx maps the state x(k) to the predicted outputs y(k+1) .. y(k+p), with no move",
        "with no input, y(k+i) = C x(k+i) and x(k+i) is x(k) propagated i samples: "
        "see (eq-mpc-xpred)"), hint)
    th_hint = tiered_hint((
        "column block j of Theta is the effect on Y of the move du(k+j) alone",
        "a move at k+j changes every later input, the held ones too, so y(k+i) sees it "
        "through all the inputs from k+j to k+i-1: see the paragraph under "
        "(eq-mpc-condensed)"), hint)
    for what, A, B, C, p, m in _prediction_cases():
        at = f"for {what}"
        ok, out = call_student(func, A.copy(), B.copy(), C.copy(), p, m, what="your function")
        if not ok:
            return False
        if not isinstance(out, (tuple, list)) or len(out) != 2:
            return fail(f"your function should return the pair (Sx, Theta) {at}, got "
                        f"{type(out).__name__}", "end it with: return Sx, Theta")
        ny, nx = C.shape
        nu = B.shape[1]
        ref = prediction_matrices(A, B, C, p, m)
        sx = as_array(out[0], "Sx", (p * ny, nx), sx_hint, at=at)
        if sx is None:
            return False
        th = as_array(out[1], "Theta", (p * ny, m * nu), th_hint, at=at)
        if th is None:
            return False
        if not close(sx, ref.Sx, rtol=1e-6, atol=1e-6):
            shifted = np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(p)])
            if close(sx, shifted, rtol=1e-6, atol=1e-6):
                return fail(f"Sx {at} starts at y(k), which is already measured: its first "
                            "row block must predict y(k+1)", sx_hint)
            bad = ~np.isclose(sx, ref.Sx, rtol=1e-6, atol=1e-6)
            i, _ = _first_block(bad, ny, nx)
            return fail(f"Sx {at} differs first in row block {i + 1} (the prediction "
                        f"y(k+{i + 1}))", sx_hint)
        if not close(th, ref.Theta, rtol=1e-6, atol=1e-6):
            G = ref.G
            # the most frequent slips: the input-to-output matrix ref.G itself (moves = inputs), and
            # blocking without holding the inputs after the m moves
            if m < p and close(th, G[:, :m * nu], rtol=1e-6, atol=1e-6):
                return fail(f"Theta {at} maps inputs, not moves: each of your columns is "
                            "the effect of a one-sample pulse of input", th_hint)
            no_hold = G[:, :m * nu] @ np.kron(np.tril(np.ones((m, m))), np.eye(nu))
            if m < p and close(th, no_hold, rtol=1e-6, atol=1e-6):
                return fail(f"Theta {at} forgets that the inputs are held after the m moves: "
                            "the last move keeps acting until y(k+p)", th_hint)
            bad = ~np.isclose(th, ref.Theta, rtol=1e-6, atol=1e-6)
            i, j = _first_block(bad, ny, nu)
            return fail(f"Theta {at} differs first in block ({i + 1}, {j}): the effect of "
                        f"the move du(k+{j}) on y(k+{i + 1})", th_hint)
    ex = _prediction_cases()[0]
    ref = prediction_matrices(*ex[1:])
    return succeed("Sx and Theta match prediction_matrices on all three systems. For the "
                   f"double integrator Theta = {np.array2string(ref.Theta, precision=2)}"
                   ": its first column is the step response 0.5, 2, 4.5 of one move.")


def unconstrained_gain(mpc: LinearMPC) -> NDArray[np.float64]:
    """The gain of the first move of ``mpc`` without limits: ``du(k) = K (Y_r - free)``.

    Without limits (and with ``input_weight = 0`` and no terminal cost) the QP is the
    least-squares problem ``min ||W_y (E + Theta dU)||^2 + ||W_du dU||^2`` with the
    free response error ``E = Sx x + Su u(k-1) - Y_r`` (``Y_r`` the stacked
    reference); its normal equations give
    ``dU = (Theta^T Q_y Theta + Q_du)^-1 Theta^T Q_y (Y_r - Sx x - Su u(k-1))``,
    ``Q = W^2``. ``K`` is the first ``nu`` rows.

    Parameters
    ----------
    mpc : LinearMPC
        The controller (its ``prediction``, ``output_weight`` and ``rate_weight``).

    Returns
    -------
    ndarray, shape (nu, p ny)
    """
    p, m, nu = mpc.horizon, mpc.control_horizon, mpc.nu
    theta = mpc.prediction.Theta
    qy = np.tile(mpc.output_weight, p) ** 2
    qdu = np.tile(mpc.rate_weight, m) ** 2
    H = theta.T @ (qy[:, None] * theta) + np.diag(qdu)
    full = np.linalg.solve(H, theta.T * qy[None, :])
    return full[:nu]


@lru_cache(maxsize=1)
def _gain_cases() -> tuple[tuple[str, LinearMPC], ...]:
    """Two controllers on the paper's model (built once; the gain ignores their state)."""

    model = _paper.paper_model()
    return (
        ("the paper's model with dt = 0.05 s, p = 10, m = 2 and the Toolbox weights",
         LinearMPC(model, 0.05)),
        ("the paper's model with dt = 0.02 s, p = 15, m = 3, output weight [1, 2, 0.5] and"
         " rate weight 0.3",
         LinearMPC(model, 0.02, horizon=15, control_horizon=3,
                   output_weight=[1.0, 2.0, 0.5], rate_weight=0.3)),
    )


def check_unconstrained_gain(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check a student's ``func(mpc) -> K``, the unconstrained first-move gain.

    Parameters
    ----------
    func : callable
        ``func(mpc)`` for a :class:`~deltalib.mpc.LinearMPC` (no limits, no input
        weight, no terminal cost), returning ``K`` of shape ``(nu, p ny)`` with
        ``du(k) = K (Y_r - Sx x_hat - Su u(k-1))``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``K`` equals :func:`unconstrained_gain` on two controllers to 1e-6
        (relative), which also makes the first move equal to ``LinearMPC.step``'s.
    """
    rtol = 1e-6
    more = tiered_hint((
        "K is the first-move part of the minimiser of the least-squares cost "
        "(eq-mpc-qp) without limits",
        "set the gradient of J to zero: the normal equations (eq-mpc-unconstrained); "
        "the weights are per channel, stacked along the horizon and squared"), hint)
    for what, mpc in _gain_cases():
        at = f"for {what}"
        ok, out = call_student(func, mpc, what="your function")
        if not ok:
            return False
        p, m, nu, ny = mpc.horizon, mpc.control_horizon, mpc.nu, mpc.ny
        ref = unconstrained_gain(mpc)
        if out is not None and np.shape(out) == (m * nu, p * ny) and m > 1:
            try:
                full = np.asarray(out, dtype=float)
                if close(full[:nu], ref, rtol=rtol, atol=rtol):
                    return fail(f"K {at} has all {m * nu} rows, one per planned move",
                                tiered_hint(("only the first move is applied (the receding "
                                             "horizon)", "keep the rows of the first move, "
                                             "the first nu"), hint))
            except (TypeError, ValueError):
                pass
        k = as_array(out, "K", (nu, p * ny), more, at=at)
        if k is None:
            return False
        if close(k, ref, rtol=rtol, atol=rtol):
            continue
        theta = mpc.prediction.Theta
        wy = np.tile(mpc.output_weight, p)
        wdu = np.tile(mpc.rate_weight, m)
        unsquared = np.linalg.solve(theta.T @ (wy[:, None] * theta) + np.diag(wdu),
                                    theta.T * wy[None, :])[:nu]
        if close(k, unsquared, rtol=1e-5, atol=1e-5):
            return fail(f"K {at} uses the weights unsquared: they multiply the error "
                        "before it is squared", more)
        no_rate = np.linalg.lstsq(wy[:, None] * theta, np.diag(wy), rcond=None)[0][:nu]
        if close(k, no_rate, rtol=1e-5, atol=1e-5):
            return fail(f"K {at} leaves out the rate weight (a pure least-squares fit of "
                        "the predictions)", more)
        if close(k, -ref, rtol=rtol, atol=rtol):
            return fail(f"K {at} has the wrong sign: the move must push the prediction "
                        "towards the reference, du = +K (R - free response)", more)
        err = np.abs(k - ref)
        scale = float(np.abs(ref).max())
        if err.max() <= 0.05 * scale:
            worst = np.unravel_index(int(np.argmax(err)), err.shape)
            return fail(f"K {at} is close but its entry {tuple(int(i) for i in worst)} is "
                        + miss_text(k[worst], ref[worst], atol=rtol * scale), more)
        return fail(f"K {at} differs from the unconstrained MPC's gain", more)
    mpc = _gain_cases()[0][1]
    K = unconstrained_gain(mpc)
    return succeed("K is the unconstrained MPC's gain on the predicted error: a linear "
                   f"feedback (here {K.shape[0]} x {K.shape[1]}). The controller only needs a "
                   "QP solver when a limit would be violated.")


# ------------------------------------------------------------------ the QP's data
#: The options of :func:`check_qp_data_choice`: what changes from one sample to the next
#: in the QP of a ``LinearMPC`` with fixed weights and limits.
QP_DATA_OPTIONS: dict[str, str] = {
    "a": "The Hessian H and the linear term f: both depend on the measurement.",
    "b": "The linear term f and the right-hand sides of the limits; H stays the same.",
    "c": "Only the right-hand sides of the limits; the cost is the same at every sample.",
    "d": "Nothing: the QP is solved once, and its solution is a fixed gain.",
}

_QP_DATA_FEEDBACK = {
    "a": ("H = 2 (Theta^T Q_y Theta + Q_du) is built from the model and the weights "
          "only, so it is the same at every sample",
          "which symbols of (eq-mpc-qp) contain the state estimate or the reference?"),
    "c": ("the cost's linear term f = 2 Theta^T Q_y E contains the free-response error "
          "E, which changes with the estimate and the reference",
          "write out E in (eq-mpc-qp): what does it depend on?"),
    "d": ("that is true only while no limit is active (the linear feedback of "
          "(eq-mpc-unconstrained)); with active limits the QP is solved again at every "
          "sample",
          "why does LinearMPC.step call a QP solver at all?"),
}


def check_qp_data_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`QP_DATA_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, default 1
        1 for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right letter.
    """
    return grade_choice(
        answer, QP_DATA_OPTIONS, "b", _QP_DATA_FEEDBACK, hint=hint,
        first_hint="look at which terms of the QP contain x, u(k-1) or R",
        success="H depends only on the model and the weights, so it is factored once; "
                "f and the limits' right-hand sides carry the estimate, the last input "
                "and the reference. That is what makes a warm-started solver fast.")


# ------------------------------------------------------------------ the exact penalty
def soft_limit_slack(reference: float, y_max: float, rho: float) -> float:
    r"""The optimal slack of ``min (y - r)^2 + rho (eps^2 + eps)``, ``y <= y_max + eps``.

    The one-variable version of the soft output limit: the output ``y`` is free, the
    reference ``r`` may lie beyond the limit. With the limit hard the multiplier of
    ``y <= y_max`` is ``lam = 2 max(r - y_max, 0)``; the soft problem has ``eps = 0``
    when ``rho >= lam`` (the exact penalty) and otherwise, from stationarity in ``eps``
    with ``y = y_max + eps``, ``eps = (lam - rho) / (2 (1 + rho))``.

    Parameters
    ----------
    reference, y_max : float
        ``r`` and the limit.
    rho : float
        The slack weight, > 0.

    Returns
    -------
    float
        The optimal ``eps >= 0``.
    """
    lam = 2.0 * max(reference - y_max, 0.0)
    return max(lam - rho, 0.0) / (2.0 * (1.0 + rho))


def _slack_cases() -> list[tuple[float, float, float]]:
    """(r, y_max, rho): below and above the threshold, and a reference inside the limit."""
    return [(30.0, 25.0, 1.0), (30.0, 25.0, 20.0), (12.0, 10.0, 3.0), (5.0, 10.0, 0.5),
            (-2.0, -3.0, 0.25), (40.0, 25.0, 29.0), (40.0, 25.0, 31.0)]


def check_soft_limit_slack(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(reference, y_max, rho) -> eps``, the optimal slack of one soft limit.

    Parameters
    ----------
    func : callable
        The student's function (see :func:`soft_limit_slack` for the problem).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if it agrees with :func:`soft_limit_slack` to 1e-9 (absolute) on a set of
        cases below and above the exact-penalty threshold.
    """
    more = tiered_hint((
        "first solve the problem with the limit hard and find its Lagrange multiplier; "
        "then compare it with rho",
        "with the limit hard, y = y_max when r > y_max and the multiplier is the slope of "
        "(y - r)^2 there; with the limit soft and the slack positive, y = y_max + eps: "
        "set the derivative in eps to zero"), hint)
    for r, ymax, rho in _slack_cases():
        at = f"for r = {r:g}, y_max = {ymax:g}, rho = {rho:g}"
        ok, out = call_student(func, r, ymax, rho, what="your function")
        if not ok:
            return False
        if out is None:
            return fail(f"{at} your function returned None: did you forget to return?",
                        more)
        try:
            got = float(np.asarray(out, dtype=float).reshape(()))
        except (TypeError, ValueError):
            return fail(f"{at} your function returned {type(out).__name__}, not one number"
                        + (": did you forget to return?" if out is None else ""), more)
        if isinstance(out, (bool, np.bool_)) or not np.isfinite(got):
            return fail(f"{at} your function returned {out!r:.40}, not a finite slack", more)
        expected = soft_limit_slack(r, ymax, rho)
        if abs(got - expected) <= 1e-9:
            continue
        if got < -1e-12:
            return fail(f"{at} your slack is negative; a slack relaxes the limit, "
                        "eps >= 0", more)
        if expected == 0.0:
            return fail(f"{at} your slack is positive, but here the limit is met for free: "
                        "the penalty is exact at this rho, or the reference is inside the "
                        "limit", more)
        if got == 0.0:
            return fail(f"{at} your slack is zero, but here rho is below the hard "
                        "problem's multiplier, so relaxing the limit pays", more)
        lam = 2.0 * max(r - ymax, 0.0)
        if abs(got - lam / (2.0 * (1.0 + rho))) <= 1e-9:
            return fail(f"{at} your slack leaves out the linear term rho eps of the "
                        "penalty: that is the quadratic penalty, which is never exact", more)
        if abs(got - expected) <= 0.05 * abs(expected):
            return fail(f"{at} your slack is close but "
                        + miss_text(got, expected, atol=1e-9), more)
        return fail(f"{at} your slack is not the optimum of the soft problem", more)
    return succeed("the slack is zero exactly when rho is at least the hard problem's "
                   "multiplier 2 (r - y_max): the exact-penalty threshold. Below it the "
                   "optimum relaxes a limit it could meet.")
