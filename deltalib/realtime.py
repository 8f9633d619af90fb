"""Real time: how long one step of the book's linear MPC takes, against its floor and peers.

The measurements of chapter 15 and of ``benchmarks/mpc_step.py`` (which only adds the
command line, the tables and the plot)::

    python benchmarks/mpc_step.py            # full run (a few minutes; python-control is slow)
    python benchmarks/mpc_step.py --quick    # short run (about half a minute)

Everything is measured in ONE process, so that the ratios between methods are
meaningful on a noisy machine: each number is the median (and 95th percentile) of many
repetitions of the same closed-loop sequence of steps. Nothing here asserts a time.

The problem is the paper's model (:func:`deltalib.paper.paper_model`) with the book's
controller (:func:`deltalib.paper.controller`), horizon and control horizon 20, the
paper's torque-rate limit and a torque limit of 1 N m, so that the torque limit binds
at the start of each reference step of the paper's Figure 6 scenario.

The methods, all fed with the same measurements:

1. ``LinearMPC(backend="qp")``, the fast path (condensed QP, DAQP, warm start);
2. ``LinearMPC(backend="cvxpy")``, the readable path (cvxpy Parameters, Clarabel);
3. the floor: a bare DAQP model, set up once with the same Hessian and constraint
   matrix, given the precomputed linear term and bounds of each step (``update`` then
   ``solve``): what the solver alone needs for this formulation;
4. a plain cvxpy problem of the same size, rebuilt and solved every step, and the same
   problem built once with Parameters (both with Clarabel at the same tolerances);
5. python-control's ``OptimalControlProblem.compute_trajectory`` on the same QP
   (shooting, SciPy's SLSQP), for a few steps only.

Chapter 15, the benchmark and ``tests/test_benchmark_correctness.py`` use these
functions; they reach the controller only through its public parts (``LinearMPC.qp``,
``LinearMPC.fast_path``, ``LinearMPC.estimator``).
"""

from __future__ import annotations

import contextlib
import gc
import math
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import control as ct
import control.optimal as opt
import cvxpy as cp
import daqp
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import LinearConstraint

from . import dynamics as _dyn
from . import kinematics as _kin
from .dynamics import nonlinear_plant
from .kinematics import fk, sample_workspace
from .linear import linearize, operating_point
from .mpc import LinearMPC, MPCSolution
from .mpc.backends import DAQPBackend
from .paper import DT, SCENARIOS, TORQUE_RATE_LIMIT, controller, paper_model
from .robot import DeltaRobot
from .robot_mpc import robot_controller
from .simulation import simulate
from .trajectory import joint_reference, pick_and_place
from .validation import _F64

__all__ = [
    "CLARABEL_OPTIONS", "HORIZON", "TORQUE_LIMIT", "BareQP", "CvxpyParameterProblem",
    "ReadableMPC", "Recording", "qp_data", "Timing", "benchmark_table", "condensed_flops",
    "cvxpy_rebuilt_step",
    "format_table", "horizon_scaling", "make_controller", "nonlinear_loop",
    "python_control_step", "record_closed_loop", "sparse_cvxpy_problem", "step_stages",
    "time_calls", "warm_vs_cold", "TIMED_METHODS", "first_input",
    "batched_only", "loop_factors", "one_pose_table", "per_call", "spread_text",
]

#: Prediction and control horizon of the main table.
HORIZON = 20
#: Torque limit in N m (the paper's controller uses 2.5; 1 binds at each step change).
TORQUE_LIMIT = 1.0
#: Clarabel tolerances, the same as LinearMPC(backend="cvxpy") uses.
CLARABEL_OPTIONS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                    "tol_ktratio": 1e-9}


def make_controller(horizon: int = HORIZON, backend: str = "qp", **overrides) -> LinearMPC:
    """The benchmark's controller: the paper's, with ``p = m = horizon`` and binding limits.

    Parameters
    ----------
    horizon : int
        Prediction horizon, also used as the control horizon.
    backend : {"qp", "cvxpy"}
        The LinearMPC backend.
    **overrides
        Passed on to :func:`deltalib.paper.controller`.

    Returns
    -------
    LinearMPC
    """
    settings = dict(horizon=horizon, control_horizon=horizon, u_min=-TORQUE_LIMIT,
                    u_max=TORQUE_LIMIT, du_max=TORQUE_RATE_LIMIT, backend=backend)
    settings.update(overrides)
    return controller(**settings)


@dataclass
class Recording:
    """One closed-loop run of the fast path on the (discrete) paper model.

    Attributes
    ----------
    y, r, u : ndarray, shape (n, 3)
        Measured angles (deg), references (deg) and inputs (N m) of each step.
    x_hat : ndarray, shape (n, nx)
        The filtered estimate ``x(k|k)`` of each step.
    u_prev : ndarray, shape (n, 3)
        ``u(k-1)`` of each step (deviation from nominal; the nominal is 0 here).
    rvec : ndarray, shape (n, p*3)
        The stacked reference preview of each step.
    f, lo, hi : ndarray
        The condensed QP's linear term and bounds of each step (from the readable
        :func:`qp_data`), the data the floor is given.
    """

    y: NDArray[np.float64]
    r: NDArray[np.float64]
    u: NDArray[np.float64]
    x_hat: NDArray[np.float64]
    u_prev: NDArray[np.float64]
    rvec: NDArray[np.float64]
    f: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]


def qp_data(ctrl: LinearMPC, x_hat: NDArray, u_prev: NDArray,
            rvec: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """The linear term and the bounds of the controller's QP at one step (readably).

    Parameters
    ----------
    ctrl : LinearMPC
    x_hat : ndarray, shape (nx,)
        The filtered estimate ``x(k|k)`` (deviation from nominal).
    u_prev : ndarray, shape (nu,)
        ``u(k-1)`` (deviation from nominal).
    rvec : ndarray, shape (p ny,)
        The stacked reference (deviation from nominal).

    Returns
    -------
    f, lo, hi : ndarray
        DAQP's data: ``f``, and the bounds on ``z`` followed by those of the rows.
    """
    s = np.concatenate([x_hat, u_prev, rvec, [1.0]])
    lo_rows, hi_rows = ctrl.qp.bounds(s)
    return (ctrl.qp.linear_term(s), np.concatenate([ctrl.qp.z_lower, lo_rows]),
            np.concatenate([ctrl.qp.z_upper, hi_rows]))


def first_input(ctrl: LinearMPC, z: NDArray, x_hat: NDArray, u_prev: NDArray) -> NDArray:
    """The input ``u(k)`` (deviation from nominal) that the QP solution ``z`` means.

    ``u(k) = u(k-1) + du(k)`` with ``du(k) = z[:nu]`` (plain condensing) or
    ``z[:nu] - K [x(k|k); u(k-1)]`` (pre-stabilised).
    """
    X0 = np.concatenate([x_hat, u_prev])
    return u_prev + z[: ctrl.nu] - ctrl.qp.prediction.gain @ X0


def record_closed_loop(horizon: int = HORIZON, n_steps: int = 120) -> Recording:
    """Run the fast path in closed loop with the discrete paper model (Figure 6 reference).

    Parameters
    ----------
    horizon : int
        Prediction and control horizon.
    n_steps : int
        Number of steps (0.05 s each; 120 is the 6 s of Figure 6).

    Returns
    -------
    Recording
    """
    ctrl = make_controller(horizon)
    sysd = ct.sample_system(paper_model(), DT, method="zoh")
    A, B, C = (np.asarray(M, dtype=float) for M in (sysd.A, sysd.B, sysd.C))
    sc = SCENARIOS["fig6"]
    x = np.zeros(A.shape[0])
    rows: dict[str, list] = {k: [] for k in Recording.__dataclass_fields__}
    for k in range(n_steps):
        y = C @ x
        r = sc.reference((k % 120) * DT)
        u_prev = ctrl.last_input.copy()
        u = ctrl.step(y, r)
        sol = ctrl.last_solution
        rvec = (sol.reference - ctrl.y_nominal).ravel()
        f, lo, hi = qp_data(ctrl, sol.x_hat, u_prev - ctrl.u_nominal, rvec)
        for name, value in (("y", y), ("r", r), ("u", u), ("x_hat", sol.x_hat),
                            ("u_prev", u_prev), ("rvec", rvec), ("f", f), ("lo", lo),
                            ("hi", hi)):
            rows[name].append(np.array(value, dtype=float))
        x = A @ x + B @ u
    return Recording(**{k: np.array(v) for k, v in rows.items()})


class BareQP:
    """The floor: DAQP on the controller's condensed QP, set up once, then only updated.

    Parameters
    ----------
    ctrl : LinearMPC
        A controller with ``backend="qp"``: its Hessian and constraint matrix are used.
    f, lo, hi : ndarray
        The data of the first QP (for ``setup``).
    """

    def __init__(self, ctrl: LinearMPC, f: NDArray, lo: NDArray, hi: NDArray):
        self.nz = ctrl.nz
        self.nu = ctrl.nu
        self.model = daqp.Model()
        self.model.settings = {"primal_tol": 1e-10}
        flag = self.model.setup(ctrl.hessian, np.array(f), ctrl.qp.A_con, np.array(hi),
                                np.array(lo))
        flag = flag[0] if isinstance(flag, tuple) else flag
        if flag < 0:
            raise RuntimeError(f"BareQP: DAQP setup failed with exit flag {flag}")

    def solve(self, f: NDArray, lo: NDArray, hi: NDArray) -> NDArray:
        """Update the linear term and bounds and solve; return the solution ``z``."""
        self.model.update(f=f, bupper=hi, blower=lo)
        z, _, flag, _ = self.model.solve()
        if flag < 1:
            raise RuntimeError(f"BareQP: DAQP exit flag {flag}")
        return z


def _cvxpy_condensed(ctrl: LinearMPC, x_hat, u_prev, ref):
    """The condensed QP in cvxpy (constants or Parameters), written as in the book."""
    pm = ctrl.prediction
    nu, m = ctrl.nu, ctrl.control_horizon
    du = cp.Variable(m * nu)
    y = pm.Sx @ x_hat + pm.Su @ u_prev + pm.Theta @ du
    u = pm.Iu @ u_prev + pm.T @ du
    cost = (cp.sum_squares(cp.multiply(np.tile(ctrl.output_weight, ctrl.horizon), y - ref))
            + cp.sum_squares(cp.multiply(np.tile(ctrl.rate_weight, m), du)))
    dmax = np.tile(ctrl.du_max, m)
    umin = np.tile(ctrl.u_min - ctrl.u_nominal, m)
    umax = np.tile(ctrl.u_max - ctrl.u_nominal, m)
    cons = [du <= dmax, du >= -dmax, u[: m * nu] <= umax, u[: m * nu] >= umin]
    return cp.Problem(cp.Minimize(cost), cons), du


def cvxpy_rebuilt_step(ctrl: LinearMPC, x_hat: NDArray, u_prev: NDArray,
                       rvec: NDArray) -> NDArray:
    """Build the QP with cvxpy from scratch (numbers as constants) and solve it.

    Returns the first input ``u(k) = u(k-1) + du(k)``.
    """
    prob, du = _cvxpy_condensed(ctrl, x_hat, u_prev, rvec)
    prob.solve(solver=cp.CLARABEL, **CLARABEL_OPTIONS)
    return u_prev + du.value[: ctrl.nu]


class CvxpyParameterProblem:
    """The same QP built once with cvxpy Parameters (DPP): each step sets their values.

    Parameters
    ----------
    ctrl : LinearMPC
        The controller whose prediction, weights and limits are used.
    """

    def __init__(self, ctrl: LinearMPC):
        self.nu = ctrl.nu
        self.x_hat = cp.Parameter(ctrl.nx)
        self.u_prev = cp.Parameter(ctrl.nu)
        self.ref = cp.Parameter(ctrl.horizon * ctrl.ny)
        self.problem, self.du = _cvxpy_condensed(ctrl, self.x_hat, self.u_prev, self.ref)
        assert self.problem.is_dpp()

    def step(self, x_hat: NDArray, u_prev: NDArray, rvec: NDArray) -> NDArray:
        """Set the Parameters, solve, return the first input."""
        self.x_hat.value, self.u_prev.value, self.ref.value = x_hat, u_prev, rvec
        self.problem.solve(solver=cp.CLARABEL, **CLARABEL_OPTIONS)
        return u_prev + self.du.value[: self.nu]


def sparse_cvxpy_problem(ctrl: LinearMPC,
                         horizon: int | None = None) -> CvxpyParameterProblem:
    """The same QP in the sparse form: the predicted states are variables too.

    ``x(i+1) = A x(i) + B u(i)`` become equality constraints instead of being condensed
    into ``Theta``: more variables, but each row involves one stage only, so the matrices
    grow linearly with the horizon (the condensed ones quadratically).

    Parameters
    ----------
    ctrl : LinearMPC
        The model, weights and limits.
    horizon : int, optional
        Prediction and control horizon (default the controller's): the sparse problem
        can be longer than a condensed controller can be built for.

    Returns
    -------
    CvxpyParameterProblem
        With ``problem`` replaced by the sparse one (same ``step``).
    """
    obj = CvxpyParameterProblem.__new__(CvxpyParameterProblem)
    if horizon is None:
        p, m = ctrl.horizon, ctrl.control_horizon
    else:
        p = m = int(horizon)
    nx, nu = ctrl.nx, ctrl.nu
    obj.nu = nu
    obj.x_hat, obj.u_prev = cp.Parameter(nx), cp.Parameter(nu)
    obj.ref = cp.Parameter(p * ctrl.ny)
    X = cp.Variable((p + 1, nx))
    U = cp.Variable((p, nu))
    obj.du = cp.Variable(m * nu)
    dU = cp.reshape(obj.du, (m, nu), order="C")
    cons = [X[0] == obj.x_hat]
    cost = 0
    wy, wdu = ctrl.output_weight, ctrl.rate_weight
    for i in range(p):
        prev = obj.u_prev if i == 0 else U[i - 1]
        move = dU[i] if i < m else 0
        cons += [U[i] == prev + move, X[i + 1] == ctrl.A @ X[i] + ctrl.B @ U[i]]
        e = ctrl.C @ X[i + 1] - obj.ref[i * ctrl.ny:(i + 1) * ctrl.ny]
        cost += cp.sum_squares(cp.multiply(wy, e))
        if i < m:
            cost += cp.sum_squares(cp.multiply(wdu, dU[i]))
            cons += [U[i] <= ctrl.u_max - ctrl.u_nominal, U[i] >= ctrl.u_min - ctrl.u_nominal,
                     dU[i] <= ctrl.du_max, dU[i] >= -ctrl.du_max]
    obj.problem = cp.Problem(cp.Minimize(cost), cons)
    assert obj.problem.is_dpp()
    return obj


def python_control_step(ctrl: LinearMPC, x_hat: NDArray, u_prev: NDArray,
                        r: NDArray, *, return_result: bool = False):
    """The same QP solved by python-control's ``OptimalControlProblem`` (shooting, SLSQP).

    The state is ``xi = [x; u(k-1)]`` and the input the move ``du``, so that the torque
    limit is a state constraint and the rate limit an input constraint. The stage cost
    at ``xi(i), du(i)``, ``i = 0..p-1`` plus a terminal cost on ``xi(p)`` counts the
    output errors at ``1..p`` (and a constant at 0) and every move: the MPC cost, for a
    constant reference ``r``. Returns the first input (and, with ``return_result``, the
    ``OptimalControlResult``, whose ``success`` says whether SLSQP converged).
    """
    A, B, C = ctrl.A, ctrl.B, ctrl.C
    nx, nu, ny, p = ctrl.nx, ctrl.nu, ctrl.ny, ctrl.horizon
    Axi = np.block([[A, B], [np.zeros((nu, nx)), np.eye(nu)]])
    Bxi = np.vstack([B, np.eye(nu)])
    Cxi = np.hstack([C, np.zeros((ny, nu))])
    sys_xi = ct.ss(Axi, Bxi, np.eye(nx + nu), 0, ctrl.dt)
    wy, wdu = ctrl.output_weight, ctrl.rate_weight

    def stage(x, u):
        e = wy * (Cxi @ x - r)
        d = wdu * u
        return e @ e + d @ d

    def terminal(x, u):
        e = wy * (Cxi @ x - r)
        return e @ e

    # constraints act on [xi, du] at each time point
    sel_u = np.hstack([np.zeros((nu, nx)), np.eye(nu), np.zeros((nu, nu))])
    sel_du = np.hstack([np.zeros((nu, nx + nu)), np.eye(nu)])
    cons = [LinearConstraint(sel_u, ctrl.u_min - ctrl.u_nominal, ctrl.u_max - ctrl.u_nominal),
            LinearConstraint(sel_du, -ctrl.du_max, ctrl.du_max)]
    ocp = opt.OptimalControlProblem(sys_xi, np.arange(p + 1) * ctrl.dt, stage,
                                    trajectory_constraints=cons, terminal_cost=terminal)
    res = ocp.compute_trajectory(np.r_[x_hat, u_prev], print_summary=False)
    u0 = u_prev + np.asarray(res.inputs)[:, 0]
    return (u0, res) if return_result else u0


@dataclass
class Timing:
    """Wall times of one method (in s) and the first inputs it gave."""

    name: str
    times: NDArray[np.float64]
    u0: NDArray[np.float64]
    steps: NDArray[np.int64]

    @property
    def median(self) -> float:
        return float(np.median(self.times))

    @property
    def p95(self) -> float:
        return float(np.percentile(self.times, 95))


def time_calls(fn: Callable, args: Sequence[tuple], repeats: int = 1,
               setup: Callable[[], None] | None = None) -> tuple[NDArray, list]:
    """Time ``fn(*a)`` for each ``a`` in ``args``, the whole sequence ``repeats`` times.

    ``setup()`` runs (untimed) before each repetition (e.g. ``ctrl.reset``). The garbage
    collector is paused while timing, as :mod:`timeit` does.

    Returns
    -------
    times : ndarray
        One wall time in s per call (``repeats * len(args)`` of them).
    results : list
        The return values of the last repetition.
    """
    times: list[float] = []
    results: list = []
    enabled = gc.isenabled()
    gc.disable()
    clock = time.perf_counter
    try:
        for _ in range(max(int(repeats), 1)):
            if setup is not None:
                setup()
            results = []
            for a in args:
                t0 = clock()
                out = fn(*a)
                times.append(clock() - t0)
                results.append(out)
    finally:
        if enabled:
            gc.enable()
    return np.array(times), results


def _fast_and_floor(rec: Recording, horizon: int, repeats: int) -> tuple[Timing, Timing]:
    """Time the fast path and the floor on the recorded sequence, repetitions interleaved
    (fast, floor, fast, floor, ...) so that both see the same machine load."""
    ctrl = make_controller(horizon)
    n = len(rec.y)
    holder: dict[str, BareQP] = {}

    def new_floor():
        holder["qp"] = BareQP(ctrl, rec.f[0], rec.lo[0], rec.hi[0])

    def floor_step(f, lo, hi):
        return holder["qp"].solve(f, lo, hi)

    fast_args = list(zip(rec.y, rec.r, strict=True))
    floor_args = list(zip(rec.f, rec.lo, rec.hi, strict=True))
    t_fast, t_floor = [], []
    for _ in range(max(int(repeats), 1)):
        t, u_fast = time_calls(ctrl.step, fast_args, 1, setup=ctrl.reset)
        t_fast.append(t)
        t, dus = time_calls(floor_step, floor_args, 1, setup=new_floor)
        t_floor.append(t)
    u_floor = np.array([first_input(ctrl, z, xh, up)
                        for z, xh, up in zip(dus, rec.x_hat, rec.u_prev, strict=True)])
    steps = np.arange(n)
    return (Timing("LinearMPC qp (fast path)", np.concatenate(t_fast), np.array(u_fast), steps),
            Timing("floor: bare DAQP update + solve", np.concatenate(t_floor), u_floor, steps))


def benchmark_table(horizon: int = HORIZON, *, n_steps: int = 120, repeats: int = 100,
                    cvxpy_repeats: int = 3, rebuilt_steps: int = 10,
                    python_control_steps: int = 2,
                    python_control_horizon: int | None = None) -> dict:
    """Measure every method on the same closed-loop sequence of ``n_steps`` steps.

    Parameters
    ----------
    horizon : int
        Prediction and control horizon.
    n_steps : int
        Steps of the recorded closed loop (all methods get the same measurements).
    repeats : int
        Repetitions of the whole sequence for the fast path and the floor.
    cvxpy_repeats : int
        Repetitions for the cvxpy paths.
    rebuilt_steps : int
        How many steps the rebuilt-every-step cvxpy problem is timed on.
    python_control_steps : int
        How many steps python-control solves (0 to skip it; each takes seconds).
    python_control_horizon : int, optional
        Horizon for python-control (and a fast path at that horizon, for its ratio);
        default ``horizon``.

    Returns
    -------
    dict
        ``"timings"`` (list of :class:`Timing`), ``"floor"`` (its median, s),
        ``"max_u0_difference"`` (N m, largest first-input difference of every method to
        the fast path), ``"python_control"`` (a dict or None), ``"horizon"``.
    """
    rec = record_closed_loop(horizon, n_steps)
    fast, floor = _fast_and_floor(rec, horizon, repeats)
    timings = [fast, floor]

    ccv = make_controller(horizon, backend="cvxpy")
    par = CvxpyParameterProblem(make_controller(horizon))
    args = list(zip(rec.x_hat, rec.u_prev, rec.rvec, strict=True))
    par.step(*args[0])  # the first solve compiles the problem
    ccv.step(rec.y[0], rec.r[0])
    # alternate call by call (each keeps its own state): both see the same machine load
    t_c, t_p, u_c, u_p = [], [], [], []
    clock = time.perf_counter
    for _ in range(max(int(cvxpy_repeats), 1)):
        ccv.reset()
        u_c, u_p = [], []
        for k in range(n_steps):
            t0 = clock()
            u_c.append(ccv.step(rec.y[k], rec.r[k]))
            t1 = clock()
            u_p.append(par.step(*args[k]))
            t2 = clock()
            t_c.append(t1 - t0)
            t_p.append(t2 - t1)
    timings.append(Timing("LinearMPC cvxpy (Parameters, Clarabel)", np.array(t_c),
                          np.array(u_c), np.arange(n_steps)))
    timings.append(Timing("cvxpy built once with Parameters", np.array(t_p),
                          np.array(u_p), np.arange(n_steps)))
    idx = np.linspace(0, n_steps - 1, max(rebuilt_steps, 1)).round().astype(int)
    ctrl = make_controller(horizon)
    t, u = time_calls(lambda k: cvxpy_rebuilt_step(ctrl, *args[k]), [(k,) for k in idx])
    timings.append(Timing("cvxpy rebuilt every step", t, np.array(u), idx))

    pc = None
    if python_control_steps > 0:
        hp = python_control_horizon or horizon
        rec_p = rec if hp == horizon else record_closed_loop(hp, n_steps)
        fast_p = fast if hp == horizon else _fast_and_floor(rec_p, hp, repeats)[0]
        # the steps right after reference changes (limits active), constant preview
        idx_p = np.array([0, 30, 60, 90][:python_control_steps])
        idx_p = idx_p[idx_p < n_steps]
        ctrl_p = make_controller(hp)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # SLSQP's remarks are not our business here
            t, out = time_calls(lambda k: python_control_step(
                ctrl_p, rec_p.x_hat[k], rec_p.u_prev[k], rec_p.r[k], return_result=True),
                [(k,) for k in idx_p])
        u = np.array([o[0] for o in out])
        pc = {"timing": Timing(f"python-control OptimalControlProblem (p={hp})", t, u, idx_p),
              "horizon": hp, "fast_median": fast_p.median,
              "success": [bool(o[1].success) for o in out],
              "messages": [str(o[1].message) for o in out],
              "u0_differences": [float(d) for d in np.abs(u - fast_p.u0[idx_p]).max(axis=1)],
              "u0_difference": float(np.abs(u - fast_p.u0[idx_p]).max())}
    diffs = {tm.name: float(np.abs(tm.u0 - fast.u0[tm.steps]).max()) for tm in timings[1:]}
    return {"timings": timings, "floor": floor.median, "max_u0_difference": diffs,
            "python_control": pc, "horizon": horizon, "n_steps": n_steps}


def format_table(result: dict) -> str:
    """The table of :func:`benchmark_table` as text (times in microseconds)."""
    floor = result["floor"]
    lines = [f"one MPC step, paper model, p = m = {result['horizon']}, "
             f"|u| <= {TORQUE_LIMIT} N m, |du| <= {TORQUE_RATE_LIMIT} N m",
             f"{'method':44s} {'median us':>11s} {'p95 us':>11s} {'x floor':>9s} "
             f"{'calls':>6s} {'max |du0| N m':>14s}"]
    rows = list(result["timings"])
    pc = result.get("python_control")
    if pc:
        rows.append(pc["timing"])
    for tm in rows:
        diff = result["max_u0_difference"].get(tm.name, 0.0)
        if pc and tm is pc["timing"]:
            diff = pc["u0_difference"]
        lines.append(f"{tm.name:44s} {tm.median * 1e6:11.1f} {tm.p95 * 1e6:11.1f} "
                     f"{tm.median / floor:9.2f} {tm.times.size:6d} {diff:14.2e}")
    fast = result["timings"][0].median
    cvx, par = result["timings"][2].median, result["timings"][3].median
    lines.append(f"fast path / floor = {fast / floor:.2f}   cvxpy path / Parameters problem ="
                 f" {cvx / par:.2f}")
    if pc:
        lines.append(f"python-control / fast path (p={pc['horizon']}) = "
                     f"{pc['timing'].median / pc['fast_median']:.0f}; its steps: "
                     + "; ".join(f"step {k}: |du0| {d:.1e} N m, SLSQP {m!r}" for k, d, m in
                                 zip(pc['timing'].steps, pc['u0_differences'],
                                     pc['messages'], strict=True)))
    return "\n".join(lines)


class ReadableMPC:
    """The controller's step as first written, from its public parts: the estimator's
    update, the QP data built readably (:func:`qp_data`: concatenations, one product per
    term), DAQP, and the whole plan evaluated on every step. For comparison with the
    fast path.

    Parameters
    ----------
    ctrl : LinearMPC
        The controller whose estimator and QP are used (no limits on the outputs'
        nominal point: ``u_nominal = y_nominal = 0``, as in the benchmark).
    """

    def __init__(self, ctrl: LinearMPC):
        self.ctrl = ctrl
        self.solver = DAQPBackend(ctrl.qp)
        self.last_solution: MPCSolution | None = None
        self.reset()

    def reset(self) -> None:
        """Start from rest (zero state and input)."""
        self.x_pred = np.zeros(self.ctrl.nx)
        self.u_prev = np.zeros(self.ctrl.nu)
        self.solver.reset()

    def step(self, y, r):
        """One step: estimate, QP data, solve, plan, time update."""
        c = self.ctrl
        R = c.reference_preview(r)
        rvec = (R - c.y_nominal).ravel()
        x_hat = c.estimator.update(self.x_pred, np.asarray(y, dtype=float) - c.y_nominal)
        f, lo, hi = qp_data(c, x_hat, self.u_prev, rvec)
        z, status = self.solver.solve_bounds(f, lo, hi)
        plan = c.qp.plan(z, np.concatenate([x_hat, self.u_prev]), rvec)
        p, m, nu, ny = c.horizon, c.control_horizon, c.nu, c.ny
        self.last_solution = MPCSolution(
            du=plan.du.reshape(m, nu), u=plan.u.reshape(p, nu) + c.u_nominal,
            y=plan.y.reshape(p, ny) + c.y_nominal, reference=R, x_hat=x_hat,
            slack=plan.slack, cost=plan.cost, solver="DAQP", status=status)
        u = plan.u[:nu].copy()
        self.x_pred = c.estimator.predict(x_hat, u)
        self.u_prev = u
        return u + c.u_nominal



def step_stages(horizon: int = HORIZON, n_steps: int = 120, repeats: int = 50) -> dict:
    """Median time of each stage of one fast-path step (the body of ``LinearMPC.step``).

    The stages are timed by running the same operations as
    :meth:`deltalib.mpc.fastpath.FastPath.step`, one by one with a clock between them
    (a few tenths of a microsecond of clock overhead each). The readable step
    (:class:`ReadableMPC`) is timed too.

    Returns
    -------
    dict
        Stage name -> median time in s, plus ``"readable step"``, ``"fast step"``.
    """
    rec = record_closed_loop(horizon, n_steps)
    ctrl = make_controller(horizon)
    whole = make_controller(horizon)
    readable = ReadableMPC(make_controller(horizon))
    args = list(zip(rec.y, rec.r, strict=True))
    t_fast: list = []
    t_read: list = []
    u_fast: list = []
    u_read: list = []
    names = ["checks, y and r into the buffers", "estimate, f and bounds: two products",
             "DAQP update (f, bounds)", "DAQP solve", "input, x(k+1|k), bookkeeping"]
    per: dict[str, list[float]] = {k: [] for k in names}
    clock = time.perf_counter
    enabled = gc.isenabled()
    gc.disable()
    try:
        for rep in range(repeats):  # stages, whole fast steps, readable steps in turn
            t, u_fast = time_calls(whole.step, args, 1, setup=whole.reset)
            t_fast.append(t)
            if rep % 5 == 0:
                t, u_read = time_calls(readable.step, args, 1, setup=readable.reset)
                t_read.append(t)
            ctrl.reset()
            ctrl.step(rec.y[0], rec.r[0])  # DAQP set up
            for k in range(1, n_steps):
                y, r = rec.y[k], rec.r[k]
                t0 = clock()
                fast = ctrl.fast_path
                buf = fast.buf
                if type(y) is np.ndarray and y.dtype is _F64 and y.shape == (ctrl.ny,):
                    buf.w_y[:] = y
                if type(r) is np.ndarray and r.dtype is _F64 and r.shape == (ctrl.ny,):
                    buf.w_r[:] = r
                    buf.held = True
                _ = math.isfinite(buf.w_yr.dot(buf.w_yr))
                t1 = clock()
                fast.prepare()
                t2 = clock()
                fast.solver.model.update(f=buf.f, bupper=buf.hi, blower=buf.lo)
                t3 = clock()
                z, _, flag, _ = fast.solver.model.solve()
                t4 = clock()
                u = fast.finish(z)
                _ = u + ctrl.u_nominal
                t5 = clock()
                for name, a, b in zip(names, (t0, t1, t2, t3, t4), (t1, t2, t3, t4, t5),
                                      strict=True):
                    per[name].append(b - a)
    finally:
        if enabled:
            gc.enable()
    out = {k: float(np.median(v)) for k, v in per.items()}
    out["readable step"] = float(np.median(np.concatenate(t_read)))
    out["fast step"] = float(np.median(np.concatenate(t_fast)))
    out["readable vs fast max |du0|"] = float(np.abs(np.array(u_read) - np.array(u_fast)).max())
    return out


def warm_vs_cold(horizon: int = HORIZON, n_steps: int = 120, repeats: int = 5) -> dict:
    """DAQP warm started (set up once, then ``update``) against cold (set up every step).

    A cold start factors the Hessian again and starts from an empty active set; a warm
    start keeps the factor and starts from the last step's active set.

    Returns
    -------
    dict
        ``"warm"``, ``"cold"``: median time per step in s; ``"warm_iterations"``,
        ``"cold_iterations"``: mean DAQP iterations per step.
    """
    rec = record_closed_loop(horizon, n_steps)
    ctrl = make_controller(horizon)
    qp = BareQP(ctrl, rec.f[0], rec.lo[0], rec.hi[0])
    args = list(zip(rec.f, rec.lo, rec.hi, strict=True))

    def warm(f, lo, hi):
        qp.model.update(f=f, bupper=hi, blower=lo)
        return qp.model.solve()[3]["iterations"]

    def cold(f, lo, hi):
        model = daqp.Model()
        model.settings = {"primal_tol": 1e-10}
        model.setup(ctrl.hessian, np.array(f), ctrl.qp.A_con, np.array(hi), np.array(lo))
        return model.solve()[3]["iterations"]

    t_w, it_w = time_calls(warm, args, repeats)
    t_c, it_c = time_calls(cold, args, repeats)
    return {"warm": float(np.median(t_w)), "cold": float(np.median(t_c)),
            "warm_iterations": float(np.mean(it_w)), "cold_iterations": float(np.mean(it_c))}


def condensed_flops(horizon: int, control_horizon: int | None = None, nx: int = 9,
                    nu: int = 3, ny: int = 3) -> dict:
    """Floating-point operations of one condensed step, counted from the matrix sizes.

    A matrix-vector product of an (a, b) matrix costs ``2 a b`` flops. Per step: the
    linear term ``f = Fx x + Fu u + Fr Y_r`` (``Y_r`` the stacked reference;
    ``2 m nu (nx + nu + p ny)``), and one Cholesky-based solve with the (m nu)-square
    Hessian (``2 (m nu)^2``, the factor is reused); each change of DAQP's active set
    adds about ``(m nu)^2`` more.
    The default sizes are the paper's model with input disturbances (nx = 9).

    Returns
    -------
    dict
        ``"linear_term"``, ``"solve"``, ``"n"`` (number of moves).
    """
    p = int(horizon)
    m = p if control_horizon is None else int(control_horizon)
    n = m * nu
    return {"linear_term": 2 * n * (nx + nu + p * ny), "solve": 2 * n * n, "n": n}


def horizon_scaling(horizons: Sequence[int] = (5, 10, 20, 30, 40, 60, 100), *,
                    n_steps: int = 60, repeats: int = 20, cvxpy_repeats: int = 1,
                    sparse: bool = True, cvxpy_max_horizon: int | None = None) -> dict:
    """Median step time against the horizon (``m = p``) for the fast path, the floor, the
    cvxpy path and (optionally) the sparse cvxpy problem.

    The controllers condense in pre-stabilised coordinates (``m = p``), whose Hessian
    stays well conditioned at every horizon; ``"plain Hessian condition number"`` is that
    of the textbook condensing in the moves, which grows with the unstable mode over the
    horizon (NaN where that Hessian is numerically singular). An entry that still fails
    is NaN, and ``"condensed failure"`` says why. The sparse problem, whose matrices hold
    ``A`` and not its powers, is timed at every horizon. The condensed cvxpy path (dense
    matrices of size ``p n_u``) takes seconds per step at ``p = 200``: beyond
    ``cvxpy_max_horizon`` it is not timed (NaN), and neither is its agreement checked
    (the tests check it up to ``p = 200``).

    Returns
    -------
    dict
        ``"horizons"`` and, per method, a list of medians in s; ``"max |du0| qp vs cvxpy"``,
        ``"Hessian condition number"`` and ``"plain Hessian condition number"`` per
        horizon.
    """
    res: dict[str, list] = {"horizons": list(horizons), "fast path (qp)": [],
                            "floor (bare DAQP)": [], "LinearMPC cvxpy (condensed)": [],
                            "max |du0| qp vs cvxpy": [], "Hessian condition number": [],
                            "plain Hessian condition number": [], "condensed failure": []}
    if sparse:
        res["cvxpy sparse (states as variables)"] = []
    base = None
    for p in horizons:
        try:
            rec = record_closed_loop(p, n_steps)
            fast, floor = _fast_and_floor(rec, p, repeats)
            eig = np.linalg.eigvalsh(make_controller(p).hessian)
            t_cvx, du0 = math.nan, math.nan
            if cvxpy_max_horizon is None or p <= cvxpy_max_horizon:
                ccv = make_controller(p, backend="cvxpy")
                t, u = time_calls(ccv.step, list(zip(rec.y, rec.r, strict=True)),
                                  cvxpy_repeats, setup=ccv.reset)
                t_cvx, du0 = float(np.median(t)), float(np.abs(np.array(u) - rec.u).max())
            values = (fast.median, floor.median, t_cvx, du0, float(eig[-1] / eig[0]), "")
        except (ValueError, RuntimeError) as exc:  # singular Hessian, DAQP iteration limit
            rec = None
            values = (math.nan,) * 5 + (str(exc).split(";")[0],)
        for key, v in zip(("fast path (qp)", "floor (bare DAQP)",
                           "LinearMPC cvxpy (condensed)", "max |du0| qp vs cvxpy",
                           "Hessian condition number", "condensed failure"), values,
                          strict=True):
            res[key].append(v)
        res["plain Hessian condition number"].append(_plain_condition(p))
        if sparse:
            if base is None:
                base = (make_controller(min(p, HORIZON)), record_closed_loop(HORIZON, n_steps))
            sp = sparse_cvxpy_problem(base[0], horizon=p)
            if rec is not None:
                args = list(zip(rec.x_hat, rec.u_prev, rec.rvec, strict=True))
            else:
                r0 = base[1]
                args = [(r0.x_hat[k], r0.u_prev[k], np.tile(r0.r[k], p)) for k in range(n_steps)]
            sp.step(*args[0])
            t, _ = time_calls(sp.step, args, cvxpy_repeats)
            res["cvxpy sparse (states as variables)"].append(float(np.median(t)))
    return res


def _plain_condition(p: int) -> float:
    """Condition number of the plain (textbook) condensed Hessian at horizon ``p = m``."""
    try:
        eig = np.linalg.eigvalsh(make_controller(p, condensing="plain").hessian)
    except ValueError:  # numerically singular
        return math.nan
    return float(eig[-1] / eig[0])


#: The methods that :func:`horizon_scaling` times (their keys in its result).
TIMED_METHODS = ("fast path (qp)", "floor (bare DAQP)", "LinearMPC cvxpy (condensed)",
          "cvxpy sparse (states as variables)")


def plot_scaling(res: dict, path: str | Path | None = None, ax=None):
    """Time per step against horizon, log scale. Saves a PNG if ``path`` is given."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(6.5, 5.0))
    else:
        fig = ax.figure
    h = np.array(res["horizons"])
    for (name, values), marker in zip(((k, v) for k, v in res.items() if k in TIMED_METHODS),
                                      "osD^v", strict=False):
        ax.loglog(h, np.array(values) * 1e6, marker=marker, label=name)
    ax.axhline(1000.0, color="k", linestyle=":", linewidth=1, label="1 ms (1 kHz budget)")
    ax.set_xlabel("horizon p = m [samples]")
    ax.set_ylabel("time per step [µs]")
    from matplotlib.ticker import NullFormatter

    ax.set_xticks(h, [str(v) for v in h])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


class _TableReference:
    """r(t) from a table sampled every dt (cheap enough for a 1 kHz preview)."""

    def __init__(self, table: NDArray, dt: float):
        self.table, self.dt, self.n = table, dt, len(table)

    def __call__(self, t: float) -> NDArray:
        return self.table[min(int(round(t / self.dt)), self.n - 1)]


class _Timed:
    """A controller wrapper that adds up the time spent in ``step``."""

    def __init__(self, ctrl):
        self.ctrl, self.dt, self.horizon = ctrl, ctrl.dt, ctrl.horizon
        self.nu, self.ny = ctrl.nu, ctrl.ny
        self.u_min, self.u_max, self.du_max = ctrl.u_min, ctrl.u_max, ctrl.du_max
        self.seconds = 0.0
        self.times: list[float] = []

    def step(self, y, r):
        t0 = time.perf_counter()
        u = self.ctrl.step(y, r)
        dt = time.perf_counter() - t0
        self.seconds += dt
        self.times.append(dt)
        return u

    def reset(self):
        self.ctrl.reset()


def _loop_controller(rb, kind, dt, horizon, theta0):
    """The controller of :func:`nonlinear_loop`, its inner LinearMPC and a description."""
    if kind is not None:
        inner = robot_controller(rb, kind=kind, dt=dt, horizon=horizon, theta0=theta0)
        return inner, inner.mpc, f"robot_mpc.robot_controller(kind={kind!r}, horizon={horizon})"
    op = operating_point(rb, theta=theta0)
    mpc = LinearMPC(linearize(rb, op), dt, horizon=horizon, control_horizon=horizon,
                    output_weight=np.degrees(1.0), rate_weight=0.1, u_min=-rb.torque_limit,
                    u_max=rb.torque_limit, u_nominal=op.tau, y_nominal=op.theta,
                    disturbance_model="input", measurement_variance=1e-4)
    return mpc, mpc, f"LinearMPC on the linearisation at 30 deg (horizon {horizon})"


def _timed_plant(rb, spent: list):
    """The robot as a plant whose integration time is added to ``spent`` = [s, calls]."""
    plant = nonlinear_plant(rb)
    dynamics = plant.dynamics

    def timed_dynamics(t, x, u, params=None):  # count the plant's share of the wall time
        t0 = time.perf_counter()
        dx = dynamics(t, x, u)
        spent[0] += time.perf_counter() - t0
        spent[1] += 1
        return dx

    fixed_step = getattr(plant, "fixed_step", None)
    if fixed_step is not None:  # simulate integrates with the plant's own float RK
        stages = {"rk4": 4, "rk2": 2}

        def timed_fixed_step(method, t, x, u, h, n):
            t0 = time.perf_counter()
            x_next = fixed_step(method, t, x, u, h, n)
            spent[0] += time.perf_counter() - t0
            spent[1] += stages.get(method, 0) * n
            return x_next

        plant.fixed_step = timed_fixed_step  # the dynamics stay the plant's own
    else:
        plant.dynamics = timed_dynamics  # an instance attribute: simulate calls this one
    return plant


def nonlinear_loop(duration: float = 0.5, *, integrator: str = "rk4", dt: float = 0.001,
                   horizon: int = 20, robot: str = "book_default",
                   kind: str | None = "gravity") -> dict:
    """The nonlinear robot tracking a pick-and-place path at 1 kHz with the fast path.

    The controller is :func:`deltalib.robot_mpc.robot_controller` of the given ``kind``
    (``"gravity"``: gravity compensation ``Gamma(y)`` outside a LinearMPC, as in the
    end-effector chapter). With ``kind=None`` (or without ``deltalib.robot_mpc``) it is a
    plain LinearMPC on the robot linearised at the path's start, with the holding torque
    there as ``u_nominal`` and input-disturbance integrators absorbing the rest of
    gravity. The reference preview comes from a precomputed joint-angle table; the plant
    is integrated by :func:`deltalib.simulation.simulate` (``integrator`` per sample).

    Returns
    -------
    dict
        ``"real_time_factor"`` (simulated s per wall s); ``"controller_step"`` (median
        controller step, s) and ``"controller_factor"`` (``dt`` over it);
        ``"controller_total_factor"`` (simulated s per s spent in the controller, all
        steps, the first included); ``"mpc_step"`` and ``"mpc_factor"`` (the same for the
        LinearMPC inside alone); ``"plant_factor"``, ``"plant_call"``, ``"plant_calls"``
        (the plant's dynamics evaluations); ``"wall"``, ``"result"`` (the
        SimulationResult), ``"max_error_deg"`` (tracking error after the first 0.05 s),
        ``"controller"`` (a description).
    """
    rb = DeltaRobot.preset(robot)
    theta0 = np.radians([30.0, 30.0, 30.0])
    start = fk(rb, theta0)
    path = pick_and_place(start, up=0.02, across=0.08, down=0.02, move_time=0.25)
    n = int(round(duration / dt)) + horizon + 2
    table = np.asarray(joint_reference(rb, path, np.arange(n) * dt), dtype=float)
    inner, mpc, described = _loop_controller(rb, kind, dt, horizon, theta0)
    mpc_times: list[float] = []
    if mpc is not None and mpc is not inner:
        mpc_step = mpc.step

        def timed_mpc_step(y, r):  # the LinearMPC's own share of the controller's time
            t0 = time.perf_counter()
            u = mpc_step(y, r)
            mpc_times.append(time.perf_counter() - t0)
            return u

        mpc.step = timed_mpc_step  # an instance attribute: the controller calls this one
    ctrl = _Timed(inner)
    spent = [0.0, 0]
    plant = _timed_plant(rb, spent)

    t0 = time.perf_counter()
    res = simulate(plant, ctrl, _TableReference(table, dt), duration,
                   x0=np.r_[theta0, np.zeros(3)], integrator=integrator)
    wall = time.perf_counter() - t0
    late = res.t >= 0.05
    err = float(np.degrees(np.abs(res.y[late] - res.r[late])).max()) if late.any() else 0.0
    step_median = float(np.median(ctrl.times))
    mpc_median = float(np.median(mpc_times)) if mpc_times else step_median
    return {"real_time_factor": duration / wall, "controller_factor": dt / step_median,
            "controller_total_factor": duration / ctrl.seconds,
            "controller_step": step_median, "mpc_step": mpc_median,
            "mpc_factor": dt / mpc_median,
            "plant_factor": duration / spent[0], "plant_calls": spent[1],
            "plant_call": spent[0] / max(spent[1], 1),
            "wall": wall, "result": res, "max_error_deg": err, "integrator": integrator,
            "controller": described}


# ------------------------------------------------------------------ one pose or many
# The one-pose dynamics (``deltalib.dynamics``, "One pose or many") against its bare float
# kernels and the batched code: what ``benchmarks/dynamics.py`` prints.
@contextlib.contextmanager
def batched_only() -> Iterator[None]:
    """Send every single pose to the batched NumPy code, as before the one-pose path."""
    saved = (_kin._one_pose, _dyn._one_pose, _dyn._kinematics_one)
    _kin._one_pose = _dyn._one_pose = lambda x: None
    _dyn._kinematics_one = lambda *args: None
    try:
        yield
    finally:
        _kin._one_pose, _dyn._one_pose, _dyn._kinematics_one = saved


def per_call(func: Callable[[], object], number: int) -> float:
    """Seconds per call of ``func`` over ``number`` calls (garbage collector off)."""
    gc_was = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for _ in range(number):
            func()
        return (time.perf_counter() - t0) / number
    finally:
        if gc_was:
            gc.enable()


def spread_text(values: Sequence[float], fmt: str, quartiles: bool = False) -> str:
    """``median [min-max]``, or ``median [lower-upper quartile]`` with ``quartiles``.

    Parameters
    ----------
    values : sequence of float
    fmt : str
        A format spec, e.g. ``".2f"``.
    quartiles : bool, default False

    Returns
    -------
    str
    """
    lo, hi = min(values), max(values)
    if quartiles and len(values) >= 4:
        lo, _, hi = statistics.quantiles(values, n=4)
    return f"{format(statistics.median(values), fmt)} [{format(lo, fmt)}-{format(hi, fmt)}]"


def _cases(robot: DeltaRobot, theta, thd, tau, thdd) -> dict[str, tuple[Callable, ...]]:
    """name -> (public, bare floats, old batched) callables for one pose."""
    t, w, u, a = (tuple(float(v) for v in x) for x in (theta, thd, tau, thdd))
    b = (theta[None], thd[None], tau[None], thdd[None])
    k = _kin._lean_constants(robot)
    ia, mp, _, _ = _dyn._dynamics_constants(robot)
    one = _kin._kinematics_one
    cos, sin = math.cos, math.sin
    return {
        "forward_dynamics": (lambda: _dyn.forward_dynamics(robot, theta, thd, tau),
                             lambda: _dyn._forward_one(robot, one(robot, *t), *w, *u),
                             lambda: _dyn.forward_dynamics(robot, *b[:3])),
        "inverse_dynamics": (lambda: _dyn.inverse_dynamics(robot, theta, thd, thdd),
                             lambda: _dyn._inverse_one(robot, one(robot, *t), *w, *a),
                             lambda: _dyn.inverse_dynamics(robot, b[0], b[1], b[3])),
        "mass_matrix": (lambda: _dyn.mass_matrix(robot, theta),
                        lambda: _dyn._mass_one(ia, mp, one(robot, *t)[7]),
                        lambda: _dyn.mass_matrix(robot, b[0])),
        "gravity_torque": (lambda: _dyn.gravity_torque(robot, theta),
                           lambda: _dyn._gravity_one(robot, one(robot, *t)),
                           lambda: _dyn.gravity_torque(robot, b[0])),
        "coriolis": (lambda: _dyn.coriolis(robot, theta, thd),
                     lambda: _dyn._coriolis_one(robot, one(robot, *t), *w),
                     lambda: _dyn.coriolis(robot, b[0], b[1])),
        "fk": (lambda: _kin.fk(robot, theta),
               lambda: _kin._fk_one(k, cos(t[0]), cos(t[1]), cos(t[2]), sin(t[0]), sin(t[1]),
                                   sin(t[2])),
               lambda: _kin.fk(robot, b[0])),
        "jacobian": (lambda: _kin.jacobian(robot, theta),
                     lambda: one(robot, *t)[7],
                     lambda: _kin.jacobian(robot, b[0])),
    }


def one_pose_table(repeats: int = 201, number: int = 30, robot: DeltaRobot | None = None,
                   batch: int = 1000) -> dict[str, dict[str, list[float]]]:
    """Per-call times of the three paths, ``repeats`` alternated repetitions each.

    Each repetition is short (``number`` calls, a fraction of a millisecond; a tenth
    of that for the old path), so that on a shared machine most repetitions run
    uninterrupted and the median is the undisturbed cost.

    Returns ``{name: {"public": [...], "bare": [...], "old": [...], "batch": [...]}}``
    in seconds per pose (``"batch"``: the batched call on ``batch`` poses, per pose).
    """
    robot = robot or DeltaRobot.preset("book_default")
    _, poses = sample_workspace(robot, batch, seed=7)
    rng = np.random.default_rng(7)
    rates = rng.uniform(-3, 3, poses.shape)
    torques = rng.uniform(-robot.torque_limit, robot.torque_limit, poses.shape)
    accels = rng.uniform(-50, 50, poses.shape)
    cases = _cases(robot, poses[0], rates[0], torques[0], accels[0])
    batched = {"forward_dynamics": lambda: _dyn.forward_dynamics(robot, poses, rates, torques),
               "inverse_dynamics": lambda: _dyn.inverse_dynamics(robot, poses, rates, accels),
               "mass_matrix": lambda: _dyn.mass_matrix(robot, poses),
               "gravity_torque": lambda: _dyn.gravity_torque(robot, poses),
               "coriolis": lambda: _dyn.coriolis(robot, poses, rates),
               "fk": lambda: _kin.fk(robot, poses), "jacobian": lambda: _kin.jacobian(robot, poses)}
    out = {name: {"public": [], "bare": [], "old": [], "batch": []} for name in cases}
    for public, bare, old in cases.values():  # warm up, and check they agree
        np.testing.assert_allclose(np.asarray(public()), np.asarray(old())[0], rtol=1e-12,
                                   atol=1e-12 * float(np.abs(old()).max()))
        bare()
    for _ in range(repeats):
        for name, (public, bare, old) in cases.items():
            out[name]["public"].append(per_call(public, number))
            out[name]["bare"].append(per_call(bare, number))
            out[name]["old"].append(per_call(old, max(number // 10, 2)))
    for name in cases:
        for _ in range(max(repeats // 20, 3)):
            out[name]["batch"].append(per_call(batched[name], 1) / batch)
    return out


def loop_factors(runs: int = 5, duration: float = 0.3,
                 integrator: str = "rk4") -> dict[str, dict[str, list[float]]]:
    """Real-time factors of the 1 kHz loop with the one-pose path and without it.

    ``runs`` runs of each, alternated, ``duration`` simulated seconds each. Returns
    ``{"lean": {...}, "old": {...}}`` with lists of ``"rtf"`` (whole loop, wall clock),
    ``"cpu_rtf"`` (the same on this process's CPU time, which other jobs on the machine
    disturb less), ``"plant"``
    and ``"controller"`` (simulated s per s spent in each) and ``"rest_us"`` (wall time
    per sample outside both, in us: the simulation loop itself), and
    ``"max_difference_deg"``: the largest joint-angle difference between the two loops.
    """
    module = sys.modules[__name__]  # nonlinear_loop calls this module's simulate
    nonlinear_loop(0.05, integrator=integrator)  # warm up (imports, DAQP, caches)
    out: dict = {key: {"rtf": [], "cpu_rtf": [], "plant": [], "controller": [], "rest_us": []}
                 for key in ("lean", "old")}
    simulate_, cpu = module.simulate, [0.0]

    def cpu_timed(*args, **kwargs):  # the loop's CPU time: less disturbed by other jobs
        c0 = time.process_time()
        try:
            return simulate_(*args, **kwargs)
        finally:
            cpu[0] = time.process_time() - c0

    ys = {}
    for _ in range(runs):
        for key in ("lean", "old"):
            module.simulate = cpu_timed  # nonlinear_loop looks it up when called
            try:
                with batched_only() if key == "old" else contextlib.nullcontext():
                    r = nonlinear_loop(duration, integrator=integrator)
            finally:
                module.simulate = simulate_
            out[key]["cpu_rtf"].append(duration / cpu[0])
            samples = len(r["result"].t)
            spent = duration / r["plant_factor"] + duration / r["controller_total_factor"]
            out[key]["rtf"].append(r["real_time_factor"])
            out[key]["plant"].append(r["plant_factor"])
            out[key]["controller"].append(r["controller_total_factor"])
            out[key]["rest_us"].append(1e6 * (r["wall"] - spent) / samples)
            ys[key] = r["result"].y
    out["max_difference_deg"] = float(np.degrees(np.abs(ys["lean"] - ys["old"]).max()))
    return out
