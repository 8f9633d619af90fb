"""Tools for chapter 12: constraints, disturbance estimation and tuning experiments.

* :class:`ClippedLQR`: the unconstrained optimum of the MPC's cost over an infinite
  horizon (a discrete LQR on the input moves) whose torques are simply clipped at the
  limits: the naive alternative to planning with the limits;
* :class:`Recorder`: wraps a :class:`~deltalib.mpc.LinearMPC` and records, at every
  step, what :func:`~deltalib.simulation.simulate` does not keep (the disturbance
  estimate and the output-limit slack);
* :func:`summarize_run`: settling time, overshoot, peak torque and steady-state error
  of a step response;
* :func:`run_step` and :func:`tuning_grid`: the paper's model under
  :func:`deltalib.paper.controller` for a joint-angle step, for one setting or for a
  grid of prediction horizons and rate weights.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .paper import controller, paper_model
from .simulation import SimulationResult, simulate

__all__ = [
    "ClippedLQR",
    "GridRun",
    "Recorder",
    "RunSummary",
    "run_step",
    "summarize_run",
    "tuning_grid",
]


def _per_channel(value: Any, n: int, name: str, default: float) -> NDArray[np.float64]:
    """A scalar or (n,) sequence as an (n,) float array (None -> default)."""
    if value is None:
        return np.full(n, float(default))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"ClippedLQR: {name} must be a number or {n} numbers, got {value!r}"
                         ) from exc
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or np.any(np.isnan(arr)):
        raise ValueError(
            f"ClippedLQR: {name} must be a number or {n} numbers (no NaN), got {value!r}"
        )
    return arr.copy()


class ClippedLQR:
    """A discrete LQR on the input moves, with its torques clipped at the limits.

    It minimises the MPC's unconstrained cost over an infinite horizon,
    ``sum ||W_y (y - r)||^2 + ||W_du du||^2``, written on the state
    ``xi = [x; u(k-1)]`` with input ``du`` (the same Riccati problem as
    ``LinearMPC(..., terminal_cost="dare")``), and applies
    ``u = clip(u(k-1) + clip(du, -du_max, du_max), u_min, u_max)``. The state is
    estimated from the measured outputs by a steady-state Kalman filter with the
    MPC's default noise model (unit white noise on each input and each output), fed
    with the input actually applied, so the clipping never corrupts the estimate.

    Parameters
    ----------
    model : control.StateSpace
        Continuous-time model without feedthrough; discretised with zero-order hold.
    dt : float
        Sample time in s.
    output_weight, rate_weight : float or array_like
        ``W_y`` (per output) and ``W_du`` (per input, > 0), as in
        :class:`~deltalib.mpc.LinearMPC`.
    u_min, u_max, du_max : float or array_like, optional
        Limits the output is clipped to (``None``: none); ``du_max`` per sample.

    Attributes
    ----------
    dt : float
    gain : ndarray, shape (nu, nx + nu)
        The LQR gain ``K`` of ``du = -K (xi - xi_s)``.
    u_min, u_max, du_max : ndarray
        The limits per input (``-inf``/``inf`` where there is none).

    Notes
    -----
    Written by hand (python-control has no reference-tracking LQR with a state
    estimator and saturation); the gain comes from :func:`control.dlqr` and the
    estimator from :func:`control.dlqe`. The steady state ``xi_s`` for a reference
    ``r`` solves ``(A - I) x_s + B u_s = 0``, ``C x_s = r``.
    """

    def __init__(self, model: ct.StateSpace, dt: float, *, output_weight: ArrayLike = 1.0,
                 rate_weight: ArrayLike = 0.1, u_min: ArrayLike | None = None,
                 u_max: ArrayLike | None = None, du_max: ArrayLike | None = None):
        if not isinstance(model, ct.StateSpace) or not model.isctime(strict=True):
            raise ValueError("ClippedLQR: model must be a continuous-time control.StateSpace")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"ClippedLQR: dt must be a positive number of seconds, got {dt!r}")
        sysd = ct.c2d(model, dt, method="zoh")
        A, B, C = (np.asarray(M, dtype=float) for M in (sysd.A, sysd.B, sysd.C))
        nx, nu = B.shape
        ny = C.shape[0]
        self.dt = float(dt)
        self.nu, self.ny, self.nx = nu, ny, nx
        wy = _per_channel(output_weight, ny, "output_weight", 1.0)
        wdu = _per_channel(rate_weight, nu, "rate_weight", 0.1)
        if np.any(wdu <= 0) or np.any(wy < 0):
            raise ValueError("ClippedLQR: rate_weight must be > 0 and output_weight >= 0")
        self.u_min = _per_channel(u_min, nu, "u_min", -np.inf)
        self.u_max = _per_channel(u_max, nu, "u_max", np.inf)
        self.du_max = _per_channel(du_max, nu, "du_max", np.inf)
        if np.any(self.u_min > self.u_max) or np.any(self.du_max <= 0):
            raise ValueError("ClippedLQR: need u_min <= u_max and du_max > 0")
        # LQR on xi = [x; u(k-1)] with input du
        Axi = np.block([[A, B], [np.zeros((nu, nx)), np.eye(nu)]])
        Bxi = np.vstack([B, np.eye(nu)])
        Q = np.zeros((nx + nu, nx + nu))
        Q[:nx, :nx] = C.T @ np.diag(wy**2) @ C
        self.gain, _, _ = ct.dlqr(Axi, Bxi, Q, np.diag(wdu**2))
        # steady-state Kalman filter (measurement update gain M)
        _, P, _ = ct.dlqe(A, np.eye(nx), C, B @ B.T, np.eye(ny))
        P = np.asarray(P)
        self._M = P @ C.T @ np.linalg.inv(C @ P @ C.T + np.eye(ny))
        kss = np.block([[A - np.eye(nx), B], [C, np.zeros((ny, nu))]])
        self._N = np.linalg.solve(kss, np.vstack([np.zeros((nx, ny)), np.eye(ny)]))
        self._A, self._B, self._C = A, B, C
        self.reset()

    def reset(self) -> None:
        """Zero state estimate and last input."""
        self._x = np.zeros(self.nx)
        self._u_prev = np.zeros(self.nu)

    def step(self, y: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """One control step from the measured output ``y`` and the reference ``r``.

        Parameters
        ----------
        y : array_like, shape (ny,)
        r : array_like, shape (ny,) or (k, ny)
            A preview is accepted; only its first row is used.

        Returns
        -------
        ndarray, shape (nu,)
            The clipped input.
        """
        yv = np.asarray(y, dtype=float).reshape(self.ny)
        rv = np.asarray(r, dtype=float)
        rv = rv[0] if rv.ndim == 2 else rv.reshape(self.ny)
        x_hat = self._x + self._M @ (yv - self._C @ self._x)
        target = self._N @ rv
        xi = np.concatenate([x_hat - target[:self.nx], self._u_prev - target[self.nx:]])
        du = np.clip(-self.gain @ xi, -self.du_max, self.du_max)
        u = np.clip(self._u_prev + du, self.u_min, self.u_max)
        self._x = self._A @ x_hat + self._B @ u
        self._u_prev = u
        return u


class Recorder:
    """Wrap a controller and record its disturbance estimate and slack at each step.

    :func:`~deltalib.simulation.simulate` keeps the signals ``t, y, u, r``; this
    wrapper also keeps, after each :meth:`step`, the controller's
    ``disturbance_estimate`` and the slack of its ``last_solution`` (when it has
    them). It forwards ``dt``, ``horizon``, ``nu``, ``ny`` and the limits.

    Parameters
    ----------
    controller : LinearMPC or any controller
        The controller to wrap.

    Attributes
    ----------
    controller : object
        The wrapped controller.
    disturbance : ndarray, shape (n, nd)
        ``controller.disturbance_estimate`` after each step (``nd = 0`` if none).
    slack : ndarray, shape (n,)
        ``controller.last_solution.slack`` after each step (zeros if none).
    """

    def __init__(self, controller: Any):
        if not callable(getattr(controller, "step", None)):
            raise ValueError("Recorder: controller needs a step(y, r) method")
        self.controller = controller
        self._d: list[NDArray] = []
        self._slack: list[float] = []

    def __getattr__(self, name: str) -> Any:
        if name in ("dt", "horizon", "nu", "ny", "u_min", "u_max", "du_max"):
            return getattr(self.controller, name)
        raise AttributeError(name)

    def reset(self) -> None:
        """Reset the controller and forget the records."""
        if callable(getattr(self.controller, "reset", None)):
            self.controller.reset()
        self._d, self._slack = [], []

    def step(self, y: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """Call the controller's ``step`` and record what it estimated and planned."""
        u = self.controller.step(y, r)
        d = getattr(self.controller, "disturbance_estimate", None)
        self._d.append(np.zeros(0) if d is None else np.asarray(d, dtype=float).copy())
        sol = getattr(self.controller, "last_solution", None)
        self._slack.append(0.0 if sol is None else float(sol.slack))
        return u

    @property
    def disturbance(self) -> NDArray[np.float64]:
        """The recorded disturbance estimates, shape (n, nd)."""
        if not self._d:
            return np.zeros((0, 0))
        return np.vstack([d.reshape(1, -1) for d in self._d])

    @property
    def slack(self) -> NDArray[np.float64]:
        """The recorded output-limit slacks, shape (n,)."""
        return np.asarray(self._slack, dtype=float)


@dataclass(frozen=True)
class RunSummary:
    """Figures of merit of a whole step-response run, over all outputs at once.

    For the per-channel rise time, overshoot and settling time of each stretch of a
    reference, see :func:`deltalib.metrics.step_metrics`; this summary adds the peak
    input and input rate that tuning trades against speed.

    Attributes
    ----------
    settling_time : float
        First time (s) from which every output stays within ``tol`` times the largest
        step of its reference; ``inf`` if it has not settled by the end of the run.
    overshoot : float
        Largest excursion beyond the final reference, in the direction of the step,
        over all outputs (0 if none).
    peak_input : float
        Largest ``|u|`` (e.g. N m).
    peak_rate : float
        Largest ``|u(k) - u(k-1)|`` per sample, counting the first sample from
        ``u_initial``.
    steady_state_error : float
        Largest ``|y - r|`` at the last sample.
    """

    settling_time: float
    overshoot: float
    peak_input: float
    peak_rate: float
    steady_state_error: float

    @property
    def settled(self) -> bool:
        """True if the response settled within the run."""
        return math.isfinite(self.settling_time)


def summarize_run(result: SimulationResult, tol: float = 0.02,
                 u_initial: ArrayLike = 0.0) -> RunSummary:
    """Settling time, overshoot, peak input and rate, final error of a step response.

    Parameters
    ----------
    result : SimulationResult
        A run with a constant reference (its last value is taken as the target).
    tol : float, default 0.02
        Width of the settling band relative to the largest step ``|r - y(0)|`` (2 %).
    u_initial : float or array_like, default 0
        The input before the first sample, for the first rate.

    Returns
    -------
    RunSummary
    """
    if not (0 < tol < 1):
        raise ValueError(f"summarize_run: tol must be between 0 and 1, got {tol!r}")
    y, r, u, t = result.y, result.r, result.u, result.t
    target = r[-1]
    step = target - y[0]
    size = float(np.abs(step).max())
    band = tol * size if size > 0 else tol
    err = np.abs(y - target).max(axis=1)
    outside = np.flatnonzero(~(err <= band))  # NaN counts as outside
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == t.size - 1:
        settling = math.inf
    else:
        settling = float(t[outside[-1] + 1])
    direction = np.sign(step)
    beyond = (y - target) * direction  # > 0 past the target
    overshoot = float(max(0.0, np.nanmax(beyond[:, direction != 0]))) if np.any(direction) \
        else 0.0
    u0 = np.broadcast_to(np.asarray(u_initial, dtype=float), (u.shape[1],))
    rates = np.abs(np.diff(np.vstack([u0, u]), axis=0))
    return RunSummary(
        settling_time=settling,
        overshoot=overshoot,
        peak_input=float(np.abs(u).max()),
        peak_rate=float(rates.max()),
        steady_state_error=float(np.abs(y[-1] - r[-1]).max()),
    )


def _reference(step_deg: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(step_deg, dtype=float)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"the step must be one angle or three angles in deg (finite), got {step_deg!r}"
        )
    return arr


def run_step(step_deg: ArrayLike, duration: float = 3.0, *,
             input_disturbance: ArrayLike | Callable[[float], ArrayLike] | None = None,
             x0: ArrayLike | None = None, record: bool = False,
             **controller_kwargs: Any) -> SimulationResult | tuple[SimulationResult, Recorder]:
    """A joint-angle step on the paper's model under :func:`deltalib.paper.controller`.

    Parameters
    ----------
    step_deg : float or array_like (3,)
        The constant reference in deg (one value for all joints, or one per joint),
        from rest at 0 deg.
    duration : float, default 3.0
        Length of the run in s.
    input_disturbance : array_like (3,) or callable, optional
        Torque added to the plant input in N m (see :func:`deltalib.simulation.simulate`).
    x0 : array_like (6,), optional
        Initial state of the plant (in the paper's coordinates).
    record : bool, default False
        Also return the :class:`Recorder` around the controller.
    **controller_kwargs
        Passed to :func:`deltalib.paper.controller` (``horizon``, ``rate_weight``,
        ``u_min``, ``y_max``, ``disturbance_model``, ``dt``, ...).

    Returns
    -------
    SimulationResult, or (SimulationResult, Recorder) if ``record``
    """
    ref = _reference(step_deg)
    rec = Recorder(controller(**controller_kwargs))
    result = simulate(paper_model(), rec, ref, duration, input_disturbance=input_disturbance,
                      x0=x0, output_unit="deg", input_unit="N m")
    return (result, rec) if record else result


@dataclass(frozen=True)
class GridRun:
    """One run of :func:`tuning_grid`.

    Attributes
    ----------
    horizon : int
    rate_weight : float
    result : SimulationResult
    metrics : RunSummary
    """

    horizon: int
    rate_weight: float
    result: SimulationResult
    metrics: RunSummary


def tuning_grid(horizons: Sequence[int], rate_weights: Sequence[float],
                step_deg: ArrayLike = 30.0, duration: float = 3.0,
                **controller_kwargs: Any) -> list[list[GridRun]]:
    """Step responses for every (horizon, rate weight) pair, with their metrics.

    Parameters
    ----------
    horizons : sequence of int
        Prediction horizons ``p`` (rows of the grid).
    rate_weights : sequence of float
        Rate weights ``W_du`` (columns).
    step_deg : float or array_like (3,), default 30
        The reference step in deg.
    duration : float, default 3.0
        Length of each run in s.
    **controller_kwargs
        Other settings for :func:`deltalib.paper.controller` (limits, control horizon,
        ...), the same for every run. The fast ``backend="qp"`` is the default.

    Returns
    -------
    list of list of GridRun
        ``grid[i][j]`` for ``horizons[i]`` and ``rate_weights[j]``.
    """
    if "horizon" in controller_kwargs or "rate_weight" in controller_kwargs:
        raise ValueError("tuning_grid: give horizon and rate_weight through the grid")
    m = int(controller_kwargs.pop("control_horizon", 2))
    grid = []
    for p in horizons:
        row = []
        for w in rate_weights:
            res = run_step(step_deg, duration, horizon=int(p), rate_weight=float(w),
                           control_horizon=min(m, int(p)), **controller_kwargs)
            row.append(GridRun(int(p), float(w), res, summarize_run(res)))
        grid.append(row)
    return grid
