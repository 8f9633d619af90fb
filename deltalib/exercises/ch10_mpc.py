"""Checks for the exercises of chapter 10 (MPC design).

* :func:`check_prediction_matrices`: the condensed prediction ``Y = S_x x + ... +
  Theta dU`` of a small discrete model, with the control horizon's blocking;
* :func:`check_unconstrained_gain`: the gain of the first move of an unconstrained MPC,
  from the normal equations of its least-squares cost.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import paper as _paper
from ..mpc import LinearMPC, prediction_matrices
from ._common import as_array, call_student, close, fail, succeed

__all__ = ["check_prediction_matrices", "check_unconstrained_gain", "unconstrained_gain"]


def _prediction_cases() -> list[tuple[str, NDArray, NDArray, NDArray, int, int]]:
    """Small test systems: a double integrator, and two random multivariable ones."""
    rng = np.random.default_rng(10)
    cases = [(
        "the double integrator A = [[1, 1], [0, 1]], B = [[0.5], [1]], C = [[1, 0]]"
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


def check_prediction_matrices(func: Callable[..., Any]) -> bool:
    """Check a student's ``func(A, B, C, p, m) -> (Sx, Theta)``.

    For ``x(k+1) = A x(k) + B u(k)``, ``y = C x``, inputs held after ``m`` moves, the
    stacked predictions ``Y = [y(k+1); ...; y(k+p)]`` are
    ``Y = Sx x(k) + Su u(k-1) + Theta dU`` with ``dU = [du(k); ...; du(k+m-1)]``.

    Parameters
    ----------
    func : callable
        ``func(A, B, C, p, m)`` returning the pair ``(Sx, Theta)`` of shapes
        ``(p ny, nx)`` and ``(p ny, m nu)``.

    Returns
    -------
    bool
        True if both agree with :func:`deltalib.mpc.prediction_matrices` on three
        small systems (a double integrator and two random ones) to 1e-6.
    """
    hint = ("row block i (i = 1..p) of Sx is C A^i; block (i, j) of Theta is the sum of "
            "C A^l B for l = 0 .. i-1-j (zero when j >= i): a move changes every later "
            "input, also those held after the m moves")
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
        sx = as_array(out[0], "Sx", (p * ny, nx), hint, at=at)
        if sx is None:
            return False
        th = as_array(out[1], "Theta", (p * ny, m * nu), hint, at=at)
        if th is None:
            return False
        if not close(sx, ref.Sx, rtol=1e-6, atol=1e-6):
            shifted = np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(p)])
            if close(sx, shifted, rtol=1e-6, atol=1e-6):
                return fail(f"Sx {at} starts at C A^0 = C: that is y(k), not y(k+1)",
                            "the predictions start one step ahead: row block i is C A^i, "
                            "i = 1..p")
            return fail(f"Sx {at} differs from the expected one (largest difference "
                        f"{np.abs(sx - ref.Sx).max():.3g})", hint)
        if not close(th, ref.Theta, rtol=1e-6, atol=1e-6):
            G = ref.G
            # the most frequent slips: the input matrix G itself (moves = inputs), and
            # blocking without holding the inputs after the m moves
            if m < p and close(th, G[:, :m * nu], rtol=1e-6, atol=1e-6):
                return fail(f"Theta {at} maps inputs, not moves: its blocks are C A^(i-1-j) B "
                            "(the matrix G of Y = Sx x + G U)",
                            "a move du(k+j) changes every later input u(k+j), u(k+j+1), ...: "
                            "sum the blocks, Theta = G T with u(k+j) = u(k-1) + du(k) + ... ")
            no_hold = G[:, :m * nu] @ np.kron(np.tril(np.ones((m, m))), np.eye(nu))
            if m < p and close(th, no_hold, rtol=1e-6, atol=1e-6):
                return fail(f"Theta {at} forgets that the inputs are held after the m moves: "
                            "the last move keeps acting until y(k+p)",
                            "u(k+j) = u(k-1) + du(k) + ... + du(k + min(j, m-1)) for every "
                            "j up to p-1")
            err = np.abs(th - ref.Theta)
            i, j = np.unravel_index(int(np.argmax(err)), err.shape)
            return fail(f"Theta {at} differs from the expected one (largest difference "
                        f"{err.max():.3g} in row {i}, column {j})", hint)
    ex = _prediction_cases()[0]
    ref = prediction_matrices(*ex[1:])
    return succeed("Sx and Theta match prediction_matrices on all three systems. For the "
                   f"double integrator Theta = {np.array2string(ref.Theta, precision=2)}"
                   ": its first column is the step response 0.5, 2, 4.5 of one move.")


def unconstrained_gain(mpc: LinearMPC) -> NDArray[np.float64]:
    """The gain of the first move of ``mpc`` without limits: ``du(k) = K (R - free)``.

    Without limits (and with ``input_weight = 0`` and no terminal cost) the QP is the
    least-squares problem ``min ||W_y (F + Theta dU)||^2 + ||W_du dU||^2`` with the
    free response error ``F = Sx x + Su u(k-1) - R``; its normal equations give
    ``dU = (Theta^T Q_y Theta + Q_du)^-1 Theta^T Q_y (R - Sx x - Su u(k-1))``,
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


def check_unconstrained_gain(func: Callable[..., Any]) -> bool:
    """Check a student's ``func(mpc) -> K``, the unconstrained first-move gain.

    Parameters
    ----------
    func : callable
        ``func(mpc)`` for a :class:`~deltalib.mpc.LinearMPC` (no limits, no input
        weight, no terminal cost), returning ``K`` of shape ``(nu, p ny)`` with
        ``du(k) = K (R - Sx x_hat - Su u(k-1))``.

    Returns
    -------
    bool
        True if ``K`` equals :func:`unconstrained_gain` on two controllers to 1e-6
        (relative), which also makes the first move equal to ``LinearMPC.step``'s.
    """
    hint = ("stack the weights per row (np.tile(mpc.output_weight, p) for Y, "
            "np.tile(mpc.rate_weight, m) for dU), square them (they multiply the error "
            "before squaring), solve (Theta^T Qy Theta + Qdu) dU = Theta^T Qy E and keep "
            "the first nu rows")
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
                if close(full[:nu], ref, rtol=1e-6, atol=1e-6):
                    return fail(f"K {at} has all {m * nu} rows, one per planned move",
                                "only the first move is applied (receding horizon): keep the "
                                "first nu rows, K[:nu]")
            except (TypeError, ValueError):
                pass
        k = as_array(out, "K", (nu, p * ny), hint, at=at)
        if k is None:
            return False
        if close(k, ref, rtol=1e-6, atol=1e-6):
            continue
        theta = mpc.prediction.Theta
        wy = np.tile(mpc.output_weight, p)
        wdu = np.tile(mpc.rate_weight, m)
        unsquared = np.linalg.solve(theta.T @ (wy[:, None] * theta) + np.diag(wdu),
                                    theta.T * wy[None, :])[:nu]
        if close(k, unsquared, rtol=1e-5, atol=1e-5):
            return fail(f"K {at} uses the weights unsquared",
                        "the cost is ||W (y - r)||^2: the weights multiply the error before "
                        "squaring, so Q = W**2")
        no_rate = np.linalg.lstsq(wy[:, None] * theta, np.diag(wy), rcond=None)[0][:nu]
        if close(k, no_rate, rtol=1e-5, atol=1e-5):
            return fail(f"K {at} leaves out the rate weight (a pure least-squares fit)",
                        "add Q_du = diag(np.tile(mpc.rate_weight, m))**2 to Theta^T Qy Theta")
        if close(k, -ref, rtol=1e-6, atol=1e-6):
            return fail(f"K {at} has the wrong sign",
                        "the move pushes the prediction towards the reference: "
                        "du = +K (R - free response)")
        err = np.abs(k - ref)
        return fail(f"K {at} differs from the expected gain (largest difference "
                    f"{err.max():.3g}, expected entries up to {np.abs(ref).max():.3g})", hint)
    mpc = _gain_cases()[0][1]
    K = unconstrained_gain(mpc)
    return succeed("K is the unconstrained MPC's gain on the predicted error: a linear "
                   f"feedback (here {K.shape[0]} x {K.shape[1]}). The controller only needs a "
                   "QP solver when a limit would be violated.")
