"""Checks for the exercises of chapter 12 (Constraints and offset-free tracking).

* :func:`check_limits_respected`: a function that tells whether a closed-loop run kept
  the controller's torque and torque-rate limits;
* :func:`check_tuning`: controller settings that meet a step-response specification,
  checked by running them;
* :func:`check_output_disturbance_estimate`: the steady-state value of the output
  disturbance estimate under a constant torque disturbance (a DC gain).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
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
from ._common import call_student, fail, succeed

__all__ = [
    "TUNING_SPEC",
    "check_limits_respected",
    "check_output_disturbance_estimate",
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


def check_limits_respected(func: Callable[[SimulationResult, Any], Any]) -> bool:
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

    Returns
    -------
    bool
        True if ``func`` answers right on a set of runs (real and made up, some that
        break a limit and some that do not).
    """
    if not callable(func):
        return fail(f"pass your function itself, got {type(func).__name__}",
                    "check_limits_respected(limits_respected), without calling it")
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
            return fail(f"your function returned {got!r} for {what}; it should return one "
                        "True or False", "combine the per-sample tests with np.all(...)")
        flag = bool(got)
        if flag != expected:
            if expected:
                return fail(f"your function says the limits were broken in {what}, but they "
                            "were not", "compare each joint with its own limit "
                            "(controller.u_max is an array), allow 1e-9 for rounding, and "
                            "remember that du_max = inf means no rate limit")
            return fail(f"your function says the limits held in {what}, but "
                        f"{expected_problem}",
                        "test u_max, u_min and the moves; the first move counts from the "
                        "input before the run: np.diff(np.vstack([np.zeros(3), result.u]), "
                        "axis=0)")
    return succeed("your function tells runs that keep the limits from runs that break "
                   "them, including the first move and per-joint limits.")


# --------------------------------------------------------------------------- tuning
_FORBIDDEN = ("u_min", "u_max", "du_max", "dt", "model", "y_min", "y_max")


def check_tuning(controller_kwargs: Any) -> bool:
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

    Returns
    -------
    bool
    """

    spec = TUNING_SPEC
    hint = ("try other horizon, control_horizon and rate_weight values, e.g. in the "
            "explorer or the grid of this chapter")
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
                    "loop is unstable", hint + "; a short horizon with a large rate weight "
                    "cannot hold this unstable robot")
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
                    f"{spec['settling_time']} s", hint + "; the default p = 10, m = 2 "
                    "settles in 0.65 s: one more free move or a larger rate weight helps")
    if m.overshoot >= spec["overshoot"]:
        return fail(f"with {controller_kwargs}: {summary}; the overshoot must stay below "
                    f"{spec['overshoot']} deg", hint + "; a longer prediction horizon sees "
                    "the overshoot coming")
    if m.steady_state_error >= spec["steady_state_error"]:
        return fail(f"with {controller_kwargs}: {summary}; the final error must be below "
                    f"{spec['steady_state_error']} deg", hint)
    return succeed(f"{summary}: the specification is met with the limits respected.")


# ------------------------------------------------------------------ DC gain exercise
def check_output_disturbance_estimate(d_hat: Any, disturbance: Any) -> bool:
    """Check the steady-state output-disturbance estimate for a constant torque.

    With ``disturbance_model="output"`` the controller explains a constant torque
    disturbance ``w`` on the paper's model as a constant offset of the outputs. Once
    everything has settled that offset is ``G(1) w``, the DC gain of the model (in deg
    per N m) times ``w``.

    Parameters
    ----------
    d_hat : array_like, shape (3,)
        The student's predicted steady-state estimate, in deg.
    disturbance : array_like, shape (3,)
        The torque disturbance ``w`` in N m.

    Returns
    -------
    bool
    """
    try:
        w = np.asarray(disturbance, dtype=float).reshape(3)
    except (TypeError, ValueError):
        return fail(f"disturbance should be three torques in N m, got {disturbance!r}",
                    "pass the notebook's DISTURBANCE")
    if not np.all(np.isfinite(w)):
        return fail("disturbance contains NaN or inf", "pass the notebook's DISTURBANCE")
    G = np.asarray(ct.dcgain(_paper.paper_model()), dtype=float)
    expected = G @ w
    hint = "the steady state of y = G(s) (u + w) at s = 0: ct.dcgain(model) @ w"
    if d_hat is None:
        return fail("d_hat is None: did you forget to compute it?", hint)
    try:
        got = np.asarray(d_hat, dtype=float)
    except (TypeError, ValueError):
        return fail(f"d_hat should be three numbers in deg, got {d_hat!r}", hint)
    if got.shape == (3,) and np.all(np.isfinite(got)):
        scale = max(1.0, float(np.abs(expected).max()))
        if np.allclose(got, w, atol=1e-6):
            return fail("d_hat equals the torque disturbance itself: that is what the "
                        "*input* disturbance model estimates (in N m); the output model "
                        "estimates an offset of the angles, in deg", hint)
        if np.allclose(got, -expected, atol=1e-6 * scale):
            return fail("d_hat has the right size but the wrong sign", hint)
        with np.errstate(all="ignore"):
            inv = np.linalg.solve(G, w)
        if np.allclose(got, inv, atol=1e-6 * scale):
            return fail("d_hat is G(1)^-1 w: the DC gain maps torques to angles, so "
                        "multiply, do not solve", hint)
        if np.allclose(got, np.radians(expected), atol=1e-6 * scale):
            return fail("d_hat looks like it is in radians; the paper's outputs are "
                        "degrees", hint)
    if got.shape != (3,):
        return fail(f"d_hat has shape {got.shape}; give one offset per angle, shape (3,)",
                    hint)
    if not np.all(np.isfinite(got)):
        return fail(f"d_hat contains NaN or inf: {got}", hint)
    scale = max(1.0, float(np.abs(expected).max()))
    if not np.allclose(got, expected, atol=1e-6 * scale, rtol=1e-6):
        # do not print the answer: say how far off it is, and for which angle
        worst = int(np.argmax(np.abs(got - expected)))
        return fail(f"d_hat = {np.array2string(got, precision=4)} deg for w = {w} N m is not "
                    f"the steady-state estimate; angle {worst + 1} is off by "
                    f"{abs(got[worst] - expected[worst]):.3g} deg", hint)
    return succeed(f"d_hat = G(1) w = {np.array2string(expected, precision=2)} deg: a "
                   f"torque of a few tenths of a N m looks like tens of degrees of output "
                   "offset, because the gravity stiffness that resists it is small.")
