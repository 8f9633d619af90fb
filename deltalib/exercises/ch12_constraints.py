"""Checks for the exercises of chapter 12 (Constraints and offset-free tracking).

* :func:`check_limits_respected`: a function that tells whether a closed-loop run kept
  the controller's torque and torque-rate limits;
* :func:`check_tuning`: controller settings that meet a step-response specification,
  checked by running them;
* :func:`check_output_offset`: a function computing the steady-state value of the
  output disturbance estimate under a constant torque disturbance (a DC gain);
* :func:`check_clipped_lqr_choice`: why the clipped LQR runs away with a larger torque
  limit (a choice among :data:`CLIPPED_LQR_OPTIONS`).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False; ``hint=2`` gives a more detailed hint. None of them
raises on a wrong answer, and no message gives the expected answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .. import paper as _paper
from ..mpc import MPCSolverError
from ..simulation import SimulationResult
from ..tuning import run_step, summarize_run
from ._common import (
    array_or_none,
    call_student,
    close,
    fail,
    grade_choice,
    miss_text,
    succeed,
    tiered_hint,
)

__all__ = [
    "CLIPPED_LQR_OPTIONS",
    "TUNING_SPEC",
    "check_clipped_lqr_choice",
    "check_limits_respected",
    "check_output_offset",
    "check_tuning",
]

#: The specification of :func:`check_tuning`: a step of ``step_deg`` on all three
#: joints of the paper's model, with the chapter's default limits.
TUNING_SPEC: dict[str, float] = {
    "step_deg": 30.0,
    "torque_limit": 0.6,  # N m
    "rate_limit": 0.4,  # N m per sample
    "settling_time": 0.6,  # s, 2 % band
    "overshoot": 0.5,  # deg
    "steady_state_error": 0.01,  # deg, at the end of the run
    "duration": 3.0,  # s
}

_TOL = 1e-9


# --------------------------------------------------------------------------- limits
def _reference_violation(u: NDArray, u_min: NDArray, u_max: NDArray, du_max: NDArray,
                         u_initial: NDArray) -> str | None:
    """What limit ``u`` breaks first (a sentence), or None if none (tolerance 1e-9)."""
    rates = np.diff(np.vstack([u_initial, u]), axis=0)
    for k in range(u.shape[0]):
        for j in range(u.shape[1]):
            if u[k, j] > u_max[j] + _TOL:
                return f"u[{k}, {j}] = {u[k, j]:.4g} N m is above u_max[{j}] = {u_max[j]:.4g}"
            if u[k, j] < u_min[j] - _TOL:
                return f"u[{k}, {j}] = {u[k, j]:.4g} N m is below u_min[{j}] = {u_min[j]:.4g}"
            if abs(rates[k, j]) > du_max[j] + _TOL:
                before = "the input before the run" if k == 0 else f"u[{k - 1}, {j}]"
                return (f"the move from {before} to u[{k}, {j}] is {rates[k, j]:+.4g} N m, more "
                        f"than du_max[{j}] = {du_max[j]:.4g}")
    return None


class _Limits:
    """A stand-in with the limit attributes of a LinearMPC (absolute units)."""

    def __init__(self, u_min: Any, u_max: Any, du_max: Any):
        self.u_min = np.broadcast_to(np.asarray(u_min, dtype=float), (3,)).copy()
        self.u_max = np.broadcast_to(np.asarray(u_max, dtype=float), (3,)).copy()
        self.du_max = np.broadcast_to(np.asarray(du_max, dtype=float), (3,)).copy()
        self.u_nominal = np.zeros(3)
        self.dt = _paper.DT

    def __repr__(self) -> str:
        return f"limits(u_min={self.u_min}, u_max={self.u_max}, du_max={self.du_max})"


def _fake_result(u: NDArray, dt: float = _paper.DT) -> SimulationResult:
    n = u.shape[0]
    t = np.arange(n) * dt
    z = np.zeros((n, 3))
    return SimulationResult(t=t, y=z.copy(), u=u, r=z.copy(), x=np.zeros((n, 6)), d=z.copy(),
                            dt=dt, input_names=["T1", "T2", "T3"],
                            output_names=["phi1_deg", "phi2_deg", "phi3_deg"])


def _limit_cases() -> list[tuple[str, SimulationResult, _Limits]]:
    """Runs (one real, the others made up) with limits, each with a description.

    Each made-up run breaks at most one limit, at one place.
    """

    base = np.column_stack([np.linspace(0, 0.55, 12), np.linspace(0, -0.55, 12),
                            0.3 * np.sin(np.linspace(0, 3, 12))])
    lim = _Limits(-0.6, 0.6, 0.4)
    real = run_step(30.0, 1.0, u_min=-0.6, u_max=0.6, du_max=0.4)
    cases = [
        ("a real MPC run (30 deg step, limits 0.6 N m and 0.4 N m per sample, both active)",
         real, lim),
        ("a smooth run inside |u| <= 0.6 N m, |du| <= 0.4 N m", _fake_result(base), lim),
    ]
    u = base.copy()
    u[11, 0] = 0.62
    cases.append(("a run where joint 1 ends at 0.62 N m (u_max = 0.6)", _fake_result(u), lim))
    u = base.copy()
    u[11, 1] = -0.63
    cases.append(("a run where joint 2 ends at -0.63 N m (u_min = -0.6)", _fake_result(u),
                  lim))
    u = base.copy()
    u[5:, 2] -= 0.45
    cases.append(("a run with one jump of -0.42 N m on joint 3 (rate limit 0.4 N m)",
                  _fake_result(u), lim))
    u = base.copy()
    u[:, 0] = 0.5
    cases.append(("a run whose very first move, from 0 N m before the run, is 0.5 N m",
                  _fake_result(u), lim))
    per_joint = _Limits([-0.6, -0.8, -1.0], [0.6, 0.8, 1.0], [0.4, 0.4, 0.6])
    u = np.column_stack([np.linspace(0, 0.55, 12), np.linspace(0, 0.75, 12),
                         np.r_[0.0, 0.5, np.full(10, 0.95)]])
    cases.append(("a run inside per-joint limits u_max = [0.6, 0.8, 1.0], "
                  "du_max = [0.4, 0.4, 0.6]", _fake_result(u), per_joint))
    free_rate = _Limits(-1.0, 1.0, np.inf)
    u = np.tile([[0.9, -0.9, 0.9], [-0.9, 0.9, -0.9]], (6, 1))
    cases.append(("a run with torque limits of 1 N m and no rate limit (du_max = inf)",
                  _fake_result(u), free_rate))
    u = base.copy()
    u[11, 0] = 0.6 + 1e-12
    cases.append(("a run that touches u_max up to rounding (0.6 + 1e-12 N m)",
                  _fake_result(u), lim))
    return cases


def check_limits_respected(func: Callable[[SimulationResult, Any], Any],
                           hint: int = 1) -> bool:
    """Check a function ``func(result, controller) -> bool`` that verifies the limits.

    The function gets a :class:`~deltalib.simulation.SimulationResult` and an object
    with the limits as attributes ``u_min``, ``u_max``, ``du_max`` (arrays of shape
    (3,), in N m and N m per sample, ``inf`` where there is none), like a
    :class:`~deltalib.mpc.LinearMPC`. It must return True if every input of the run is
    within ``[u_min, u_max]`` and every move ``u[k] - u[k-1]`` (the first one from
    the input before the run, 0 N m) within ``[-du_max, du_max]``, allowing 1e-9 for
    rounding; False otherwise.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``func`` answers right on a set of runs (real and made up, some that
        break a limit and some that do not).
    """
    if not callable(func):
        return fail(f"pass your function itself, got {type(func).__name__}",
                    "check_limits_respected(limits_respected), without calling it")
    false_alarm = tiered_hint((
        "a run that keeps every limit must give True: look at how you compare each "
        "joint with its limits, at rounding, and at joints without a rate limit",
        "controller.u_max is an array, one limit per joint, that broadcasts against the "
        "columns of result.u; allow 1e-9 for rounding; inf compares as no limit"), hint)
    missed = tiered_hint((
        "a run that breaks a limit must give False: which of the three tests (upper "
        "torque, lower torque, move) did not see it?",
        "test u <= u_max, u >= u_min and |moves| <= du_max at every sample; the moves "
        "include the first one, from the 0 N m before the run to u[0]"), hint)
    for what, result, lim in _limit_cases():
        expected_problem = _reference_violation(result.u, lim.u_min, lim.u_max, lim.du_max,
                                                np.zeros(3))
        expected = expected_problem is None
        ok, got = call_student(func, result, lim, what="limits_respected(result, controller)")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {what}: did you forget to return?",
                        "end it with return True or return False (or a comparison)")
        if not isinstance(got, (bool, np.bool_)):
            return fail(f"your function returned {type(got).__name__} {got!r:.40} for "
                        f"{what}; it should return one True or False",
                        "combine the per-sample tests into one answer with np.all(...)")
        if bool(got) != expected:
            if expected:
                return fail(f"your function says the limits were broken in {what}, but they "
                            "were not", false_alarm)
            return fail(f"your function says the limits held in {what}, but "
                        f"{expected_problem}", missed)
    return succeed("your function tells runs that keep the limits from runs that break "
                   "them, including the first move and per-joint limits.")


# --------------------------------------------------------------------------- tuning
_FORBIDDEN = ("u_min", "u_max", "du_max", "dt", "model", "y_min", "y_max")


def check_tuning(controller_kwargs: Any, hint: int = 1) -> bool:
    """Run ``deltalib.paper.controller(**controller_kwargs)`` against a specification.

    The run is a step of :data:`TUNING_SPEC` ``["step_deg"]`` (30 deg) on all three
    joints of the paper's model, from rest, with the torque limits 0.6 N m and
    0.4 N m per sample (which the settings may not change, nor ``dt``). It passes if
    the joints settle within 0.6 s (2 % band), overshoot by less than 0.5 deg, end
    within 0.01 deg of the reference, and the limits hold at every sample.

    Parameters
    ----------
    controller_kwargs : dict
        Keyword arguments for :func:`deltalib.paper.controller`, e.g.
        ``{"horizon": 10, "control_horizon": 2, "rate_weight": 0.1}``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
    """

    spec = TUNING_SPEC
    level = hint
    hint = tiered_hint((
        "try other horizon, control_horizon and rate_weight values, e.g. in the explorer "
        "or the grid of this chapter",
        "read the grid figure: which rate weight changes how the two planned moves share "
        "the work? and what do more free moves over a longer horizon give?"), level)
    if not isinstance(controller_kwargs, dict):
        return fail(f"give the settings as a dict, got {type(controller_kwargs).__name__}",
                    'for example {"horizon": 10, "control_horizon": 2, "rate_weight": 0.1}')
    bad = [k for k in controller_kwargs if k in _FORBIDDEN]
    if bad:
        return fail(f"the specification fixes {', '.join(bad)}; leave them out",
                    "the limits and the sample time are part of the problem, not of the "
                    "tuning")
    p = controller_kwargs.get("horizon", _paper.HORIZON)
    if not isinstance(p, (int, np.integer)) or not 1 <= int(p) <= 100:
        return fail(f"horizon should be a whole number of samples between 1 and 100, got "
                    f"{p!r}", hint)
    limits = {"u_min": -spec["torque_limit"], "u_max": spec["torque_limit"],
              "du_max": spec["rate_limit"]}
    try:
        with np.errstate(all="ignore"):
            result = run_step(spec["step_deg"], spec["duration"], **limits,
                              **controller_kwargs)
    except TypeError as exc:
        return fail(f"deltalib.paper.controller does not accept these settings: {exc}",
                    "use LinearMPC's keyword names: horizon, control_horizon, rate_weight, "
                    "output_weight, input_weight, terminal_cost, disturbance_model")
    except (ValueError, MPCSolverError) as exc:
        return fail(f"the controller could not be built or run with {controller_kwargs}: "
                    f"{exc}", hint)
    except RuntimeError as exc:
        return fail(f"the closed loop blew up with {controller_kwargs}: {exc}", hint)
    peak_angle = float(np.abs(result.y).max()) if np.all(np.isfinite(result.y)) else math.inf
    if peak_angle > 3 * spec["step_deg"]:
        return fail(f"with {controller_kwargs} the joints run away (|angle| up to "
                    f"{peak_angle:.3g} deg for a {spec['step_deg']:g} deg step): the closed "
                    "loop is unstable", hint if level != 2 else "a short horizon with a "
                    "large rate weight does not see the robot falling away: lengthen the "
                    "horizon or lower the rate weight")
    problem = _reference_violation(result.u, np.full(3, -spec["torque_limit"]),
                                   np.full(3, spec["torque_limit"]),
                                   np.full(3, spec["rate_limit"]), np.zeros(3))
    m = summarize_run(result)
    summary = (f"settling time {m.settling_time:.2f} s, overshoot {m.overshoot:.3f} deg, "
               f"final error {m.steady_state_error:.2g} deg, peak torque "
               f"{m.peak_input:.3f} N m")
    if problem is not None:
        return fail(f"a limit was broken: {problem}", "this should not happen with an MPC; "
                    "report it")
    if not m.settled or m.settling_time > spec["settling_time"] + 1e-9:
        return fail(f"with {controller_kwargs}: {summary}; the joints must settle within "
                    f"{spec['settling_time']} s", hint if level != 2 else "the paper's "
                    "p = 10, m = 2 is just too slow: a larger rate weight, or more free "
                    "moves over a longer horizon, lets the plan brake in time")
    if m.overshoot >= spec["overshoot"]:
        return fail(f"with {controller_kwargs}: {summary}; the overshoot must stay below "
                    f"{spec['overshoot']} deg", hint if level != 2 else "a longer "
                    "prediction horizon sees the overshoot coming")
    if m.steady_state_error >= spec["steady_state_error"]:
        return fail(f"with {controller_kwargs}: {summary}; the final error must be below "
                    f"{spec['steady_state_error']} deg", hint)
    return succeed(f"{summary}: the specification is met with the limits respected.")


# ------------------------------------------------------------------ DC gain exercise
def _offset_cases() -> list[tuple[str, ct.StateSpace, NDArray]]:
    """Models and constant torques: the paper's, and two made-up stable ones."""
    rng = np.random.default_rng(12)
    cases = [("the paper's model and w = [0.3, -0.2, 0.25] N m", _paper.paper_model(),
              np.array([0.3, -0.2, 0.25])),
             ("the paper's model and w = [-0.1, 0.4, 0.05] N m", _paper.paper_model(),
              np.array([-0.1, 0.4, 0.05]))]
    for n, m in ((4, 3), (5, 2)):
        a = rng.normal(size=(n, n))
        a = a - (np.abs(np.linalg.eigvals(a)).max() + 0.5) * np.eye(n)  # stable
        sys = ct.ss(a, rng.normal(size=(n, m)), rng.normal(size=(m, n)), 0)
        w = rng.normal(size=m)
        cases.append((f"a made-up stable model with {m} inputs and outputs and w = "
                      f"{np.array2string(w, precision=2)}", sys, w))
    return cases


def check_output_offset(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check a function ``func(model, w) -> d_hat``, the steady-state output offset.

    With ``disturbance_model="output"`` a controller explains a constant torque
    disturbance ``w`` on its plant as a constant offset of the outputs. Once everything
    has settled that offset is ``G(0) w``, the DC gain of the (continuous) model times
    ``w`` (``G(1)`` of the sampled one). The
    check calls ``func`` on the paper's model with two torques and on two made-up
    models, so a number copied from a run does not pass.

    Parameters
    ----------
    func : callable
        ``func(model, w)`` for a continuous ``control.StateSpace`` ``model`` and a
        torque ``w`` (one per input), returning the offset (one per output).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if the offsets agree with ``G(0) w`` to 1e-6 (relative to the largest).
    """
    rtol = 1e-6
    more = tiered_hint((
        "at steady state the plant and the model see the same output: write both",
        "plant: y_s = G (u_s + w); model with zero innovation: y_s = G u_s + d_hat; G is "
        "the model's DC gain (python-control has a function for it)"), hint)
    seen: list[NDArray] = []
    for what, model, w in _offset_cases():
        at = f"for {what}"
        ok, out = call_student(func, model, w.copy(), what="your function")
        if not ok:
            return False
        ny = model.noutputs
        got = array_or_none(out)
        if got is None:
            return fail(f"{at} your function returned {type(out).__name__}, not numbers"
                        + (": did you forget to return?" if out is None else ""), more)
        if got.shape != (ny,):
            return fail(f"{at} your offset has shape {got.shape}; give one per output, "
                        f"shape ({ny},)", more)
        if not np.all(np.isfinite(got)):
            return fail(f"{at} your offset contains NaN or inf", more)
        G = np.asarray(ct.dcgain(model), dtype=float).reshape(ny, model.ninputs)
        expected = G @ w
        if close(got, expected, rtol=rtol):
            seen.append(got)
            continue
        if any(close(got, prev, rtol=rtol) for prev in seen):
            return fail(f"{at} your function gives the same offset as for the case before: "
                        "it must be computed from model and w, not copied", more)
        if got.shape == w.shape and close(got, w, rtol=rtol):
            return fail(f"{at} your offset equals the torque disturbance itself: that is "
                        "what the *input* disturbance model estimates (in N m); the output "
                        "model estimates an offset of the outputs", more)
        if close(got, -expected, rtol=rtol):
            return fail(f"{at} your offset has the wrong sign: the model must add it to "
                        "explain the measurement", more)
        if close(got, np.radians(expected), rtol=rtol):
            return fail(f"{at} your offset looks like it is in radians; the paper's outputs "
                        "are degrees, and so is its DC gain", more)
        with np.errstate(all="ignore"):
            inverse = np.linalg.lstsq(G, w, rcond=None)[0] if G.shape[0] == G.shape[1] \
                else None
        if inverse is not None and close(got, inverse, rtol=rtol):
            return fail(f"{at} your offset solves G d = w: the DC gain maps torques to "
                        "outputs, so multiply, do not solve", more)
        worst = int(np.argmax(np.abs(got - expected)))
        scale = float(np.abs(expected).max())
        if abs(got[worst] - expected[worst]) <= 0.05 * scale:
            unit = " deg" if model.output_labels[0].endswith("deg") else ""
            return fail(f"{at} output {worst + 1} is close but "
                        + miss_text(got[worst], expected[worst], atol=rtol * scale,
                                    unit=unit), more)
        return fail(f"{at} your offset is not the steady-state estimate; output "
                    f"{worst + 1} is furthest off", more)
    w = _offset_cases()[0][2]
    d = np.asarray(ct.dcgain(_paper.paper_model()), dtype=float) @ w
    return succeed(f"d_hat = G(0) w; for the chapter's disturbance the largest offset is "
                   f"{np.abs(d).max():.0f} deg: a torque of a few tenths of a N m looks "
                   "like tens of degrees of output offset, because the gravity stiffness "
                   "that resists it is small.")


# ------------------------------------------------------------------ the clipped LQR
#: The options of :func:`check_clipped_lqr_choice`: why the clipped LQR, stable with a
#: torque limit of 0.6 N m, runs away with 1.5 N m (the rate limit 0.4 N m per sample).
CLIPPED_LQR_OPTIONS: dict[str, str] = {
    "a": "At 1.5 N m the robot moves so far that the linearised model is no longer "
         "valid, and the linear controller fails.",
    "b": "The LQR's gain was computed for the torque limit of 0.6 N m; with another "
         "limit it is the wrong gain.",
    "c": "With more room the torque builds up further, and the rate limit needs more "
         "samples to take it back; by the time it brakes, the joint has overshot too "
         "far for the limited torque to stop this unstable robot.",
    "d": "A torque limit of 1.5 N m is never reached, so the limits do not act and "
         "the unconstrained LQR itself must be unstable.",
}

_CLIPPED_FEEDBACK = {
    "a": ("the plant of the chapter's runs is the linear model itself: nothing "
          "nonlinear is left but the clipping",
          "which model does simulate(plant, ...) integrate in this chapter?"),
    "b": ("the LQR's gain knows nothing about any limit: it is the same matrix in "
          "every run of the sweep, only the clipping changes",
          "where do u_min, u_max and du_max enter ClippedLQR.step?"),
    "d": ("the unconstrained LQR settles (the run without limits), and the runs that "
          "leave end with the torque pinned at its limit",
          "look at the torque of a diverging run: is it at a limit?"),
}


def check_clipped_lqr_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`CLIPPED_LQR_OPTIONS` (a letter).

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
        answer, CLIPPED_LQR_OPTIONS, "c", _CLIPPED_FEEDBACK, hint=hint,
        first_hint="think about what the rate limit does to a large torque",
        success="clipping makes the loop nonlinear: a tighter torque limit leaves too "
                "little torque for the step, a looser one lets the torque build up "
                "further than the rate limit can take back in time. Only the MPC, which "
                "predicts both limits, is safe on both sides.")
