"""Checks for the exercises of chapter 9 (Poles, controllability and observability).

* :func:`check_discrete_poles`: a function that gives the poles of a model sampled with
  a zero-order hold (tried on several models and sample times);
* :func:`check_dlqr_gain`: a function that computes a discrete LQR gain (tried on the
  paper's model and ours, with several weights and sample times);
* :func:`check_rise_time`: a function that measures the 10-90 % rise time of a step
  response (tried on responses of several shapes, sizes and signs);
* :func:`check_sampling_choice`: how to choose the sample time (a choice among
  :data:`SAMPLING_OPTIONS`).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False; ``hint=2`` gives a more detailed hint. None of them
raises on a wrong answer, and no message of a wrong answer prints a value that passes.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from .. import paper as _paper
from ..linear import linearize
from ..metrics import step_metrics
from ..robot import DeltaRobot
from ._common import call_student, fail, grade_choice, miss_text, succeed, tiered_hint

__all__ = [
    "SAMPLING_OPTIONS",
    "check_discrete_poles",
    "check_dlqr_gain",
    "check_rise_time",
    "check_sampling_choice",
]


@lru_cache(maxsize=1)
def _our_model() -> ct.StateSpace:
    return linearize(DeltaRobot.preset("book_default"), np.radians([10.0, -5.0, 20.0]))


def _not_a_function(value: Any, what: str, signature: str) -> bool:
    return fail(f"pass the function {what} itself, not a {type(value).__name__}: the "
                "check calls it on other models and sample times too, so a fixed answer "
                "cannot pass",
                f"define def {signature}: ... return ..., then pass {what}")


def _as_poles(value: Any) -> NDArray[np.complex128] | None:
    if value is None or isinstance(value, (bool, str)) or callable(value):
        return None
    try:
        arr = np.asarray(value, dtype=complex).ravel()
    except (TypeError, ValueError):
        return None
    return arr if arr.size and np.all(np.isfinite(arr)) else None


def _matched(got: NDArray, ref: NDArray) -> float:
    """Largest distance between two sets of points, after pairing them up optimally.

    Relative to the size of the reference point when that exceeds 1 (written by hand:
    an optimal assignment with scipy, as pole order is arbitrary).
    """
    if got.shape != ref.shape or not np.all(np.isfinite(ref)):
        return math.inf
    cost = np.abs(got[:, None] - ref[None, :]) / np.maximum(1.0, np.abs(ref))[None, :]
    i, j = linear_sum_assignment(cost)
    return float(cost[i, j].max())


# ------------------------------------------------------------------ discrete poles
def check_discrete_poles(func: Any, hint: int = 1) -> bool:
    """Check a function that returns the poles of a model sampled with a zero-order hold.

    Parameters
    ----------
    func : callable
        ``func(sys, dt) -> poles``: ``sys`` a continuous ``control.StateSpace``, ``dt``
        the sample time in s, ``poles`` an array of the sampled model's poles (any
        order). Tried on the paper's model at 10 ms and 50 ms and on ours at 20 ms.
    hint : int, default 1
        1 says what differs; 2 says more.

    Returns
    -------
    bool
        True if the poles equal those of ``control.c2d(sys, dt)``, that is ``exp(p dt)``
        for each continuous pole ``p``, to 1e-6 in every case.
    """
    hints = ("a zero-order hold maps each continuous pole p to an exact function of p and "
             "dt; sample the model first, then take its poles",
             "python-control has a function that samples a continuous model with a "
             "zero-order hold; the poles of the model it returns are the discrete poles")
    if not callable(func):
        return _not_a_function(func, "my_discrete_poles", "my_discrete_poles(sys, dt)")
    cases = (("the paper's model", _paper.paper_model(), 0.01),
             ("the paper's model", _paper.paper_model(), 0.05),
             ("our model", _our_model(), 0.02))
    for name, sys, dt in cases:
        ok, value = call_student(func, sys, dt, what="my_discrete_poles(sys, dt)")
        if not ok:
            return False
        z = _as_poles(value)
        if z is None:
            return fail(f"my_discrete_poles(sys, dt) should return an array of (complex) "
                        f"numbers, got {type(value).__name__}", tiered_hint(hints, hint))
        p = np.asarray(ct.poles(sys), dtype=complex)
        ref = np.exp(p * dt)
        at = f" (for {name}, dt = {dt:g} s)"
        if z.size != ref.size:
            return fail(f"your function gives {z.size} poles{at}; a sampled model has one "
                        "per state", tiered_hint(hints, hint))
        with np.errstate(over="ignore", invalid="ignore"):
            if _matched(z, ref) < 1e-6:
                continue
            if _matched(z, p) < 1e-4:
                return fail(f"these are the continuous-time poles p, in 1/s{at}: the model "
                            "has not been sampled", tiered_hint(hints, hint))
            if _matched(z, 1 + p * dt) < 1e-6:
                return fail(f"these are 1 + p dt, the forward Euler approximation{at}",
                            tiered_hint(("a zero-order hold is exact, not a first-order "
                                         "approximation", hints[1]), hint))
            for factor in (1e3, 1e-3):
                if _matched(z, np.exp(p * dt * factor)) < 1e-6:
                    return fail(f"these poles belong to a sample time {factor:g} times "
                                f"the one passed{at}: a unit slip?",
                                "the sample time dt is in seconds (10 ms = 0.01 s)")
            if _matched(z, np.exp(-p * dt)) < 1e-6 and _matched(ref, np.exp(-p * dt)) > 1e-6:
                return fail(f"these are exp(-p dt){at}: the sign of the exponent",
                            tiered_hint(hints, hint))
        return fail(f"some of your poles are not poles of the model sampled every dt{at}",
                    tiered_hint(hints, hint))
    return succeed("z = exp(p dt) for every pole, for each model and sample time: the "
                   "unstable pole stays outside the unit circle after sampling, the "
                   "undamped ones stay on it.")


# ------------------------------------------------------------------ dlqr
def _lqr_cases() -> tuple[tuple[str, ct.StateSpace, float, NDArray, NDArray], ...]:
    q1, r1 = np.diag([100.0] * 3 + [1.0] * 3), np.eye(3)
    q2, r2 = np.diag([10.0, 20.0, 30.0, 0.1, 0.2, 0.3]), 0.5 * np.eye(3)
    return (("the paper's model in joint coordinates", _paper.paper_model("joint"), 0.01,
             q1, r1),
            ("the paper's model in joint coordinates", _paper.paper_model("joint"), 0.05,
             q2, r2),
            ("our model", _our_model(), 0.02, q2, r1))


def check_dlqr_gain(func: Any, hint: int = 1) -> bool:
    """Check a function that computes the discrete LQR gain of a continuous model.

    The gain minimises ``sum x_k' Q_x x_k + u_k' Q_u u_k`` for ``sys`` sampled with a
    zero-order hold every ``dt`` seconds, with the feedback ``u = -K x``
    (python-control's sign convention).

    Parameters
    ----------
    func : callable
        ``func(sys, dt, Q, R) -> K`` with K of shape (nu, nx), ``Q = Q_x`` and ``R = Q_u``
        (python-control's names). Tried on the paper's model
        in joint coordinates and on ours, with two sets of weights and three sample
        times.
    hint : int, default 1
        1 says what differs; 2 says more.

    Returns
    -------
    bool
        True if ``K`` equals ``control.dlqr(control.c2d(sys, dt), Q, R)[0]`` to a
        relative 1e-5 in every case.
    """
    hints = ("the gain must be designed for the sampled model, with the sign convention "
             "u = -K x",
             "sample the model with a zero-order hold first, then use python-control's "
             "discrete-time LQR function and keep its gain as it is: the minus sign belongs "
             "to the feedback law")
    if not callable(func):
        return _not_a_function(func, "my_dlqr_gain", "my_dlqr_gain(sys, dt, Q, R)")
    for name, sys, dt, q, r in _lqr_cases():
        ok, value = call_student(func, sys, dt, q.copy(), r.copy(),
                                 what="my_dlqr_gain(sys, dt, Q, R)")
        if not ok:
            return False
        try:
            k = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            k = None
        if value is None or isinstance(value, (bool, str)) or k is None:
            return fail("my_dlqr_gain(sys, dt, Q, R) should return a 3 x 6 array, got "
                        f"{type(value).__name__}", tiered_hint(hints, hint))
        at = f" (for {name}, dt = {dt:g} s)"
        if k.shape == (6, 3):
            return fail(f"the gain has shape (6, 3){at}: it is transposed",
                        "u = -K x maps 6 states to 3 torques, so K is 3 x 6")
        if k.shape != (3, 6) or not np.all(np.isfinite(k)):
            return fail(f"the gain should be a finite 3 x 6 array{at}, got shape {k.shape}",
                        tiered_hint(hints, hint))
        sysd = ct.c2d(sys, dt)
        ref = np.asarray(ct.dlqr(sysd, q, r)[0])

        def near(a: NDArray, b: NDArray) -> bool:
            return bool(np.allclose(a, b, rtol=1e-5, atol=1e-6 * np.abs(b).max()))

        if near(k, ref):
            continue
        if near(k, -ref):
            return fail(f"the gain has the wrong sign{at}",
                        tiered_hint(("python-control's convention is u = -K x", hints[1]),
                                    hint))
        if near(k, np.asarray(ct.lqr(sys, q, r)[0])):
            return fail(f"this is the continuous-time LQR gain{at}: designed for a "
                        "feedback that acts continuously, not every dt",
                        tiered_hint(hints, hint))
        with np.errstate(all="ignore"):
            radius = np.abs(np.linalg.eigvals(sysd.A - sysd.B @ k)).max()
        what = ("it stabilises the sampled model, but is not the optimal gain" if radius < 1
                else "with u = -K x it does not even stabilise the sampled model")
        return fail(f"the gain is not the LQR gain{at}: {what}", tiered_hint(hints, hint))
    return succeed("your function gives the discrete LQR gain for each model, sample time "
                   "and weights; u = -K x stabilises every sampled model.")


# ------------------------------------------------------------------ rise time
def _responses() -> tuple[tuple[str, NDArray, NDArray], ...]:
    """Step responses of several shapes: slow, fast, overshooting, downward."""
    t = np.linspace(0.0, 3.0, 3001)
    wn, zeta = 8.0, 0.3
    wd = wn * math.sqrt(1 - zeta**2)
    under = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                          * np.sin(wd * t))
    return (("a first-order response with time constant 0.2 s", t,
             1 - np.exp(-t / 0.2)),
            ("a first-order response from 5 to 8 with time constant 0.05 s", t,
             5 + 3 * (1 - np.exp(-t / 0.05))),
            ("an oscillating response that overshoots by 37 %", t, 2 * under),
            ("a step down from 10 to -20 (second order, no overshoot)", t,
             10 - 30 * (1 - (1 + 6 * t) * np.exp(-6 * t))))


def check_rise_time(func: Any, hint: int = 1) -> bool:
    """Check a function that measures the 10-90 % rise time of a step response.

    Parameters
    ----------
    func : callable
        ``func(t, y) -> float``: the time the response ``y`` (shape (n,), sampled at
        ``t``) takes to go from 10 % to 90 % of the way from its first value ``y[0]``
        to its final value ``y[-1]``, in s. Tried on responses of several shapes, sizes
        and signs.
    hint : int, default 1
        1 says what differs; 2 says more.

    Returns
    -------
    bool
        True if the result equals :func:`deltalib.metrics.step_metrics`' rise time to
        within 1.5 sample spacings, for every response tried.
    """
    hints = ("measure between two crossings, both defined from the first and the final "
             "value of the response (not from its largest value), for steps up and down",
             "normalise the response by the step it makes, so that it goes from 0 to 1 "
             "whether it rises or falls, then look for two first crossings")
    if not callable(func):
        return _not_a_function(func, "my_rise_time", "my_rise_time(t, y)")
    for name, t, y in _responses():
        ok, value = call_student(func, t.copy(), y.copy(), what="my_rise_time(t, y)")
        if not ok:
            return False
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                             np.integer)):
            return fail("my_rise_time(t, y) should return one number, the rise time in s, "
                        f"got {type(value).__name__}", tiered_hint(hints, hint))
        got = float(value)
        ref = step_metrics(t, y, float(y[-1])).rise_time
        tol = 1.5 * float(t[1] - t[0])
        at = f" (for {name})"
        if math.isfinite(got) and abs(got - ref) <= tol:
            continue
        if not math.isfinite(got):
            return fail(f"your function returns {got}{at}", tiered_hint(hints, hint))
        frac = (y - y[0]) / (y[-1] - y[0])
        reach = {lvl: float(t[np.argmax(frac >= lvl)]) for lvl in (0.1, 0.632, 0.9, 1.0)}
        if abs(got - reach[0.632]) <= tol:
            return fail(f"that is the time to 63 % of the step{at}, a time constant, "
                        "not the 10-90 % rise time", tiered_hint(hints, hint))
        if abs(got - reach[0.9]) <= tol:
            return fail(f"that is the time from the start to 90 %{at}: the rise time "
                        "starts at 10 %", tiered_hint(hints, hint))
        if abs(got - (ref / float(t[1] - t[0]))) <= 1.5:
            return fail(f"that looks like a number of samples, not a time in s{at}",
                        "multiply by the sample spacing, or take the times t[i] themselves")
        return fail(f"the rise time is {miss_text(got, ref, atol=tol, unit=' s')}{at}",
                    tiered_hint(hints, hint))
    return succeed("your rise time agrees with deltalib.metrics.step_metrics for slow, "
                   "fast, overshooting and downward steps.")


# ------------------------------------------------------------------ conceptual
SAMPLING_OPTIONS: dict[str, str] = {
    "a": "From the open-loop unstable pole alone: 10 to 30 samples per unstable time "
         "constant, whatever the controller does.",
    "b": "From the closed loop: several samples per closed-loop rise time, or a sampling "
         "frequency 10 to 30 times the closed-loop bandwidth (and that loop must in turn "
         "be faster than the unstable pole).",
    "c": "As short as the hardware allows: a shorter sample time always gives a better "
         "controller.",
    "d": "From Nyquist: any sample time below pi / |p| for the fastest open-loop pole p "
         "is enough.",
}

_SAMPLING_FEEDBACK = {
    "a": ("the sample time must resolve what the controller makes the loop do; the "
          "unstable pole only says how fast the loop must at least be, and a fast design "
          "needs more samples than the pole asks for",
          "compare the paper's closed-loop rise time with its unstable time constant"),
    "c": ("a shorter sample time leaves less time per step for the optimisation, makes a "
          "horizon of p steps look less far ahead, and crowds the discrete poles at z = 1",
          "what does the MPC have to do within each sample, and what does p steps cover?"),
    "d": ("Nyquist's limit is about reconstructing a signal, not about controlling it: at "
          "two samples per period a loop has almost no phase left",
          "how many samples per rise time does the chapter's rule of thumb ask for?"),
}


def check_sampling_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`SAMPLING_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, default 1
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the rule the chapter uses.
    """
    return grade_choice(
        answer, SAMPLING_OPTIONS, "b", _SAMPLING_FEEDBACK, hint=hint,
        success="the sample time follows the closed loop the controller is meant to "
                "produce. The unstable pole enters through that loop, which must be faster "
                "than it; for the paper's loop 50 ms meets the rule, at its coarse end.",
        first_hint="reread the section on the choice of the sample time")
