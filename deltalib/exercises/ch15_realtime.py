"""Checks for the exercises of chapter 15 (Real-time MPC).

* :func:`check_flop_count`: the floating-point operations of building the condensed
  QP's linear term for a horizon ``p``;
* :func:`check_budget`: the largest horizon whose predicted step time fits a budget,
  from measured times and a power-law fit;
* :func:`check_timing_summary`: the median and the 95th percentile of measured times;
* :func:`check_warm_start_choice`: a conceptual choice, what DAQP's warm start saves in
  the chapter's benchmark (feedback on each option).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none prints
the expected value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ._common import array_or_none, call_student, fail, grade_choice, succeed, tiered_hint

__all__ = [
    "WARM_START_OPTIONS",
    "check_budget",
    "check_flop_count",
    "check_timing_summary",
    "check_warm_start_choice",
    "largest_horizon",
    "linear_term_flops",
]


def linear_term_flops(p: int, m: int, nx: int, nu: int, ny: int) -> int:
    """Flops of ``f = Fx x + Fu u(k-1) + Fr vec(Y_r)`` (the reference answer).

    ``Fx`` is (m nu, nx), ``Fu`` (m nu, nu) and ``Fr`` (m nu, p ny); an (a, b)
    matrix-vector product costs ``a b`` multiplications and ``a (b - 1)`` additions, and
    adding the three products costs ``2 a`` more: ``2 a (nx + nu + p ny)`` in all, with
    ``a = m nu`` (the same as one product with ``[Fx Fu Fr]``, whose ``a`` additions of the
    constant term are counted too).

    Parameters
    ----------
    p, m : int
        Prediction and control horizons.
    nx, nu, ny : int
        Numbers of (augmented) states, inputs and outputs.

    Returns
    -------
    int
    """
    return 2 * m * nu * (nx + nu + p * ny)


def _as_int(value: Any, name: str) -> int | None:
    """An integer answer, or None with a message printed."""
    if value is None:
        fail(f"{name} is None: did you forget to return it?",
             "end your function with return ...")
        return None
    if isinstance(value, bool):
        fail(f"{name} should be a number, got {value!r}")
        return None
    try:
        v = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError):
        fail(f"{name} should be one number, got {value!r}",
             "return a single integer, not a list or an array of several values")
        return None
    if not math.isfinite(v):
        fail(f"{name} is {v}", "check for a division by zero or a log of a negative number")
        return None
    if v != round(v):
        fail(f"{name} should be a whole number, got {v}",
             "a count (of flops, of samples) is an integer: use int(...) or math.floor(...)")
        return None
    return int(round(v))


_FLOP_CASES = (  # (p, m, nx, nu, ny)
    (20, 20, 9, 3, 3),
    (10, 2, 9, 3, 3),
    (5, 5, 4, 1, 2),
    (40, 10, 12, 3, 6),
)


def check_flop_count(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(p, m, nx, nu, ny)``: flops of building the QP's linear term.

    The count must be exact (an integer) on four sets of dimensions.

    Parameters
    ----------
    func : callable
        The student's function returning the number of floating-point operations of
        ``f = Fx x + Fu u(k-1) + Fr vec(Y_r)``.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
    """
    for p, m, nx, nu, ny in _FLOP_CASES:
        at = f"for p={p}, m={m}, nx={nx}, nu={nu}, ny={ny}"
        ok, got = call_student(func, p, m, nx, nu, ny, what="your flop count")
        if not ok:
            return False
        value = _as_int(got, f"the flop count {at}")
        if value is None:
            return False
        expected = linear_term_flops(p, m, nx, nu, ny)
        if value == expected:
            continue
        a = m * nu
        if value == expected // 2:
            hints = ("count the additions as well as the multiplications",
                     "each entry of a matrix-vector product is a multiplication AND an"
                     " addition: count 2 flops per matrix entry")
        elif value == 2 * a * (nx + nu):
            hints = ("one of the three products is missing",
                     "the reference preview counts too: Fr has p ny columns")
        elif value == 2 * p * nu * (nx + nu + p * ny):
            hints = ("look at the number of rows of f",
                     "f has one row per free move, m nu rows (the control horizon m), not"
                     " p nu")
        elif value == 2 * a * (nx + nu + ny):
            hints = ("look at the number of columns of Fr",
                     "the preview holds p future references of ny outputs each: p ny "
                     "columns")
        else:
            hints = ("count the rows and the columns of the three matrices",
                     "f has m nu rows; its three matrices have nx, nu and p ny columns;"
                     " a product with an (a, b) matrix costs 2 a b flops here")
        side = "too high" if value > expected else "too low"
        return fail(f"the flop count {at} is {side}", tiered_hint(hints, hint))
    return succeed(
        "building the linear term costs 2 m nu (nx + nu + p ny) flops: with m = p it grows"
        " with the square of the horizon"
    )


def largest_horizon(horizons: Sequence[float], times: Sequence[float],
                    budget: float) -> int:
    """The reference answer of :func:`check_budget`.

    Fit ``log t = log a + b log p`` by least squares (:func:`numpy.polyfit`, degree 1)
    to the measured ``(horizon, time)`` pairs and return the largest integer horizon
    whose predicted time ``a p^b`` is within the budget (0 if none is).

    Parameters
    ----------
    horizons : sequence of float
        Measured horizons (> 0).
    times : sequence of float
        Measured times per step (s, > 0), one per horizon.
    budget : float
        The time budget in s.

    Returns
    -------
    int
    """
    b, loga = np.polyfit(np.log(np.asarray(horizons, dtype=float)),
                         np.log(np.asarray(times, dtype=float)), 1)
    if b <= 0:
        raise ValueError("largest_horizon: the time must grow with the horizon")
    p = (budget / math.exp(loga)) ** (1.0 / b)
    p_int = int(math.floor(p + 1e-9))
    return max(p_int, 0)


def _budget_cases() -> list[tuple[str, list[float], list[float], float]]:
    rng = np.random.default_rng(15)
    hs = [5.0, 10.0, 20.0, 40.0]
    cases = []
    for a, b, budget, label in ((2e-6, 1.0, 1e-3, "linear scaling"),
                                (1e-6, 1.5, 1e-3, "p^1.5 scaling"),
                                (3e-7, 2.0, 2e-4, "quadratic scaling, a 0.2 ms budget"),
                                (5e-6, 1.2, 1e-4, "a budget inside the measured range")):
        noise = np.exp(rng.normal(0.0, 0.03, len(hs)))
        cases.append((label, hs, list(a * np.power(hs, b) * noise), budget))
    return cases


def check_budget(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(horizons, times, budget)``: the largest horizon that fits a budget.

    The expected method: a straight-line fit of ``log(time)`` against
    ``log(horizon)`` (``np.polyfit(..., 1)``), then the largest integer ``p`` with
    ``a p^b <= budget``. The check uses synthetic measurements with known scalings,
    including budgets outside the measured range (the fit must extrapolate).

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
    """
    for label, hs, ts, budget in _budget_cases():
        at = f"for {label} (horizons {hs}, budget {budget * 1e3:g} ms)"
        ok, got = call_student(func, list(hs), list(ts), budget, what="your function")
        if not ok:
            return False
        value = _as_int(got, f"the horizon {at}")
        if value is None:
            return False
        expected = largest_horizon(hs, ts, budget)
        if value == expected:
            continue
        fits = [h for h, t in zip(hs, ts, strict=True) if t <= budget]
        if value == expected + 1:
            hints = ("the horizon must fit the budget: how do you round?",
                     "round down, not to the nearest integer (math.floor)")
        elif fits and value == int(max(fits)) and value != expected:
            hints = ("the answer need not be one of the measured horizons",
                     "do not stop at the largest measured horizon that fits: fit the power"
                     " law and extrapolate (or interpolate) to the budget")
        elif value > expected:
            hints = (f"at p = {value} the fitted time is over the budget",
                     "solve a p^b = budget for p, with a and b from the fit of log(time)"
                     " against log(p)")
        else:
            hints = ("fit a straight line to log(time) against log(p)",
                     "np.polyfit(np.log(horizons), np.log(times), 1) returns b first, then"
                     " log(a); solve a p^b = budget for p")
        side = "too large" if value > expected else "too small"
        return fail(f"the largest horizon {at} is {side}", tiered_hint(hints, hint))
    return succeed("the power-law fit extrapolates the measured scaling to the budget")


# ------------------------------------------------------------------ timing summary
def _timing_cases() -> list[tuple[str, np.ndarray]]:
    """(description, times in s) of the timing-summary check: skewed, like real timings."""
    rng = np.random.default_rng(150)
    base = 20e-6 * (1.0 + rng.lognormal(-2.0, 0.6, 400))
    spiky = base.copy()
    spiky[rng.choice(400, 12, replace=False)] *= rng.uniform(5.0, 50.0, 12)  # interruptions
    return [("400 step times with a few interruptions", spiky),
            ("401 step times without interruptions", np.r_[base, 21e-6]),
            ("57 step times of a slow method", 3e-3 * (1.0 + rng.exponential(0.3, 57)))]


def _between(x: float, data: np.ndarray, q: float) -> bool:
    """True if ``x`` lies within one sorted sample of the ``q``-th percentile's position.

    The interpolation rules of :func:`numpy.percentile` put the percentile at slightly
    different positions ``q (n - 1) / 100 (+- 1)``; any of them passes.
    """
    s = np.sort(np.asarray(data, dtype=float))
    k = q / 100 * (s.size - 1)
    lo = s[max(int(math.floor(k)) - 1, 0)]
    hi = s[min(int(math.ceil(k)) + 1, s.size - 1)]
    return bool(lo * (1 - 1e-9) <= x <= hi * (1 + 1e-9))


def check_timing_summary(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(times) -> (median, p95)``, the two numbers a timing is reported by.

    Accepted for each of three sets of synthetic step times (skewed, one with a few
    long interruptions): a median and a 95th percentile in s, each within one sorted
    sample of its position (so every interpolation rule of :func:`numpy.percentile`
    passes).

    Parameters
    ----------
    func : callable
        The student's function: an array of times in s in, two numbers in s out.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if both numbers are right on every set.
    """
    general = tiered_hint((
        "the median is the middle of the sorted times; the 95th percentile is the time "
        "that 95 % of the steps stay below",
        "numpy has a function for each: np.median(times) and np.percentile(times, q) with "
        "q in percent"), hint)
    for what, times in _timing_cases():
        ok, got = call_student(func, times.copy(), what="your function")
        if not ok:
            return False
        try:
            med, p95 = got
        except (TypeError, ValueError):
            return fail(f"your function returned one {type(got).__name__} for {what}; "
                        "expected two numbers, the median and the 95th percentile", general)
        vals = [array_or_none(med), array_or_none(p95)]
        if any(v is None or v.size != 1 or not np.all(np.isfinite(v)) for v in vals) or any(
                isinstance(v, bool) for v in (med, p95)):
            return fail(f"your result for {what} should be two finite numbers", general)
        m, q = (float(v.reshape(())) for v in vals)
        med_ok, q_ok = _between(m, times, 50), _between(q, times, 95)
        if med_ok and q_ok:
            continue
        if _between(q, times, 50) and _between(m, times, 95):
            return fail(f"for {what} the two numbers are swapped", "return (median, p95)")
        if math.isclose(m, float(np.mean(times)), rel_tol=1e-9):
            return fail(f"for {what} your median is the mean", tiered_hint((
                "a few long interruptions pull the mean up; the median ignores them",
                "use np.median, not np.mean"), hint))
        if math.isclose(q, float(np.max(times)), rel_tol=1e-9):
            return fail(f"for {what} your 95th percentile is the largest time", tiered_hint((
                "the worst step is one outlier; the 95th percentile leaves out the top 5 %",
                "use np.percentile(times, 95)"), hint))
        if _between(q, times, 0.95):
            return fail(f"for {what} your 95th percentile is near the smallest time",
                        tiered_hint(("np.percentile takes q in percent, from 0 to 100",
                                     "np.percentile(times, 95), not 0.95 (that is "
                                     "np.quantile's scale)"), hint))
        if _between(m / 1e6, times, 50) or _between(m * 1e-3, times, 50):
            return fail(f"for {what} your numbers are not in s",
                        "return them in the unit of the times given, s")
        which = "median" if not med_ok else "95th percentile"
        return fail(f"for {what} your {which} is not right", general)
    return succeed("the median and the 95th percentile of all three sets of times.")


# ------------------------------------------------------------------ choice
#: The options of :func:`check_warm_start_choice`: what keeping DAQP's model between
#: steps saves in the chapter's benchmark.
WARM_START_OPTIONS: dict[str, str] = {
    "a": "The active-set iterations: starting from the last step's active set, DAQP "
         "needs almost none at most steps.",
    "b": "The set-up: the kept model reuses its factorisation of the Hessian, so a step "
         "only updates the linear term and the bounds and solves; the number of "
         "iterations stays about the same, because each jump of the reference changes "
         "which torque limits are active.",
    "c": "Nothing measurable: DAQP is an interior-point method, and interior-point "
         "methods gain little from a warm start.",
    "d": "The condensing: the cold variant rebuilds the prediction matrices and the "
         "Hessian from the model at every step.",
}

_WARM_START_FEEDBACK = {
    "a": ("the measured mean number of iterations is about the same warm and cold; at "
          "every jump of the reference the search starts from a wrong guess",
          "compare the two iteration counts printed by the warm-start cell"),
    "c": ("DAQP is a dual active-set method; the interior-point solver of this chapter is "
          "Clarabel",
          "reread the first paragraph of the warm-start section"),
    "d": ("both variants use the same Hessian and constraint matrix, computed once when "
          "the controller is built; the cold one only hands them to a new DAQP model",
          "look at what a cold step does: a new daqp.Model, setup, solve"),
}


def check_warm_start_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`WARM_START_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right letter.
    """
    return grade_choice(
        answer, WARM_START_OPTIONS, "b", _WARM_START_FEEDBACK, hint=hint,
        success="keeping the model saves the set-up and the factorisation; the iterations "
                "are what a jump of the reference costs, warm or cold.",
        first_hint="compare the times and the iteration counts of the warm and cold runs")
