"""Checks for the exercises of chapter 18 (The estimator from scratch).

* :func:`check_kalman_gains`: a function that iterates the filter Riccati recursion
  to its steady state and returns ``(P, M, L)``, i.e. ``Sigma^-``, ``K_f`` and ``K_pr``;
* :func:`check_output_model_choice`: a conceptual choice, why the output disturbance
  model is slow on this robot (feedback on each option);
* :func:`check_offset_free_condition`: a function that tests the rank condition under
  which a disturbance model allows offset-free tracking;
* :func:`check_slowest_time_constant`: a function that turns a filter's poles into its
  slowest time constant in seconds;
* :func:`check_separation_loop`: a function that closes an LQR around the estimator
  and the plant with python-control.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none prints
the expected value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from ..mpc import KalmanFilter
from ..paper import paper_model
from ._common import call_student, fail, grade_choice, succeed, tiered_hint

__all__ = [
    "OUTPUT_MODEL_OPTIONS",
    "check_kalman_gains",
    "check_offset_free_condition",
    "check_output_model_choice",
    "check_separation_loop",
    "check_slowest_time_constant",
    "offset_free_condition",
    "slowest_time_constant",
]

_DT = 0.05


def _matrix(value: Any) -> NDArray[np.float64] | None:
    """A finite 2-D float array, or None."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 2 or not np.all(np.isfinite(arr)):
        return None
    return arr


def _close(a: NDArray, b: NDArray, rtol: float = 1e-6) -> bool:
    return a.shape == b.shape and bool(
        np.allclose(a, b, rtol=rtol, atol=rtol * max(1.0, float(np.abs(b).max())))
    )


def _paper_discrete() -> tuple[NDArray, NDArray, NDArray]:
    sysd = ct.c2d(paper_model(coordinates="joint"), _DT)
    return np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(sysd.C)


def _filter_cases() -> list[tuple[str, NDArray, NDArray, NDArray, NDArray]]:
    """(description, A, C, W, R) of the systems the gain check uses (``R`` is ``Sigma_v``)."""
    rng = np.random.default_rng(18)
    A2 = rng.normal(size=(3, 3))
    A2 *= 1.1 / np.abs(np.linalg.eigvals(A2)).max()
    C2 = rng.normal(size=(2, 3))
    G2 = rng.normal(size=(3, 2))
    Ad, Bd, Cd = _paper_discrete()
    return [
        ("a random walk measured in noise (A = C = W = R = 1)",
         np.eye(1), np.eye(1), np.eye(1), np.eye(1)),
        ("an unstable 3-state system with 2 outputs", A2, C2, G2 @ G2.T,
         np.diag([0.5, 2.0])),
        ("the paper's model in joint coordinates (noise on the torques, 1 deg^2 on the "
         "angles)", Ad, Cd, Bd @ Bd.T, np.eye(3)),
    ]


def check_kalman_gains(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(A, C, W, R) -> (P, M, L)``, the steady-state Kalman filter.

    ``W = B_w Sigma_w B_w^T`` is the process-noise covariance of the state and
    ``R = Sigma_v`` that of the measurements. ``P`` is the steady-state prior covariance
    ``Sigma^-`` (of ``x(k|k-1)``), ``M`` the measurement-update gain ``K_f`` and ``L``
    the predictor gain ``K_pr = A K_f``. They are compared
    with :class:`~deltalib.mpc.KalmanFilter` (relative tolerance 1e-6) on three
    systems, one of them the paper's model.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``P``, ``M`` and ``L`` are right on every system.
    """
    for what, A, C, W, R in _filter_cases():
        ok, got = call_student(func, A, C, W, R, what="my_kalman_gains(A, C, W, R)")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {what}: did you forget to return?",
                        "end it with return P, M, L")
        try:
            P, M, L = got
        except (TypeError, ValueError):
            return fail(f"your function returned {type(got).__name__}, not three matrices "
                        f"(P, M, L), for {what}", "end it with return P, M, L")
        P, M, L = _matrix(P), _matrix(M), _matrix(L)
        n, ny = A.shape[0], C.shape[0]
        for name, value, shape in (("P", P, (n, n)), ("M", M, (n, ny)), ("L", L, (n, ny))):
            if value is None or value.shape != shape:
                return fail(f"{name} for {what} should be a finite matrix of shape {shape}",
                            "P is n x n, M and L are n x ny; check the transposes in "
                            "P C^T (C P C^T + R)^-1")
        kf = KalmanFilter(A, C, W, R)
        P_ref, M_ref, L_ref = kf.covariance, kf.gain, kf.predictor_gain
        if not _close(P, P_ref):
            if _close(P, P_ref - M_ref @ C @ P_ref):
                return fail(f"your P for {what} is the filtered covariance (of x(k|k)), not "
                            "the prior one (of x(k|k-1))", tiered_hint((
                                "return the covariance after the prediction step",
                                "after the update P_f = (I - M C) P comes the prediction "
                                "P = A P_f A^T + W; return that P"), hint))
            if np.abs(P).max() < 1e-2 * np.abs(P_ref).max():
                return fail(f"your P for {what} shrinks to zero", tiered_hint((
                    "the prediction step adds the process noise W",
                    "P_next = A (P - M C P) A^T + W; without + W the filter trusts its "
                    "model forever"), hint))
            return fail(f"your P for {what} is not the steady state of the filter Riccati "
                        "recursion", tiered_hint((
                            "iterate the update and the prediction until P stops changing",
                            "start from P = W (or I), then repeat M = P C^T inv(C P C^T + R); "
                            "P = A (P - M C P) A^T + W until the change is below 1e-12 "
                            "(a few hundred iterations; more for slow systems)"), hint))
        if not _close(M, M_ref):
            if _close(M, L_ref):
                return fail(f"your M for {what} is the predictor gain", tiered_hint((
                    "M is the measurement-update gain, without the factor A",
                    "M = P C^T inv(C P C^T + R) and L = A M"), hint))
            return fail(f"your M for {what} is not the measurement-update gain", tiered_hint((
                "M weighs the innovation by the prior covariance and the innovation "
                "covariance", "M = P C^T inv(C P C^T + R), with P the prior covariance"),
                hint))
        if not _close(L, L_ref):
            if _close(L, M_ref):
                return fail(f"your L for {what} equals M", tiered_hint((
                    "the predictor gain also propagates the correction one sample ahead",
                    "L = A M"), hint))
            return fail(f"your L for {what} is not the predictor gain", tiered_hint((
                "L is the gain of x(k+1|k) = A x(k|k-1) + B u + L (y - C x(k|k-1))",
                "L = A M"), hint))
    return succeed("P, M and L match the steady-state Kalman filter (and so control.dlqe) "
                   "on all three systems.")


#: The options of :func:`check_output_model_choice`: why the output disturbance model
#: estimates a torque disturbance slowly on the paper's robot.
OUTPUT_MODEL_OPTIONS: dict[str, str] = {
    "a": "The output integrators are unobservable, so the filter cannot estimate them.",
    "b": "The augmented pair is observable but nearly loses rank at z = 1: a constant "
         "output offset looks almost like the plant's own slow modes, so the filter "
         "needs a long time to tell them apart.",
    "c": "The measurement noise covariance is too large for the output model.",
    "d": "The output model has more integrators than there are measured outputs.",
}

_CHOICE_FEEDBACK = {
    "a": ("if they were unobservable at z = 1 the PBH test would fail and the filter "
          "could not be designed at all (KalmanFilter would raise); "
          "pbh_unobservable_modes returns nothing for the output model",
          "look at what pbh_unobservable_modes says, then at how close the PBH matrix "
          "comes to losing rank (its smallest singular value)"),
    "c": ("both models use the same measurement covariance R, and the input model is "
          "fast with it", "compare the two models with the same R: what else differs?"),
    "d": ("both models have three integrators, one per measured angle: nd = ny = 3",
          "count the columns of B_d for each model"),
}


def check_output_model_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`OUTPUT_MODEL_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        One of ``"a"``, ``"b"``, ``"c"``, ``"d"``.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right option.
    """
    return grade_choice(
        answer, OUTPUT_MODEL_OPTIONS, "b", _CHOICE_FEEDBACK, hint=hint, name="my_choice",
        first_hint=("the filter can be designed, and its slowest poles sit near the plant's own "
                    "modes near z = 1"),
        wrong="option {letter!r} does not hold: {why}",
        success=("the output offset is observable, but only just: the PBH matrix at z = 1 is "
                 "nearly rank deficient, and the filter's poles stay near the plant's slow "
                 "modes."))


# ------------------------------------------------------------------ rank condition
def offset_free_condition(A: Any, C: Any, Bd: Any, Dd: Any) -> bool:
    """The reference answer: ``rank [[I - A, -Bd], [C, Dd]] == nx + nd``.

    Parameters
    ----------
    A, C : array_like
        The plant's discrete state and output matrices.
    Bd, Dd : array_like
        How the disturbance integrators enter the state and the outputs.

    Returns
    -------
    bool
        True when the augmented model is detectable at ``z = 1`` (the condition of
        Pannocchia & Rawlings 2003 for an offset-free disturbance model, given a
        detectable plant).
    """
    A, C, Bd, Dd = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, C, Bd, Dd))
    nx, nd = A.shape[0], Bd.shape[1]
    M = np.block([[np.eye(nx) - A, -Bd], [C, Dd]])
    return bool(np.linalg.matrix_rank(M) == nx + nd)


def _condition_cases() -> list[tuple[str, tuple[NDArray, ...]]]:
    Ad, Bu, Cd = _paper_discrete()
    nx, ny = Ad.shape[0], Cd.shape[0]
    # a plant with a zero at z = 1: y(z) = (z - 1) / ((z - 0.5)(z - 0.2)) u
    Az = np.array([[0.7, -0.1], [1.0, 0.0]])
    Bz = np.array([[1.0], [0.0]])
    Cz = np.array([[1.0, -1.0]])
    # a plant with a pole at z = 1 (an integrator) and an output disturbance
    Ai = np.array([[1.0, 0.05], [0.0, 0.9]])
    Ci = np.array([[1.0, 0.0]])
    extra = np.zeros((ny, 1))
    extra[0, 0] = 1.0
    return [
        ("the paper's model with output integrators",
         (Ad, Cd, np.zeros((nx, ny)), np.eye(ny))),
        ("the paper's model with input integrators", (Ad, Cd, Bu, np.zeros((ny, ny)))),
        ("the paper's model with input integrators and one more output integrator "
         "(nd = 4 > ny = 3)", (Ad, Cd, np.hstack([Bu, np.zeros((nx, 1))]),
                               np.hstack([np.zeros((ny, ny)), extra]))),
        ("a plant with a zero at z = 1 and an input integrator",
         (Az, Cz, Bz, np.zeros((1, 1)))),
        ("a plant with a pole at z = 1 (an integrator) and an output integrator",
         (Ai, Ci, np.zeros((2, 1)), np.eye(1))),
        ("the same integrating plant with an input integrator",
         (Ai, Ci, np.array([[0.0], [1.0]]), np.zeros((1, 1)))),
    ]


def check_offset_free_condition(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(A, C, Bd, Dd) -> bool``, the offset-free rank condition.

    The function must say whether ``[[I - A, -Bd], [C, Dd]]`` has full column rank
    ``nx + nd`` (see :func:`offset_free_condition`), on six disturbance models, some of
    which fail it.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the function answers right on every model.
    """
    for what, args in _condition_cases():
        ok, got = call_student(func, *args, what="offset_free(A, C, Bd, Dd)")
        if not ok:
            return False
        if not isinstance(got, (bool, np.bool_)):
            return fail(f"your function returned {got!r:.40} for {what}; it should return "
                        "True or False", "return a comparison, e.g. rank == nx + nd")
        expected = offset_free_condition(*args)
        if bool(got) != expected:
            if expected:
                return fail(f"your function says {what} fails the condition, but it holds",
                            tiered_hint(("the matrix has nx + nd columns: compare its rank with "
                                   "that, not with the number of rows",
                                   "np.linalg.matrix_rank(np.block([[I - A, -Bd], [C, Dd]])) "
                                   "== nx + nd, with I of size nx"), hint))
            return fail(f"your function says {what} meets the condition, but it does not",
                        tiered_hint(("a steady state of the augmented model must pin down both "
                               "x and d from y; test the whole block matrix",
                               "stack [I - A, -Bd] over [C, Dd] (note the minus sign and "
                               "I - A, not A) and compare its rank with nx + nd; with "
                               "nd > ny it can never be full"), hint))
    return succeed("your function tells the disturbance models that allow offset-free "
                   "tracking from those that do not, including nd > ny and zeros or "
                   "poles at z = 1.")


# ------------------------------------------------------------------ time constant
def slowest_time_constant(kf: KalmanFilter, dt: float) -> float:
    """The reference answer: ``-dt / ln max |z|`` over the filter's poles, in s.

    Parameters
    ----------
    kf : KalmanFilter
        The filter.
    dt : float
        Its sample time, s.

    Returns
    -------
    float
        The slowest time constant of the estimation error, s.
    """
    return float(-dt / np.log(np.abs(kf.poles).max()))


def _time_constant_cases() -> list[tuple[str, KalmanFilter, float]]:
    Ad, Bu, Cd = _paper_discrete()
    ny = Cd.shape[0]
    nx = Ad.shape[0]
    out_A = np.block([[Ad, np.zeros((nx, ny))], [np.zeros((ny, nx)), np.eye(ny)]])
    out_C = np.hstack([Cd, np.eye(ny)])
    G = np.block([[Bu, np.zeros((nx, ny))], [np.zeros((ny, ny)), np.eye(ny)]])
    return [
        ("the paper's model, noise on the torques, dt = 0.05 s",
         KalmanFilter(Ad, Cd, np.eye(3), np.eye(3), noise_input=Bu), 0.05),
        ("the paper's model with output integrators, dt = 0.05 s",
         KalmanFilter(out_A, out_C, np.eye(6), np.eye(3), noise_input=G), 0.05),
        ("a scalar random walk, dt = 0.2 s",
         KalmanFilter([[1.0]], [[1.0]], [[0.01]], [[1.0]]), 0.2),
    ]


def check_slowest_time_constant(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(kf, dt) -> float``, the slowest time constant of a filter, in s.

    Parameters
    ----------
    func : callable
        The student's function; ``kf`` is a :class:`~deltalib.mpc.KalmanFilter`.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the function gives ``-dt / ln max|z|`` (relative tolerance 1e-6) on
        three filters.
    """
    for what, kf, dt in _time_constant_cases():
        ok, got = call_student(func, kf, dt, what="slowest_time_constant(kf, dt)")
        if not ok:
            return False
        try:
            value = float(got)
        except (TypeError, ValueError):
            return fail(f"your function returned {got!r:.40} for {what}; it should return "
                        "one number of seconds", "return a float")
        if not np.isfinite(value):
            return fail(f"your function returned {value} for {what}", "return a finite float")
        expected = slowest_time_constant(kf, dt)
        if abs(value - expected) <= 1e-6 * expected:
            continue
        z = np.abs(kf.poles)
        fastest = float(-dt / np.log(z.min()))
        if abs(value - fastest) <= 1e-6 * fastest:
            return fail(f"for {what}, you give the time constant of the fastest pole",
                        tiered_hint(("the slowest pole is the one closest to the unit circle",
                               "use np.abs(kf.poles).max()"), hint))
        if abs(value - expected / dt) <= 1e-6 * expected / dt:
            return fail(f"for {what}, your time constant is in samples, not seconds",
                        tiered_hint(("multiply by the sample time", "tau = -dt / ln|z|"), hint))
        if value < 0:
            return fail(f"for {what}, your time constant is negative",
                        tiered_hint(("ln|z| < 0 for a stable pole", "tau = -dt / ln|z|"), hint))
        return fail(f"for {what}, your time constant is not -dt / ln|z| of the slowest pole",
                    tiered_hint(("a pole z decays as |z|^k = exp(-k dt / tau)",
                           "tau = -dt / np.log(np.abs(kf.poles).max()); the approximation "
                           "dt / (1 - |z|) is close for |z| near 1 but not equal"), hint))
    return succeed("your function gives the slowest time constant of each filter.")


# ------------------------------------------------------------------ separation
def _separation_case() -> tuple[ct.StateSpace, KalmanFilter, NDArray]:
    Ad, Bu, Cd = _paper_discrete()
    plant = ct.ss(Ad, Bu, Cd, 0, _DT, inputs=[f"u[{i}]" for i in range(3)],
                  outputs=[f"y[{i}]" for i in range(3)], name="plant")
    kf = KalmanFilter(Ad, Cd, np.eye(3), np.eye(3), B=Bu, noise_input=Bu)
    K, _, _ = ct.dlqr(Ad, Bu, Cd.T @ Cd, 0.1 * np.eye(3))
    return plant, kf, np.asarray(K)


def _same_poles(got: NDArray, expected: NDArray, tol: float = 1e-6) -> bool:
    """Whether two multisets of poles agree (greedy matching, tolerance ``tol``)."""
    if got.shape != expected.shape:
        return False
    left = list(expected)
    for z in got:
        d = [abs(z - w) for w in left]
        k = int(np.argmin(d))
        if d[k] > tol:
            return False
        left.pop(k)
    return True


def check_separation_loop(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(plant, kf, K) -> control.StateSpace``: LQR + estimator + plant.

    ``plant`` is a discrete StateSpace with inputs ``u[i]`` and outputs ``y[i]``,
    ``kf`` a :class:`~deltalib.mpc.KalmanFilter` of it, ``K`` an LQR gain; the loop is
    ``u = -K x(k|k)``. The check compares the closed loop's poles with the regulator's
    and the estimator's (the separation principle) and its number of states.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the closed loop has ``2 n`` states and the poles
        ``eig(A - B K)`` together with ``kf.poles``.
    """
    plant, kf, K = _separation_case()
    ok, got = call_student(func, plant, kf, K, what="closed_loop(plant, kf, K)")
    if not ok:
        return False
    if not isinstance(got, ct.StateSpace):
        return fail(f"your function returned {type(got).__name__}; it should return a "
                    "control.StateSpace (the closed loop)", tiered_hint((
                        "build it with ct.interconnect",
                        "ct.interconnect([plant, kf.as_statespace(plant.dt), gain], "
                        "inplist=[], outlist=plant.output_labels), with gain a static "
                        "ct.ss block u = -K xhat"), hint))
    n = plant.nstates
    try:
        poles = np.asarray(got.poles(), dtype=complex)
    except Exception:  # noqa: BLE001 - any broken object becomes feedback
        return fail("the poles of your closed loop cannot be computed",
                    "return the result of ct.interconnect")
    if got.nstates != 2 * n:
        return fail(f"your closed loop has {got.nstates} states; plant and estimator "
                    f"together have {2 * n}", tiered_hint((
                        "include the estimator block, and the plant (not its state feedback)",
                        "feed the plant's y into the estimator and the estimator's "
                        "xhat into u = -K xhat; do not feed back the true state"), hint))
    reg = np.linalg.eigvals(plant.A - plant.B @ K)
    expected = np.r_[reg, kf.poles]
    if not _same_poles(poles, expected):
        if _same_poles(poles, np.r_[np.linalg.eigvals(plant.A + plant.B @ K), kf.poles]):
            return fail("your loop has positive feedback", tiered_hint((
                "the law is u = -K xhat", "the static block's D matrix is -K"), hint))
        return fail("the poles of your closed loop are not those of a plant with "
                    "u = -K x(k|k)", tiered_hint((
                        "connect y -> estimator -> gain -> u, and u back into the "
                        "estimator too", "the estimator block has inputs [y; u]: its "
                        "u[i] inputs must receive the same torques as the plant"), hint))
    return succeed("your closed loop has the regulator's poles and the estimator's "
                   "poles, and no others: the separation principle.")
