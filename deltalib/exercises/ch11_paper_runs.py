"""Checks for the exercises of chapter 11 (Reproducing the paper).

* :func:`check_settling_time`: a function computing the 2 % settling time of a step
  response;
* :func:`check_fig5_tuning`: controller settings that make the paper's Figure 5 run meet a
  specification, with the chapter's torque limits;
* :func:`check_overshoot`: a function computing the overshoot of a step response in %
  of the step;
* :func:`check_slow_estimate_choice`: why the output disturbance model rejects a torque
  disturbance so slowly (a choice among :data:`SLOW_ESTIMATE_OPTIONS`).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False; ``hint=2`` gives a more detailed hint. None of them
raises on a wrong answer, and no message gives the expected answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import paper as _paper
from ..metrics import result_metrics, settling_time
from ._common import call_student, fail, grade_choice, miss_text, succeed, tiered_hint

__all__ = [
    "FIG5_SPEC",
    "SLOW_ESTIMATE_OPTIONS",
    "check_fig5_tuning",
    "check_overshoot",
    "check_settling_time",
    "check_slow_estimate_choice",
]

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


def check_settling_time(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check a student's ``func(t, y, reference) -> settling time``.

    The 2 % settling time of a step response sampled at ``t`` (s), which starts at
    ``y[0]`` and should reach ``reference``: the first sample time (from ``t[0]``)
    after which ``|y - reference| < 0.02 |reference - y[0]|`` at every later sample.

    Parameters
    ----------
    func : callable
        ``func(t, y, reference)`` returning a number of seconds.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if it agrees with :func:`deltalib.metrics.settling_time` to 1e-9 s on three
        responses (a smooth rise, an oscillating step down, a step between two non-zero
        angles).
    """
    more = tiered_hint((
        "settled means inside the band at every later sample, not just once",
        "find the samples outside the band; the response has settled from the sample "
        "after the last of them"), hint)
    for what, t, y, r in _response_cases():
        ok, out = call_student(func, t.copy(), y.copy(), r, what="your function")
        if not ok:
            return False
        ref = settling_time(t, y, r)
        got = _number(out)
        if got is None:
            return fail(f"for {what} your function returned {type(out).__name__}, not a "
                        "number of seconds"
                        + (" (did you forget to return it?)" if out is None else ""), more)
        if not math.isfinite(got):
            return fail(f"for {what} your function returned {got}; the response does settle "
                        "within the run", more)
        if abs(got - ref) <= 1e-9:
            continue
        band = np.abs(y - r) < 0.02 * abs(r - y[0])
        first_in = float(t[np.argmax(band)]) if band.any() else math.nan
        if abs(got - first_in) <= 1e-9:
            return fail(f"for {what} you give the first time the response enters the band; "
                        "it leaves the band again later", more)
        by_target = np.abs(y - r) >= 0.02 * abs(r)
        if by_target.any() and abs(got - float(t[np.flatnonzero(by_target)[-1] + 1])) <= 1e-9:
            return fail(f"for {what} your band is 2 % of the reference; it is 2 % of the step,"
                        f" from y[0] = {y[0]:g} to {r:g}", more)
        outside = np.flatnonzero(~band)
        if outside.size and abs(got - float(t[outside[-1]])) <= 1e-9:
            return fail(f"for {what} you give the time of the last sample still outside the "
                        "band, one sample too early", more)
        side = "late" if got > ref else "early"
        return fail(f"for {what} your settling time is too {side}", more)
    return succeed("your settling time agrees with deltalib.metrics.settling_time on all three "
                   "responses, including the one that enters the 2 % band, leaves it and "
                   "comes back.")


def _overshoot_cases() -> list[tuple[str, NDArray, NDArray, float]]:
    """Step responses with and without overshoot, up and down, from zero and not."""
    t = np.arange(0.0, 3.0001, 0.05)

    def second_order(y0: float, r: float, wn: float, zeta: float) -> NDArray:
        wd = wn * math.sqrt(1 - zeta**2)
        decay = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                          * np.sin(wd * t))
        return r + (y0 - r) * decay

    return [
        ("a smooth rise from 0 to 10 deg", t, 10 * (1 - np.exp(-t / 0.2)), 10.0),
        ("an oscillating step from 0 to -20 deg", t, second_order(0.0, -20.0, 8.0, 0.25),
         -20.0),
        ("a step from 5 deg up to 15 deg", t, second_order(5.0, 15.0, 6.0, 0.5), 15.0),
        ("a step from 10 deg down to -10 deg", t, second_order(10.0, -10.0, 7.0, 0.4),
         -10.0),
    ]


def _overshoot(y: NDArray, r: float) -> float:
    """Overshoot in % of the step ``r - y[0]`` (0 if none), as deltalib.metrics has it."""
    step = r - y[0]
    beyond = float(np.max(np.sign(step) * (y - y[0]))) - abs(step)
    return max(0.0, 100.0 * beyond / abs(step))


def check_overshoot(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check a student's ``func(y, reference) -> overshoot`` in % of the step.

    The overshoot of a step response ``y`` that starts at ``y[0]`` and should reach
    ``reference``: how far it goes beyond the reference, in the direction of the step,
    in % of the step ``|reference - y[0]|``; 0 if it never passes the reference.

    Parameters
    ----------
    func : callable
        ``func(y, reference)`` returning a number in %.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if it agrees with the overshoot of :func:`deltalib.metrics.step_metrics`
        to 1e-6 % on four responses (up and down, from zero and not, with and without
        overshoot).
    """
    more = tiered_hint((
        "the overshoot is measured beyond the reference, in the direction of the step, "
        "and relative to the step",
        "multiply the excursion y - y[0] by the sign of the step so that both directions "
        "look like a rise; its peak minus the step size, divided by the step size, in %; "
        "no overshoot is 0, never negative"), hint)
    tol = 1e-6
    for what, _, y, r in _overshoot_cases():
        ok, out = call_student(func, y.copy(), r, what="your function")
        if not ok:
            return False
        got = _number(out)
        if got is None or isinstance(out, (bool, np.bool_)):
            return fail(f"for {what} your function returned {type(out).__name__}, not a "
                        "number in %" + (" (did you forget to return it?)" if out is None
                                         else ""), more)
        if not math.isfinite(got):
            return fail(f"for {what} your function returned {got}, not a finite overshoot",
                        more)
        ref = _overshoot(y, r)
        if abs(got - ref) <= tol:
            continue
        step = r - y[0]
        if got < 0:
            return fail(f"for {what} your overshoot is negative: a response that never "
                        "passes the reference has no overshoot, 0 %", more)
        if ref == 0.0:
            return fail(f"for {what} you find an overshoot, but this response never passes "
                        "the reference", more)
        if abs(got - ref / 100.0) <= tol:
            return fail(f"for {what} your overshoot is a fraction; give it in %", more)
        if abs(got - ref * abs(step) / 100.0) <= tol:
            return fail(f"for {what} your overshoot is in degrees; give it in % of the step",
                        more)
        if abs(got - ref * abs(step) / abs(r)) <= tol:
            return fail(f"for {what} your overshoot is relative to the reference; it is "
                        f"relative to the step, from y[0] = {y[0]:g} to {r:g}", more)
        upward = 100.0 * max(0.0, float(np.max(y)) - r) / abs(step)
        if step < 0 and abs(got - upward) <= tol:
            return fail(f"for {what} your overshoot treats the step as a rise; this one goes "
                        "down, and its overshoot is below the reference", more)
        if got == 0.0:
            return fail(f"for {what} you find no overshoot, but this response passes the "
                        "reference", more)
        if abs(got - ref) <= 0.05 * ref:
            return fail(f"for {what} your overshoot is close but "
                        + miss_text(got, ref, atol=tol, unit=" %"), more)
        return fail(f"for {what} your overshoot is not the one of the response", more)
    return succeed("your overshoot agrees with deltalib.metrics on all four responses, up "
                   "and down, from zero and from another angle.")


# ------------------------------------------------------------------ the slow estimate
#: The options of :func:`check_slow_estimate_choice`: why the output disturbance model
#: rejects a constant torque disturbance so slowly on the paper's model.
SLOW_ESTIMATE_OPTIONS: dict[str, str] = {
    "a": "The Kalman filter trusts the measurements too little; with a larger output "
         "noise variance it would find the offset faster.",
    "b": "At z = 1 a constant output offset looks almost like the robot resting "
         "displaced along its undamped modes: the augmented model is nearly "
         "unobservable there, so the estimator has poles next to z = 1.",
    "c": "The torque limits are active while the disturbance acts, so the controller "
         "cannot apply the torque that cancels it.",
    "d": "An output disturbance model cannot remove an error caused by a torque at "
         "all: the error left after 20 s is its steady-state offset.",
}

_SLOW_FEEDBACK = {
    "a": ("a larger output noise variance makes the filter trust the measurements "
          "even less, and the estimate slower, not faster",
          "what does a noise variance tell the Kalman filter about a measurement?"),
    "c": ("the disturbance is a few tenths of a N m against limits of 2.5 N m: look at "
          "the torques of the disturbance run",
          "compare DISTURBANCE with paper.TORQUE_LIMIT"),
    "d": ("the error keeps falling: both models are offset-free eventually, the output "
          "model only takes tens of seconds",
          "read the table of errors at 1, 3, 10 and 20 s again"),
}


def check_slow_estimate_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`SLOW_ESTIMATE_OPTIONS` (a letter).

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
        answer, SLOW_ESTIMATE_OPTIONS, "b", _SLOW_FEEDBACK, hint=hint,
        first_hint="think about what the estimator must tell apart, and at which frequency",
        success="a constant offset and a displacement along the undamped modes look alike "
                "over many samples, so the filter separates them only slowly; integrators "
                "on the torques describe the disturbance where it enters.")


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


def check_fig5_tuning(settings: Any, hint: int = 1) -> bool:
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
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if the run meets every number of :data:`FIG5_SPEC`.
    """

    units = {"settling_time": " s", "overshoot": " %", "peak_torque": " N m",
             "steady_state_error": " deg"}
    spec = ", ".join(f"{k.replace('_', ' ')} <= {v:g}{units[k]}" for k, v in FIG5_SPEC.items())
    hint = tiered_hint((
        "the sensitivity study shows which setting moves the settling time most",
        "with m = 2 moves the plan arrives within the prediction horizon, so the "
        "settling time follows p dt; too short a horizon overshoots"), hint)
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
