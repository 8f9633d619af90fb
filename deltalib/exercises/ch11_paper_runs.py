"""Checks for the exercises of chapter 11 (Reproducing the paper).

* :func:`check_settling_time`: a function computing the 2 % settling time of a step
  response;
* :func:`check_fig5_tuning`: controller settings that make the paper's Figure 5 run meet a
  specification, with the chapter's torque limits.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import paper as _paper
from ..metrics import result_metrics, settling_time
from ._common import call_student, fail, succeed

__all__ = ["FIG5_SPEC", "check_settling_time", "check_fig5_tuning"]

#: The specification of :func:`check_fig5_tuning` (Figure 5's -20 deg steps).
FIG5_SPEC: dict[str, float] = {
    "settling_time": 0.35,  # s, 2 % band, every joint
    "overshoot": 2.0,  # % of the step
    "peak_torque": 2.0,  # N m
    "steady_state_error": 0.01,  # deg, at the end of the 3 s run
}

#: Settings a student may change in :func:`check_fig5_tuning` (the rest stays the paper's).
_TUNABLE = ("horizon", "control_horizon", "output_weight", "rate_weight", "input_weight",
            "terminal_cost", "disturbance_model")


def _response_cases() -> list[tuple[str, NDArray, NDArray, float]]:
    """Step responses with known settling times: smooth, overshooting, re-entering."""
    t = np.arange(0.0, 3.0001, 0.05)
    cases = []
    # a first-order rise to 10 (no overshoot)
    cases.append(("a smooth rise from 0 to 10 deg", t, 10 * (1 - np.exp(-t / 0.2)), 10.0))
    # a lightly damped second-order step down to -20 (overshoot, leaves and re-enters)
    wn, zeta = 8.0, 0.25
    wd = wn * math.sqrt(1 - zeta**2)
    y = -20 * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                                 * np.sin(wd * t)))
    cases.append(("an oscillating step from 0 to -20 deg", t, y, -20.0))
    # a step from 10 to -10 (does not start at zero)
    y = -10 + 20 * np.exp(-t / 0.15) * (1 + t / 0.15)
    cases.append(("a step from 10 deg down to -10 deg", t, y, -10.0))
    return cases


def _number(value: Any) -> float | None:
    if value is None or isinstance(value, (str, bytes)):
        return None
    try:
        out = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError):
        return None
    return out


def check_settling_time(func: Callable[..., Any]) -> bool:
    """Check a student's ``func(t, y, reference) -> settling time``.

    The 2 % settling time of a step response sampled at ``t`` (s), which starts at
    ``y[0]`` and should reach ``reference``: the first sample time (from ``t[0]``)
    after which ``|y - reference| < 0.02 |reference - y[0]|`` at every later sample.

    Parameters
    ----------
    func : callable
        ``func(t, y, reference)`` returning a number of seconds.

    Returns
    -------
    bool
        True if it agrees with :func:`deltalib.metrics.settling_time` to 1e-9 s on three
        responses (a smooth rise, an oscillating step down, a step between two non-zero
        angles).
    """
    hint = ("find the samples where |y - reference| >= 0.02 * |reference - y[0]| and take "
            "the time of the sample after the LAST of them: np.flatnonzero(...)[-1] + 1")
    for what, t, y, r in _response_cases():
        ok, out = call_student(func, t.copy(), y.copy(), r, what="your function")
        if not ok:
            return False
        ref = settling_time(t, y, r)
        got = _number(out)
        if got is None:
            return fail(f"for {what} your function returned {out!r}, not a number of seconds"
                        + (" (did you forget to return it?)" if out is None else ""), hint)
        if not math.isfinite(got):
            return fail(f"for {what} your function returned {got}; the response does settle "
                        f"(at {ref:.2f} s)", hint)
        if abs(got - ref) <= 1e-9:
            continue
        band = np.abs(y - r) < 0.02 * abs(r - y[0])
        first_in = float(t[np.argmax(band)]) if band.any() else math.nan
        if abs(got - first_in) <= 1e-9:
            return fail(f"for {what} you give {got:.2f} s, the first time the response enters "
                        f"the band; it leaves it again and stays inside only from {ref:.2f} s",
                        "settled means inside the band at every later sample: look for the "
                        "last sample outside it")
        by_target = np.abs(y - r) >= 0.02 * abs(r)
        if by_target.any() and abs(got - float(t[np.flatnonzero(by_target)[-1] + 1])) <= 1e-9:
            return fail(f"for {what} you give {got:.2f} s with a band of 2 % of the reference;"
                        f" it is 2 % of the step (from y[0] = {y[0]:g} to {r:g}), which gives "
                        f"{ref:.2f} s", "use 0.02 * abs(reference - y[0])")
        outside = np.flatnonzero(~band)
        if outside.size and abs(got - float(t[outside[-1]])) <= 1e-9:
            return fail(f"for {what} you give {got:.2f} s, the time of the last sample still "
                        f"outside the band; settled is the sample after it, {ref:.2f} s",
                        "add 1 to the index of the last sample outside the band")
        return fail(f"for {what} you give {got:.4g} s, expected {ref:.4g} s", hint)
    return succeed("your settling time agrees with deltalib.metrics.settling_time on all three "
                   "responses, including the one that enters the 2 % band, leaves it and "
                   "comes back.")


def _spec_problems(res: Any) -> tuple[list[str], dict[str, float]]:
    ms = [m for row in result_metrics(res) for m in row]
    ts = max(m.settling_time for m in ms)
    os_ = max(m.overshoot for m in ms)
    sse = max(m.steady_state_error for m in ms)
    peak = float(np.abs(res.u).max())
    got = {"settling_time": ts, "overshoot": os_, "peak_torque": peak,
           "steady_state_error": sse}
    units = {"settling_time": "s", "overshoot": "%", "peak_torque": "N m",
             "steady_state_error": "deg"}
    problems = [f"{k.replace('_', ' ')} {got[k]:.3g} {units[k]} (at most {v:g} {units[k]})"
                for k, v in FIG5_SPEC.items() if not got[k] <= v]
    return problems, got


def check_fig5_tuning(settings: Any) -> bool:
    """Check controller settings against :data:`FIG5_SPEC` on Figure 5's run.

    Runs ``deltalib.paper.run("fig5", **settings)`` (3 s, all joints to -20 deg, with
    the chapter's sample time and torque and rate limits) and measures the slowest
    2 % settling time, the largest overshoot, the largest torque and the final error.

    Parameters
    ----------
    settings : dict
        Keyword overrides for :func:`deltalib.paper.controller`, among ``horizon``,
        ``control_horizon``, ``output_weight``, ``rate_weight``, ``input_weight``,
        ``terminal_cost`` and ``disturbance_model``. The sample time and the limits
        cannot be changed.

    Returns
    -------
    bool
        True if the run meets every number of :data:`FIG5_SPEC`.
    """

    units = {"settling_time": " s", "overshoot": " %", "peak_torque": " N m",
             "steady_state_error": " deg"}
    spec = ", ".join(f"{k.replace('_', ' ')} <= {v:g}{units[k]}" for k, v in FIG5_SPEC.items())
    hint = ("the horizons matter most: with m = 2 moves the plan reaches the reference "
            "within the prediction horizon, so try a shorter horizon or one more move, "
            "and watch the overshoot")
    if settings is None:
        settings = {}
    if not isinstance(settings, dict):
        return fail(f"settings should be a dict of controller options, got "
                    f"{type(settings).__name__}", 'e.g. {"horizon": 8, "control_horizon": 2}')
    bad = [k for k in settings if k not in _TUNABLE]
    if bad:
        return fail(f"you may not change {', '.join(map(str, bad))}: the sample time, the model "
                    "and the torque limits stay those of the chapter",
                    f"tune only {', '.join(_TUNABLE)}")
    try:
        res = _paper.run("fig5", **settings)
    except Exception as exc:  # noqa: BLE001 - any failure becomes feedback
        return fail(f"the controller with {settings} could not run: {type(exc).__name__}: "
                    f"{exc}", "check the values: horizons are positive integers with "
                    "control_horizon <= horizon, weights are >= 0")
    if not np.all(np.isfinite(res.y)):
        return fail(f"with {settings} the angles diverge", hint)
    problems, got = _spec_problems(res)
    if problems:
        return fail(f"with {settings or 'the default settings'} Figure 5's run has "
                    + "; ".join(problems) + f". The specification: {spec}.", hint)
    return succeed(f"with {settings} every joint settles in {got['settling_time']:.2f} s with "
                   f"{got['overshoot']:.2f} % overshoot, the torque peaks at "
                   f"{got['peak_torque']:.2f} N m and the final error is "
                   f"{got['steady_state_error']:.1e} deg: the specification ({spec}) is met.")
