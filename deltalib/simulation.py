"""Closed-loop simulation of a sampled controller with a linear or nonlinear plant.

The controller runs every ``controller.dt`` seconds: at ``t[k] = k dt`` it reads the
plant output ``y[k]`` and the reference, returns ``u[k]``, and the plant integrates with
``u[k]`` (plus the input disturbance) held until ``t[k+1]`` (zero-order hold). A linear
``control.StateSpace`` plant is advanced exactly with its zero-order-hold
discretisation; a python-control ``NonlinearIOSystem`` is integrated over each interval
with :func:`scipy.integrate.solve_ivp` (or, with ``integrator="rk4"`` or ``"rk2"``,
with fixed Runge-Kutta steps, for fast loops).

The fixed steps are the classical fourth-order Runge-Kutta method (``"rk4"``, four
evaluations of the dynamics per step) and the second-order midpoint method (``"rk2"``,
two). They are written here by hand: for a fast loop, e.g. 1 kHz, starting
``solve_ivp`` afresh on every interval costs more than the fixed steps. At 1 ms on the
robot RK4 agrees with the adaptive default to about 1e-9 deg and RK2 to about 1e-3 deg
(see the tests).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .validation import MAX_SAMPLES, positive_float, positive_int

__all__ = [
    "OPTIONAL_CONTROLLER_ATTRIBUTES",
    "Controller",
    "Recorder",
    "SimulationResult",
    "StepLog",
    "simulate",
    "unit_from_name",
]


class Controller(Protocol):
    """What :func:`simulate` needs from a controller, and what else it reads if present.

    Required:

    ``dt`` : float
        The sample time in s (a positive number): the controller runs at
        ``t[k] = k dt``.
    ``step(y, r) -> u``
        One control step: the measured output ``y`` (shape (ny,)) and the reference
        ``r`` (shape (ny,), or the preview (p, ny) for a controller with a ``horizon``
        p > 1) in, the plant input ``u`` (nu numbers) out.

    Optional (read with :func:`getattr`; a controller without them still runs):

    ``reset()``
        Called before the run when ``simulate(..., reset=True)`` (the default).
    ``horizon`` : int
        The prediction horizon p: with a reference function and ``preview=True``,
        ``step`` gets ``r(t[k] + dt), ..., r(t[k] + p dt)``.
    ``nu``, ``ny`` : int
        Checked against the plant's numbers of inputs and outputs before the run.
    ``u_min``, ``u_max``, ``du_max`` : array_like
        The controller's limits, copied into the :class:`SimulationResult` (for its
        plot and for checks).

    :class:`~deltalib.mpc.LinearMPC`, :class:`~deltalib.robot_mpc.RobotMPC`,
    :class:`~deltalib.tuning.ClippedLQR` and :class:`Recorder` have all of them
    (ClippedLQR no ``horizon``: it uses the current reference only).
    """

    dt: float

    def step(self, y: NDArray, r: NDArray) -> NDArray:
        """One control step: output and reference in, input out."""
        ...

    def reset(self) -> None:
        """Forget the past (optional for :func:`simulate`)."""
        ...


#: The attributes of a controller that :func:`simulate` reads when they exist.
OPTIONAL_CONTROLLER_ATTRIBUTES: tuple[str, ...] = (
    "reset", "horizon", "nu", "ny", "u_min", "u_max", "du_max")


_UNIT_SUFFIXES = {
    "deg": "deg", "rad": "rad", "m": "m", "mm": "mm", "Nm": "N m", "N_m": "N m",
    "rad_s": "rad/s", "deg_s": "deg/s", "m_s": "m/s", "N": "N",
}


def unit_from_name(name: str) -> str | None:
    """The unit a signal name ends with, e.g. ``"phi1_deg" -> "deg"`` (None if none).

    Parameters
    ----------
    name : str
        A signal name such as ``"theta1_rad"`` or ``"tau2_Nm"``.

    Returns
    -------
    str or None
    """
    for suffix in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
        if re.search(rf"(^|_)({re.escape(suffix)})$", name):
            return _UNIT_SUFFIXES[suffix]
    return None


@dataclass
class SimulationResult:
    """A closed-loop run, sampled at the controller's period.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times ``t[k] = k dt`` in s.
    y : ndarray, shape (n, ny)
        Output measured at ``t[k]`` (plant units).
    u : ndarray, shape (n, nu)
        Input computed from ``y[k]`` and held from ``t[k]`` to ``t[k+1]``.
    r : ndarray, shape (n, ny)
        Reference at ``t[k]``.
    x : ndarray, shape (n, nx)
        Plant state at ``t[k]``.
    d : ndarray, shape (n, nu)
        Input disturbance held from ``t[k]`` to ``t[k+1]`` (zeros if none).
    dt : float
        The sample time in s.
    output_names, input_names : list of str
        Signal names (from the plant).
    output_unit, input_unit : str or None
        Units for the axis labels.
    u_min, u_max, du_max : ndarray or None
        The controller's limits, if it has them (for plotting and checks).
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    r: NDArray[np.float64]
    x: NDArray[np.float64]
    d: NDArray[np.float64]
    dt: float
    output_names: list[str] = field(default_factory=list)
    input_names: list[str] = field(default_factory=list)
    output_unit: str | None = None
    input_unit: str | None = None
    u_min: NDArray[np.float64] | None = None
    u_max: NDArray[np.float64] | None = None
    du_max: NDArray[np.float64] | None = None

    @property
    def error(self) -> NDArray[np.float64]:
        """Tracking error ``y - r``, shape (n, ny)."""
        return self.y - self.r

    def plot(self, *, output_unit: str | None = None, input_unit: str | None = None,
             title: str | None = None, fig: Any = None):
        """Outputs against references on top, inputs (with their limits) below.

        Parameters
        ----------
        output_unit, input_unit : str, optional
            Units for the axis labels (default: the result's units).
        title : str, optional
            Figure title.
        fig : matplotlib.figure.Figure, optional
            Figure to draw into (a new one by default).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        ou = output_unit or self.output_unit
        iu = input_unit or self.input_unit
        if fig is None:
            fig = plt.figure(figsize=(7, 5.5))
        ax_y, ax_u = fig.subplots(2, 1, sharex=True)
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for j in range(self.y.shape[1]):
            c = colors[j % len(colors)]
            name = self.output_names[j] if j < len(self.output_names) else f"y{j + 1}"
            ax_y.plot(self.t, self.y[:, j], color=c, label=name)
            ax_y.step(self.t, self.r[:, j], where="post", color=c, linestyle="--", linewidth=1,
                      label=f"{name} reference")
        ax_y.set_ylabel(f"output [{ou}]" if ou else "output")
        ax_y.legend(loc="best", fontsize="small", ncol=2)
        ax_y.grid(True, alpha=0.3)
        for j in range(self.u.shape[1]):
            c = colors[j % len(colors)]
            name = self.input_names[j] if j < len(self.input_names) else f"u{j + 1}"
            ax_u.step(self.t, self.u[:, j], where="post", color=c, label=name)
        for lim, label in ((self.u_min, "limit"), (self.u_max, None)):
            if lim is None:
                continue
            for j, value in enumerate(np.atleast_1d(lim)):
                if np.isfinite(value):
                    ax_u.axhline(value, color=colors[j % len(colors)], linestyle=":",
                                 linewidth=1, label=label if j == 0 else None)
        ax_u.set_ylabel(f"input [{iu}]" if iu else "input")
        ax_u.set_xlabel("time [s]")
        ax_u.legend(loc="best", fontsize="small", ncol=2)
        ax_u.grid(True, alpha=0.3)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        return fig


# ------------------------------------------------------------------ per-step records
class StepLog:
    """What a controller reports after each step: its time, disturbance estimate, slack.

    :func:`simulate` keeps the signals ``t, y, u, r, x, d``; a :class:`StepLog` keeps,
    per step, what only the controller knows. It is the one per-step recorder of
    deltalib: :class:`Recorder` fills one around any controller, and
    :class:`~deltalib.robot_mpc.RobotMPC` fills its own.

    Attributes
    ----------
    step_times : list of float
        Wall-clock time of each step in s (for cost comparisons; never asserted in
        tests).
    disturbances : list of ndarray
        The controller's ``disturbance_estimate`` after each step (an empty array
        when it has none).
    slacks : list of float
        The slack of the controller's ``last_solution`` after each step (0 when it has
        none).
    """

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        """Forget every record."""
        self.step_times: list[float] = []
        self.disturbances: list[NDArray[np.float64]] = []
        self.slacks: list[float] = []

    def record(self, controller: Any, seconds: float) -> None:
        """Append what ``controller`` reports after a step that took ``seconds`` s.

        Parameters
        ----------
        controller : object
            Read for ``disturbance_estimate`` and ``last_solution.slack`` (if present).
        seconds : float
            The wall-clock time of the step.
        """
        d = getattr(controller, "disturbance_estimate", None)
        self.disturbances.append(np.zeros(0) if d is None else np.array(d, dtype=float))
        sol = getattr(controller, "last_solution", None)
        self.slacks.append(0.0 if sol is None else float(sol.slack))
        self.step_times.append(float(seconds))

    def __len__(self) -> int:
        return len(self.step_times)

    @property
    def disturbance(self) -> NDArray[np.float64]:
        """The recorded disturbance estimates, shape (n, nd) ((0, 0) before any step)."""
        if not self.disturbances:
            return np.zeros((0, 0))
        return np.vstack([d.reshape(1, -1) for d in self.disturbances])

    @property
    def slack(self) -> NDArray[np.float64]:
        """The recorded output-limit slacks, shape (n,)."""
        return np.asarray(self.slacks, dtype=float)


class Recorder:
    """Wrap a controller and record, at each step, what :func:`simulate` does not keep.

    After each :meth:`step` it keeps (in a :class:`StepLog`) the controller's
    ``disturbance_estimate``, the slack of its ``last_solution`` and the step's
    wall-clock time. It forwards the optional attributes of the :class:`Controller`
    protocol (``dt``, ``horizon``, ``nu``, ``ny`` and the limits).

    Parameters
    ----------
    controller : Controller
        The controller to wrap.

    Attributes
    ----------
    controller : object
        The wrapped controller.
    log : StepLog
        The records.

    Raises
    ------
    TypeError
        If ``controller`` has no ``step(y, r)`` method.
    """

    _FORWARDED = ("dt", "horizon", "nu", "ny", "u_min", "u_max", "du_max")

    def __init__(self, controller: Any):
        if not callable(getattr(controller, "step", None)):
            raise TypeError(
                f"Recorder: controller needs a step(y, r) method, got "
                f"{type(controller).__name__}; pass e.g. a LinearMPC"
            )
        self.controller = controller
        self.log = StepLog()

    def __getattr__(self, name: str) -> Any:
        if name in Recorder._FORWARDED:
            return getattr(self.controller, name)
        raise AttributeError(name)

    def reset(self) -> None:
        """Reset the controller and forget the records."""
        if callable(getattr(self.controller, "reset", None)):
            self.controller.reset()
        self.log.clear()

    def step(self, y: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """Call the controller's ``step`` and record what it estimated and planned.

        Parameters
        ----------
        y, r : array_like
            As for the controller.

        Returns
        -------
        ndarray
            The controller's input.
        """
        start = time.perf_counter()
        u = self.controller.step(y, r)
        self.log.record(self.controller, time.perf_counter() - start)
        return u

    @property
    def disturbance(self) -> NDArray[np.float64]:
        """The recorded disturbance estimates, shape (n, nd)."""
        return self.log.disturbance

    @property
    def slack(self) -> NDArray[np.float64]:
        """The recorded output-limit slacks, shape (n,)."""
        return self.log.slack

    @property
    def step_times(self) -> list[float]:
        """The wall-clock time of each step in s."""
        return self.log.step_times


# ------------------------------------------------------------------ signals
def _signal(value: Any, n: int, name: str) -> Callable[[float], NDArray] | NDArray:
    """A constant (n,) array, or a function of time checked to return (n,)."""
    if callable(value):
        return value
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"simulate: {name} must be {n} numbers or a function of time, got "
            f"{type(value).__name__} {value!r:.60}"
        ) from exc
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(
            f"simulate: {name} must have shape ({n},) or be a function of time returning"
            f" shape ({n},), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"simulate: {name} must be finite, got {arr}")
    return arr


def _at(sig: Callable[[float], NDArray] | NDArray, t: float, n: int, name: str) -> NDArray:
    if not callable(sig):
        return sig
    v = np.asarray(sig(t), dtype=float)
    if v.shape == () and n == 1:
        v = v.reshape(1)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ValueError(
            f"simulate: {name}(t={t:g}) must return {n} finite numbers, got {v!r}"
        )
    return v


def _reference_for_step(ref: Callable[[float], NDArray] | NDArray, rk: NDArray, tk: float,
                        dt: float, ny: int, horizon: int, preview: bool) -> NDArray:
    """What ``controller.step`` gets as ``r`` at ``t[k]``: ``r(t[k])`` or the preview."""
    if not (callable(ref) and preview):
        return rk
    if horizon <= 1:
        return _at(ref, tk + dt, ny, "reference")
    # one conversion and one check for the whole preview (cheap at 1 kHz); the
    # per-sample checks only when something is off, for their message
    rows = [ref(tk + i * dt) for i in range(1, horizon + 1)]
    try:
        rstep = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        rstep = np.zeros(0)
    if ny == 1 and rstep.shape == (horizon,):
        rstep = rstep.reshape(horizon, 1)
    if rstep.shape != (horizon, ny) or not np.isfinite(rstep).all():
        rstep = np.vstack([_at(lambda _s, v=v: v, tk + i * dt, ny, "reference")
                           for i, v in enumerate(rows, start=1)])
    return rstep


class _Preview:
    """The preview ``r(t[k+1]), ..., r(t[k+p])`` at the sample times ``t[j] = j dt``.

    Each sample time is evaluated (and checked) once per run, not ``p`` times: the rows
    are kept in a ring, stored twice so that the ``p`` rows of any step are contiguous.
    """

    def __init__(self, ref: Callable[[float], NDArray], dt: float, ny: int, horizon: int):
        self.ref, self.dt, self.ny, self.p = ref, dt, ny, horizon
        self.ring = np.empty((2 * horizon, ny))
        for j in range(1, horizon + 1):
            self._put(j)

    def _put(self, j: int) -> None:
        row = _at(self.ref, j * self.dt, self.ny, "reference")
        i = j % self.p
        self.ring[i] = self.ring[i + self.p] = row

    def at(self, k: int) -> NDArray:
        """The preview of step ``k`` (steps come in order, 0, 1, 2, ...)."""
        if k:
            self._put(k + self.p)
        s0 = (k + 1) % self.p
        return self.ring[s0:s0 + self.p].copy()


# ------------------------------------------------------------------ the plant
def _fixed_step(plant: ct.NonlinearIOSystem, method: str, t0: float, x: NDArray,
                v: NDArray, h: float, n: int) -> NDArray:
    """``n`` explicit Runge-Kutta steps of length ``h`` with the input ``v`` held:
    the classical fourth-order method (``"rk4"``) or the second-order midpoint method
    (``"rk2"``)."""
    # a plant may offer the same arithmetic faster (deltalib's robot does it on floats);
    # not when its dynamics were replaced on the instance (e.g. wrapped to be timed)
    own = None if "dynamics" in vars(plant) else getattr(plant, "fixed_step", None)
    if own is not None:
        x_next = own(method, t0, x, v, h, n)
        if x_next is not None:
            return x_next
    f = plant.dynamics
    t = t0
    for _ in range(n):
        k1 = np.asarray(f(t, x, v), dtype=float).ravel()
        k2 = np.asarray(f(t + 0.5 * h, x + 0.5 * h * k1, v), dtype=float).ravel()
        if method == "rk2":
            x = x + h * k2
        else:
            k3 = np.asarray(f(t + 0.5 * h, x + 0.5 * h * k2, v), dtype=float).ravel()
            k4 = np.asarray(f(t + h, x + h * k3, v), dtype=float).ravel()
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t += h
    return x


class _SampledPlant:
    """The plant between two samples: its output at ``t[k]`` and its state at ``t[k+1]``.

    A linear plant is advanced exactly with its zero-order-hold discretisation, a
    discrete nonlinear one by its update function, a continuous nonlinear one by
    :func:`scipy.integrate.solve_ivp` or fixed Runge-Kutta steps.
    """

    def __init__(self, plant: ct.StateSpace | ct.NonlinearIOSystem, dt: float, *,
                 integrator: str, substeps: int, method: str, rtol: float, atol: float):
        self.plant, self.dt = plant, dt
        self.nx, self.ny = plant.nstates, plant.noutputs
        self.discrete = plant.isdtime(strict=True)
        self.linear = isinstance(plant, ct.StateSpace)
        self.integrator, self.substeps = integrator, substeps
        self.method, self.rtol, self.atol = method, rtol, atol
        if self.linear:
            sysd = plant if self.discrete else ct.sample_system(plant, dt, method="zoh")
            self.A, self.B, self.C, self.D = (np.asarray(M, dtype=float)
                                              for M in (sysd.A, sysd.B, sysd.C, sysd.D))

    def output(self, tk: float, xk: NDArray, uk: NDArray) -> NDArray:
        """The output at ``tk`` for the state ``xk`` and the input ``uk``."""
        if self.linear:
            return self.C @ xk + self.D @ uk
        return np.asarray(self.plant.output(tk, xk, uk), dtype=float).reshape(self.ny)

    def advance(self, tk: float, x: NDArray, v: NDArray) -> NDArray:
        """The state at ``tk + dt`` from ``x`` at ``tk`` with the input ``v`` held."""
        plant, t_next = self.plant, tk + self.dt
        if self.linear:
            x = self.A @ x + self.B @ v
        elif self.discrete:
            x = np.asarray(plant.dynamics(tk, x, v), dtype=float).reshape(self.nx)
        elif self.integrator != "solve_ivp":
            x = _fixed_step(plant, self.integrator, tk, x, v, self.dt / self.substeps,
                            self.substeps)
        else:
            def rhs(s: float, z: NDArray) -> NDArray:
                return np.asarray(plant.dynamics(s, z, v), dtype=float).ravel()

            sol = solve_ivp(rhs, (tk, t_next), x, method=self.method, rtol=self.rtol,
                            atol=self.atol)
            if not sol.success:
                raise RuntimeError(
                    f"simulate: the plant integration failed on [{tk:g}, {t_next:g}] s:"
                    f" {sol.message}"
                )
            x = sol.y[:, -1]
        if not math.isfinite(float(x.sum())) and not np.all(np.isfinite(x)):  # 2 us less
            raise RuntimeError(f"simulate: the plant state became non-finite at t={t_next:g} s")
        return x


# ------------------------------------------------------------------ checks
def _check_plant(plant: Any) -> None:
    if isinstance(plant, (ct.StateSpace, ct.NonlinearIOSystem)):
        return
    hint = " (e.g. control.nlsys(...))"
    if isinstance(plant, str) or type(plant).__name__ == "DeltaRobot":
        hint = (" : for the robot pass deltalib.dynamics.nonlinear_plant(robot), e.g. "
                "nonlinear_plant(DeltaRobot.preset('book_default')), or a linear model"
                " such as deltalib.linearize(robot, theta0)")
    raise TypeError(
        "simulate: plant must be a control.StateSpace or a control.NonlinearIOSystem,"
        f" got {type(plant).__name__} {plant!r:.60}{hint}"
    )


def _check_controller(controller: Any, nu: int, ny: int) -> float:
    """The controller's sample time, after checking it against the protocol and plant."""
    name = type(controller).__name__
    if isinstance(controller, str):
        raise TypeError(
            f"simulate: controller must be a controller object, got the string "
            f"{controller!r}; build one first, e.g. deltalib.robot_mpc.robot_controller("
            "robot) or deltalib.paper.controller()"
        )
    if getattr(controller, "dt", None) is None or not callable(getattr(controller, "step", None)):
        raise TypeError(
            f"simulate: controller needs a dt attribute and a step(y, r) method (see "
            f"deltalib.simulation.Controller), got {name}"
        )
    dt = positive_float(controller.dt, "controller.dt", "simulate", unit="s")
    for attr, size in (("nu", nu), ("ny", ny)):
        have = getattr(controller, attr, None)
        if have is not None and have != size:
            raise ValueError(
                f"simulate: the controller has {attr}={have} but the plant has {size}"
            )
    return dt


def _sample_count(duration: Any, dt: float) -> int:
    """The number of samples ``round(duration / dt) + 1``, at most ``MAX_SAMPLES``."""
    if isinstance(duration, bool) or not isinstance(
            duration, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"simulate: duration must be a number of seconds, got "
            f"{type(duration).__name__} {duration!r:.60}"
        )
    duration = float(duration)
    if not (math.isfinite(duration) and duration >= 0):
        raise ValueError(f"simulate: duration must be >= 0 seconds, got {duration!r}")
    steps = duration / dt
    if steps + 1 > MAX_SAMPLES:
        raise ValueError(
            f"simulate: duration={duration:g} s at dt={dt:g} s means {steps + 1:.4g} samples,"
            f" more than the {MAX_SAMPLES:,} this function allocates; shorten the run or"
            " raise the controller's dt"
        )
    return int(round(steps)) + 1


def _check_plant_timing(plant: ct.StateSpace | ct.NonlinearIOSystem, dt: float,
                        integrator: str, substeps: Any) -> int:
    if plant.isdtime(strict=True) and plant.dt is not True and not math.isclose(
            float(plant.dt), dt, rel_tol=1e-9):
        raise ValueError(
            f"simulate: the discrete plant has dt={plant.dt} s but the controller dt={dt} s"
        )
    if integrator not in ("solve_ivp", "rk4", "rk2"):
        raise ValueError(
            f'simulate: integrator must be "solve_ivp", "rk4" or "rk2", got {integrator!r}'
        )
    return positive_int(substeps, "substeps", "simulate")


def _initial_state(x0: Any, nx: int) -> NDArray:
    if x0 is None:
        return np.zeros(nx)
    try:
        x = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"simulate: x0 must be {nx} finite numbers, got {x0!r:.60}") from exc
    if x.shape != (nx,) or not np.all(np.isfinite(x)):
        raise ValueError(f"simulate: x0 must be {nx} finite numbers, got {x0!r}")
    return x


def _controller_input(controller: Any, yk: NDArray, rstep: NDArray, nu: int,
                      tk: float) -> NDArray:
    """``controller.step(y, r)`` as ``nu`` numbers, or an error naming the controller."""
    out = controller.step(yk, rstep)
    name = type(controller).__name__
    try:
        uk = np.asarray(out, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"simulate: {name}.step(y, r) at t={tk:g} s returned {type(out).__name__} "
            f"{out!r:.60}, expected {nu} numbers (one per plant input)"
        ) from exc
    if uk.size != nu:
        raise ValueError(
            f"simulate: {name}.step(y, r) at t={tk:g} s returned {uk.size} value(s) "
            f"{np.array2string(uk.ravel(), precision=4)} (shape {uk.shape}), but the plant"
            f" has {nu} input(s); return one input per plant input"
        )
    return uk.reshape(nu)


def _limit(controller: Any, name: str) -> NDArray | None:
    v = getattr(controller, name, None)
    return None if v is None else np.asarray(v, dtype=float)


def _loop(controller: Any, sampled: _SampledPlant, ref: Any, dist: Any, x: NDArray,
          t: NDArray, horizon: int, preview: bool) -> tuple[NDArray, ...]:
    """The closed loop over the samples ``t``: the arrays y, u, r, x, d of the result."""
    n, dt = t.size, sampled.dt
    nx, ny = sampled.nx, sampled.ny
    nu = sampled.plant.ninputs
    Y, U, R, X, D = (np.zeros((n, k)) for k in (ny, nu, ny, nx, nu))
    u_held = np.zeros(nu)  # for an output with feedthrough before the first move
    ring = _Preview(ref, dt, ny, horizon) if callable(ref) and preview and horizon > 1 else None
    for k in range(n):
        tk = t[k]
        dk = _at(dist, tk, nu, "input_disturbance")
        yk = sampled.output(tk, x, u_held + dk)
        rk = _at(ref, tk, ny, "reference")
        rstep = (ring.at(k) if ring is not None
                 else _reference_for_step(ref, rk, tk, dt, ny, horizon, preview))
        uk = _controller_input(controller, yk, rstep, nu, tk)
        X[k], Y[k], U[k], R[k], D[k] = x, yk, uk, rk, dk
        u_held = uk
        if k < n - 1:
            x = sampled.advance(tk, x, uk + dk)
    return Y, U, R, X, D


def simulate(
    plant: ct.StateSpace | ct.NonlinearIOSystem,
    controller: Controller,
    reference: ArrayLike | Callable[[float], ArrayLike],
    duration: float,
    input_disturbance: ArrayLike | Callable[[float], ArrayLike] | None = None,
    x0: ArrayLike | None = None,
    *,
    preview: bool = True,
    output_unit: str | None = None,
    input_unit: str | None = None,
    reset: bool = True,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    method: str = "RK45",
    integrator: str = "solve_ivp",
    substeps: int = 1,
) -> SimulationResult:
    """Run ``controller`` in closed loop with ``plant`` for ``duration`` seconds.

    Parameters
    ----------
    plant : control.StateSpace or control.NonlinearIOSystem
        The plant, continuous-time (integrated between samples with the input held) or
        discrete-time with the controller's sample time.
    controller : Controller
        Anything with ``dt`` (s) and ``step(y, r) -> u`` (see :class:`Controller` for
        the optional ``reset``, ``horizon``, ``nu``, ``ny`` and limits), e.g.
        :class:`deltalib.mpc.LinearMPC`.
    reference : array_like (ny,) or callable
        A constant reference, or a function ``r(t) -> (ny,)``. For a function and a
        controller with a ``horizon`` p, ``step`` gets the preview
        ``r(t[k] + dt), ..., r(t[k] + p dt)`` (shape (p, ny)) if ``preview`` is True,
        else ``r(t[k])`` only.
    duration : float
        Length of the run in s; the samples are ``t[k] = k dt`` for
        ``k = 0 .. round(duration / dt)``, at most
        :data:`deltalib.validation.MAX_SAMPLES` of them.
    input_disturbance : array_like (nu,) or callable, optional
        Added to the plant input. A function of time is sampled at ``t[k]`` and held over
        the interval like the input, for both kinds of plant.
    x0 : array_like, optional
        Initial plant state (default zeros).
    preview : bool, default True
        Give the controller the future reference when ``reference`` is a function.
    output_unit, input_unit : str, optional
        Units for the result's plot labels (default: from the signal names, e.g.
        ``phi1_deg``).
    reset : bool, default True
        Call ``controller.reset()`` before the run.
    rtol, atol, method
        :func:`scipy.integrate.solve_ivp` settings for a nonlinear continuous plant.
    integrator : {"solve_ivp", "rk4", "rk2"}, default "solve_ivp"
        How a nonlinear continuous plant is integrated over each sample interval:
        adaptively by :func:`scipy.integrate.solve_ivp`, or by ``substeps`` fixed steps
        of fourth- or second-order Runge-Kutta (see the module docstring). Ignored for
        a linear plant (advanced exactly).
    substeps : int, default 1
        Number of fixed steps per sample interval.

    Returns
    -------
    SimulationResult
        ``t`` (n,), ``y`` (n, ny), ``u`` (n, nu), ``r`` (n, ny), ``x`` (n, nx), ``d``.

    Raises
    ------
    TypeError
        For a plant of another kind (e.g. a preset name), a controller without ``dt``
        and ``step``, or a duration, ``substeps`` or signal that is not numbers.
    ValueError
        For mismatched sizes or sample times, a negative duration or one of more than
        :data:`~deltalib.validation.MAX_SAMPLES` samples, a signal of the wrong shape,
        or a controller that returns the wrong number of inputs (named).
    """
    _check_plant(plant)
    nx, nu, ny = plant.nstates, plant.ninputs, plant.noutputs
    dt = _check_controller(controller, nu, ny)
    n = _sample_count(duration, dt)
    substeps = _check_plant_timing(plant, dt, integrator, substeps)
    ref = _signal(reference, ny, "reference")
    dist = _signal(0.0 if input_disturbance is None else input_disturbance, nu,
                   "input_disturbance")
    x = _initial_state(x0, nx)
    horizon = int(getattr(controller, "horizon", 1) or 1)
    sampled = _SampledPlant(plant, dt, integrator=integrator, substeps=substeps,
                            method=method, rtol=rtol, atol=atol)
    t = np.arange(n) * dt
    if reset and callable(getattr(controller, "reset", None)):
        controller.reset()
    Y, U, R, X, D = _loop(controller, sampled, ref, dist, x, t, horizon, preview)
    onames, inames = list(plant.output_labels), list(plant.input_labels)
    return SimulationResult(
        t=t, y=Y, u=U, r=R, x=X, d=D, dt=dt, output_names=onames, input_names=inames,
        output_unit=output_unit or (unit_from_name(onames[0]) if onames else None),
        input_unit=input_unit or (unit_from_name(inames[0]) if inames else None),
        u_min=_limit(controller, "u_min"), u_max=_limit(controller, "u_max"),
        du_max=_limit(controller, "du_max"),
    )
