"""The two ways to solve the MPC's QP, behind one small interface.

Both take a :class:`~deltalib.mpc.formulation.CondensedQP` and, at each step, the point
``s = [x(k|k); u(k-1); Y_r; 1]`` (deviations from the nominal point; ``Y_r`` the stacked
reference), and return the
solution ``z`` with the solver's status:

* :class:`CvxpyBackend`: the QP written readably with cvxpy Parameters (DPP: compiled
  once, each step only sets the values). Chapter 10 shows :func:`cvxpy_problem`.
* :class:`DAQPBackend`: the same QP handed to DAQP, a dual active-set solver for small
  dense QPs: the Hessian is factored once, each step updates the linear term and the
  bounds and warm starts from the last active set. DAQP solves the QP exactly (not to
  an ADMM tolerance), so the two backends agree to 1e-6.

The fast path of :class:`~deltalib.mpc.LinearMPC` (``backend="qp"``) composes the
estimator's measurement update with ``f`` and the bounds into one matrix product
(see ``LinearMPC``); it calls :meth:`DAQPBackend.solve` with the ready data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import daqp
import numpy as np
from numpy.typing import NDArray

from .formulation import CondensedQP
from .solution import DAQP_STATUS, MPCSolverError

__all__ = ["CvxpyBackend", "CvxpyProblem", "DAQPBackend", "DAQP_SETTINGS", "cvxpy_problem"]

#: DAQP's settings (``daqp.Model().settings``); ``solver_options`` may set any of them.
DAQP_SETTINGS = (
    "primal_tol", "dual_tol", "zero_tol", "pivot_tol", "progress_tol", "cycle_tol",
    "iter_limit", "fval_bound", "eps_prox", "eta_prox", "rho_soft", "w_soft", "rel_subopt",
    "abs_subopt", "sing_tol", "refactor_tol", "time_limit", "eq_reduction", "presolve",
)

#: Solver options of the cvxpy backend (CLARABEL: interior point; OSQP: ADMM).
CVXPY_DEFAULTS = {
    "CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                 "tol_ktratio": 1e-9},
    "OSQP": {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 400000,
             "warm_start": True},
}
#: Options each cvxpy solver accepts here (beyond the defaults above).
CVXPY_OPTIONS = {
    "CLARABEL": {"max_iter", "time_limit", "verbose", "tol_gap_abs", "tol_gap_rel",
                 "tol_feas", "tol_infeas_abs", "tol_infeas_rel", "tol_ktratio",
                 "equilibrate_enable", "direct_solve_method", "static_regularization_enable"},
    "OSQP": {"max_iter", "eps_abs", "eps_rel", "eps_prim_inf", "eps_dual_inf", "rho",
             "sigma", "alpha", "polishing", "polish_refine_iter", "warm_start", "scaling",
             "adaptive_rho", "time_limit", "verbose", "check_termination"},
}


def check_options(options: dict | None, backend: str, solver: str = "CLARABEL") -> dict:
    """The solver options, or a ValueError naming an unknown one and listing the valid.

    Parameters
    ----------
    options : dict or None
        What the user passed as ``solver_options``.
    backend : {"qp", "cvxpy"}
    solver : str
        The cvxpy solver (``backend="cvxpy"``).

    Returns
    -------
    dict
    """
    opts = dict(options or {})
    valid = set(DAQP_SETTINGS) if backend == "qp" else CVXPY_OPTIONS[solver]
    unknown = sorted(set(opts) - valid)
    if unknown:
        who = "DAQP" if backend == "qp" else solver
        raise ValueError(
            f"LinearMPC: unknown solver option(s) {', '.join(map(repr, unknown))} for {who};"
            f" valid options are: {', '.join(sorted(valid))}"
        )
    return opts


class DAQPBackend:
    """The condensed QP solved by DAQP, set up once and warm started.

    Parameters
    ----------
    qp : CondensedQP
    options : dict, optional
        DAQP settings (see :data:`DAQP_SETTINGS`).
    """

    name = "DAQP"
    #: Set by the controller when the QP has a feasible point by construction.
    always_feasible = False

    def __init__(self, qp: CondensedQP, options: dict | None = None):
        self.qp = qp
        self.settings = {"primal_tol": 1e-10}
        self.settings.update(check_options(options, "qp"))
        self.A = np.ascontiguousarray(qp.A_con)
        #: The ``daqp.Model`` once set up (None before the first solve or after a failure).
        self.model: Any = None

    def reset(self) -> None:
        """Forget the warm start (the next solve sets DAQP up again)."""
        self.model = None

    def solve_bounds(self, f: NDArray, lo: NDArray, hi: NDArray) -> tuple[NDArray, str]:
        """Solve with linear term ``f`` and bounds ``lo``/``hi`` (simple, then rows).

        Returns
        -------
        z : ndarray, shape (nz,)
        status : str

        Raises
        ------
        MPCSolverError
            If DAQP does not return an optimal solution (the warm start is dropped).
        """
        if self.model is None:
            self.model = daqp.Model()
            self.model.settings = self.settings
            flag = self.model.setup(self.qp.H, np.array(f), self.A, np.array(hi),
                                     np.array(lo))
            flag = flag[0] if isinstance(flag, tuple) else flag
            if flag < 0:
                status = DAQP_STATUS.get(int(flag), f"exit flag {flag}")
                self.model = None
                raise MPCSolverError(f"LinearMPC: DAQP setup failed with status {status!r}",
                                     solver="DAQP", status=status)
        else:
            self.model.update(f=f, bupper=hi, blower=lo)  # keeps the active set
        z, _, flag, _ = self.model.solve()
        if flag < 1:
            status = DAQP_STATUS.get(int(flag), f"exit flag {flag}")
            self.model = None
            raise MPCSolverError(_failure_message("DAQP", status, self.always_feasible),
                                 solver="DAQP", status=status)
        status = DAQP_STATUS.get(flag)  # (no default: formatting one costs every step)
        return z, f"exit flag {flag}" if status is None else status

    def solve(self, s: NDArray) -> tuple[NDArray, str]:
        """Solve at ``s = [X0; Y_r; 1]`` (the readable path)."""
        lo_rows, hi_rows = self.qp.bounds(s)
        lo = np.concatenate([self.qp.z_lower, lo_rows])
        hi = np.concatenate([self.qp.z_upper, hi_rows])
        return self.solve_bounds(self.qp.linear_term(s), lo, hi)


def _failure_message(solver: str, status: str, always_feasible: bool = False) -> str:
    text = f"LinearMPC: {solver} returned status {status!r}"
    if always_feasible:
        return text + (
            ": this QP always has a feasible point (no rate limit and no terminal"
            " constraint, and the output limits are soft), so the solver lost accuracy,"
            " most likely because the numbers are badly scaled: a reference or a state far"
            " from the operating point (check the units, e.g. deg against rad)"
        )
    if "infeasible" in status:
        text += (
            ": no input sequence within the hard limits (u_min, u_max, du_max) exists"
            " from this state and last input; the state may have left every region the"
            " limits can hold (for an unstable plant: too weak torque limits), or, with"
            " no such limits, the solver lost accuracy"
        )
    return text


@dataclass(frozen=True)
class CvxpyProblem:
    """The cvxpy problem of :func:`cvxpy_problem` and its Parameters and Variables.

    Attributes
    ----------
    problem : cvxpy.Problem
    x_hat, u_prev, ref : cvxpy.Parameter
        ``x(k|k)``, ``u(k-1)`` and the stacked reference (deviations from nominal).
    z : cvxpy.Variable
        The free moves (or their corrections, when pre-stabilised).
    eps : cvxpy.Variable or None
        The slack of the soft output limits.
    """

    problem: Any
    x_hat: Any
    u_prev: Any
    ref: Any
    z: Any
    eps: Any


def cvxpy_problem(qp: CondensedQP, limits: Any) -> CvxpyProblem:
    """The MPC's QP written with cvxpy, readably (chapter 10 shows this function).

    Parameters
    ----------
    qp : CondensedQP
        The prediction (as affine maps of ``X0 = [x(k|k); u(k-1)]`` and the free
        variables ``z``), the weights and the terminal cost.
    limits : Limits
        The limits in deviation coordinates.

    Returns
    -------
    CvxpyProblem
        A DPP problem: cvxpy compiles it once, each step only sets the Parameters.
    """
    pr, w = qp.prediction, qp.weights
    nu, ny = w.rate.size, w.output.size
    p, m = pr.U_x.shape[0] // nu, pr.D_x.shape[0] // nu
    nx = pr.Y_x.shape[1] - nu
    x_hat = cp.Parameter(nx, name="x_hat")  # x(k|k), plant and disturbance
    u_prev = cp.Parameter(nu, name="u_prev")  # u(k-1), deviation from nominal
    ref = cp.Parameter(p * ny, name="ref")  # r(k+1), ..., r(k+p), stacked
    z = cp.Variable(m * nu, name="z")  # the moves (or their corrections)
    X0 = cp.hstack([x_hat, u_prev])

    y = pr.Y_x @ X0 + pr.Y_z @ z  # y(k+1..k+p|k), equation (16)
    u = pr.U_x @ X0 + pr.U_z @ z  # u(k..k+p-1|k), held after m moves
    du = pr.D_x @ X0 + pr.D_z @ z  # du(k..k+m-1|k)

    cost = cp.sum_squares(cp.multiply(np.tile(w.output, p), y - ref))
    cost += cp.sum_squares(cp.multiply(np.tile(w.rate, m), du))
    if np.any(w.input > 0):
        cost += cp.sum_squares(cp.multiply(np.tile(w.input, p), u - np.tile(w.u_target, p)))
    constraints = []
    for expr, lo, hi in ((du, np.tile(-limits.du_max, m), np.tile(limits.du_max, m)),
                         (u[: m * nu], np.tile(limits.u_min, m), np.tile(limits.u_max, m))):
        rows_lo, rows_hi = np.flatnonzero(np.isfinite(lo)), np.flatnonzero(np.isfinite(hi))
        if rows_lo.size:
            constraints.append(expr[rows_lo] >= lo[rows_lo])
        if rows_hi.size:
            constraints.append(expr[rows_hi] <= hi[rows_hi])
    eps = None
    if qp.soft:  # soft output limits, relaxed by one slack eps >= 0 with a heavy penalty
        eps = cp.Variable(nonneg=True, name="slack")
        y_lo, y_hi = np.tile(limits.y_min, p), np.tile(limits.y_max, p)
        lo, hi = np.flatnonzero(np.isfinite(y_lo)), np.flatnonzero(np.isfinite(y_hi))
        if lo.size:
            constraints.append(y[lo] >= y_lo[lo] - eps)
        if hi.size:
            constraints.append(y[hi] <= y_hi[hi] + eps)
        cost += w.slack * (cp.square(eps) + eps)
    if qp.terminal is not None:  # |factor (xi(k+p) - xi_s)|^2, xi_s from r(k+p) and d
        t = qp.terminal
        nd = t.target_d.shape[1]
        x_end = pr.X_x @ X0 + pr.X_z @ z  # [x(k+p); u(k+p-1)]
        xi_end = cp.hstack([x_end[: nx - nd], x_end[nx:]])
        xi_s = t.target_r @ ref[(p - 1) * ny:] - t.target_d @ x_hat[nx - nd:]
        cost += cp.sum_squares(t.factor @ (xi_end - xi_s))
        if qp.terminal_set is not None:  # xi(k+p) - xi_s in the terminal set
            G, g = qp.terminal_set
            constraints.append(G @ (xi_end - xi_s) <= g)
    problem = cp.Problem(cp.Minimize(cost), constraints)
    return CvxpyProblem(problem=problem, x_hat=x_hat, u_prev=u_prev, ref=ref, z=z, eps=eps)


class CvxpyBackend:
    """The QP of :func:`cvxpy_problem`, solved by CLARABEL or OSQP through cvxpy.

    Parameters
    ----------
    qp : CondensedQP
    limits : Limits
    solver : {"CLARABEL", "OSQP"}
    options : dict, optional
        Extra options for the solver (checked against :data:`CVXPY_OPTIONS`).
    """

    #: Set by the controller when the QP has a feasible point by construction.
    always_feasible = False

    def __init__(self, qp: CondensedQP, limits: Any, solver: str = "CLARABEL",
                 options: dict | None = None):
        self.qp = qp
        self.name = solver
        self.options = dict(CVXPY_DEFAULTS[solver])
        self.options.update(check_options(options, "cvxpy", solver))
        self.data = cvxpy_problem(qp, limits)
        if not self.data.problem.is_dpp():  # pragma: no cover - guarded by a test
            raise RuntimeError("LinearMPC: the cvxpy problem is not DPP")

    def reset(self) -> None:
        """Nothing to forget (each solve starts from the Parameters)."""

    def solve(self, s: NDArray) -> tuple[NDArray, str]:
        """Solve at ``s = [x(k|k); u(k-1); Y_r; 1]``."""
        d = self.data
        nx = d.x_hat.shape[0]
        nu = d.u_prev.shape[0]
        d.x_hat.value = s[:nx]
        d.u_prev.value = s[nx:nx + nu]
        d.ref.value = s[nx + nu:-1]
        try:
            d.problem.solve(solver=self.name, **self.options)
        except cp.error.SolverError as exc:
            raise MPCSolverError(f"LinearMPC: {self.name} failed: {exc}", solver=self.name,
                                 status="solver error") from exc
        status = d.problem.status
        if status != cp.OPTIMAL:
            raise MPCSolverError(_failure_message(self.name, status, self.always_feasible),
                                 solver=self.name, status=status)
        z = np.asarray(d.z.value, dtype=float)
        if self.qp.soft:
            z = np.append(z, max(float(d.eps.value), 0.0))
        return z, status
