"""Tools for chapter 12: constraints, disturbance estimation and tuning experiments.

* :class:`ClippedLQR`: the unconstrained optimum of the MPC's cost over an infinite
  horizon (a discrete LQR on the input moves) whose torques are simply clipped at the
  limits: the naive alternative to planning with the limits;
* :class:`~deltalib.simulation.Recorder` (it lives in :mod:`deltalib.simulation`; importable
  from here too): wraps a
  :class:`~deltalib.mpc.LinearMPC` and records, at every step, what
  :func:`~deltalib.simulation.simulate` does not keep (the disturbance estimate and
  the output-limit slack);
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

from .mpc import KalmanFilter, augmented_model
from .mpc.formulation import QPWeights, lqr_move_gain
from .paper import controller, paper_model
from .simulation import Recorder, SimulationResult, simulate
from .validation import per_channel, positive_float, weights

__all__ = [
    "ClippedLQR",
    "GridRun",
    "RunSummary",
    "run_step",
    "summarize_run",
    "tuning_grid",
]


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
    estimator : KalmanFilter
        The steady-state Kalman filter of the discretised model.
    u_min, u_max, du_max : ndarray
        The limits per input (``-inf``/``inf`` where there is none).

    Notes
    -----
    Composed from the MPC's parts (python-control has no reference-tracking LQR with a
    state estimator and saturation): the plant from
    :func:`~deltalib.mpc.augmented_model` (no disturbance states), the gain from the
    MPC's own stage-cost LQR (``deltalib.mpc.formulation.lqr_move_gain``, solved by
    :func:`control.dare`) and the estimator :class:`~deltalib.mpc.KalmanFilter`. The steady
    state ``xi_s`` for a reference ``r`` solves ``(A - I) x_s + B u_s = 0``, ``C x_s = r``.
    """

    def __init__(self, model: ct.StateSpace, dt: float, *, output_weight: ArrayLike = 1.0,
                 rate_weight: ArrayLike = 0.1, u_min: ArrayLike | None = None,
                 u_max: ArrayLike | None = None, du_max: ArrayLike | None = None):
        where = "ClippedLQR"
        if not isinstance(model, ct.StateSpace):
            raise TypeError(f"{where}: model must be a continuous-time control.StateSpace, got "
                            f"{type(model).__name__}; e.g. deltalib.paper.paper_model()")
        if not model.isctime(strict=True):
            raise ValueError(f"{where}: model must be a continuous-time control.StateSpace "
                             f"(it is discretised here), got one with dt={model.dt}")
        self.dt = positive_float(dt, "dt", where, unit="s")
        sysd = ct.c2d(model, self.dt, method="zoh")
        plant = augmented_model(sysd.A, sysd.B, sysd.C, disturbance_model=None)
        A, B, C = plant.A, plant.B, plant.C
        nx, nu = B.shape
        ny = C.shape[0]
        self.nu, self.ny, self.nx = nu, ny, nx
        wy = weights(output_weight, ny, "output_weight", where)
        wdu = weights(rate_weight, nu, "rate_weight", where)
        if np.any(wdu <= 0):
            raise ValueError(f"{where}: rate_weight must be > 0 on every input (the LQR "
                             f"needs a cost on every move), got {wdu}")
        self.u_min = per_channel(u_min, nu, "u_min", where, default=-np.inf, allow_inf=True)
        self.u_max = per_channel(u_max, nu, "u_max", where, default=np.inf, allow_inf=True)
        self.du_max = per_channel(du_max, nu, "du_max", where, default=np.inf, allow_inf=True)
        if np.any(self.u_min > self.u_max) or np.any(self.du_max <= 0):
            raise ValueError(f"{where}: need u_min <= u_max and du_max > 0, got u_min="
                             f"{self.u_min}, u_max={self.u_max}, du_max={self.du_max}")
        # the LQR of the MPC's stage cost on xi = [x; u(k-1)] with input du
        self.gain, _ = lqr_move_gain(plant, QPWeights(output=wy, rate=wdu, input=np.zeros(nu),
                                                      u_target=np.zeros(nu)))
        # the steady-state Kalman filter with unit noise on each input and each output
        self.estimator = KalmanFilter(A, C, np.eye(nu), np.eye(ny), B=B, noise_input=B)
        kss = np.block([[A - np.eye(nx), B], [C, np.zeros((ny, nu))]])
        self._N = np.linalg.solve(kss, np.vstack([np.zeros((nx, ny)), np.eye(ny)]))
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
        x_hat = self.estimator.update(self._x, yv)
        target = self._N @ rv
        xi = np.concatenate([x_hat - target[:self.nx], self._u_prev - target[self.nx:]])
        du = np.clip(-self.gain @ xi, -self.du_max, self.du_max)
        u = np.clip(self._u_prev + du, self.u_min, self.u_max)
        self._x = self.estimator.predict(x_hat, u)
        self._u_prev = u
        return u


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
    if step_deg is None:
        raise TypeError("run_step: step_deg must be one angle or three angles in deg, got None")
    return per_channel(step_deg, 3, "step_deg (one angle or three angles in deg)",
                       "run_step", default=0.0)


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
        Initial state of the plant (in the paper's coordinates). The controller does
        not know it: like a real controller it starts its estimate from the first
        measurement (see Notes).
    record : bool, default False
        Also return the :class:`~deltalib.simulation.Recorder` around the controller.
    **controller_kwargs
        Passed to :func:`deltalib.paper.controller` (``horizon``, ``rate_weight``,
        ``u_min``, ``y_max``, ``disturbance_model``, ``dt``, ...).

    Returns
    -------
    SimulationResult, or (SimulationResult, Recorder) if ``record``

    Notes
    -----
    The controller's estimate starts from the first measurement ``y(0) = C x0``, not
    from the nominal point: its predicted state is the least-squares (minimum-norm)
    plant state that explains ``y(0)``, which for the paper's model (outputs = joint
    angles) is the robot at rest at the measured angles, with a zero disturbance
    estimate. Starting from zero instead would make the first innovation the whole
    initial angle, explained by a large bogus disturbance. Without ``x0`` both are
    zero.
    """
    ref = _reference(step_deg)
    plant = paper_model()
    mpc = controller(**controller_kwargs)
    rec = Recorder(mpc)
    rec.reset()
    mpc.reset(x_pred=_state_from_measurement(mpc, plant.C @ _start(x0, plant.nstates)))
    result = simulate(plant, rec, ref, duration, input_disturbance=input_disturbance,
                      x0=x0, output_unit="deg", input_unit="N m", reset=False)
    return (result, rec) if record else result


def _start(x0: ArrayLike | None, nx: int) -> NDArray[np.float64]:
    """The plant's initial state as an array (zeros for None; simulate checks it)."""
    if x0 is None:
        return np.zeros(nx)
    try:
        x = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return np.zeros(nx)  # simulate raises the readable error
    return x if x.shape == (nx,) and np.all(np.isfinite(x)) else np.zeros(nx)


def _state_from_measurement(mpc: Any, y0: ArrayLike) -> NDArray[np.float64]:
    """The plant state, as a deviation from nominal, that explains ``y0`` with least norm.

    ``argmin ||x||`` subject to ``C_plant x = y0 - y_nominal`` (a least-squares fit if
    no state does), by :func:`numpy.linalg.lstsq`.
    """
    c_plant = np.asarray(mpc.C)[:, : mpc.nx_plant]
    dy = np.asarray(y0, dtype=float) - np.asarray(mpc.y_nominal, dtype=float)
    return np.linalg.lstsq(c_plant, dy, rcond=None)[0]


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
