"""Stability and feasibility of a constrained MPC, checked by simulation (chapter 17).

Once a limit binds, the MPC is no longer the linear controller of
:func:`~deltalib.mpc.unconstrained_controller`: its law is piecewise affine, and its
closed-loop poles say nothing about what happens. What is left is to run it. This
module runs a :class:`~deltalib.mpc.LinearMPC` on its own prediction model (the
*nominal* loop, or a changed plant), from many initial states, and sorts the runs:

* :func:`nominal_run`: one closed-loop run from a given plant state, with the solver's
  failure caught and reported (:class:`ClosedLoopRun`);
* :func:`feasible`: whether the first QP has a solution at a state;
* :func:`grid_states`: the initial states of a grid over two coordinates;
* :func:`region_of_attraction`: the outcome of a run from each of many states
  (:class:`RegionOfAttraction`): infeasible at the start, feasibility lost later,
  converged, diverged, or neither within the run;
* :func:`soft_limit_multiplier`: the sum of the Lagrange multipliers of the soft
  output limits at the last step (``backend="cvxpy"``), the threshold that the slack
  weight of an exact penalty must exceed (Kerrigan & Maciejowski, 2000).

Every run regulates to the nominal point (reference ``y_nominal``): the states are
deviations from it, plant states only (the disturbance estimate starts at zero and,
on the nominal model, stays there).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .solution import MPCSolverError

if TYPE_CHECKING:  # only for the annotations
    from .controller import LinearMPC

__all__ = [
    "OUTCOMES",
    "ClosedLoopRun",
    "RegionOfAttraction",
    "feasible",
    "grid_states",
    "nominal_run",
    "region_of_attraction",
    "soft_limit_multiplier",
]

#: The outcomes of a run, in the order :attr:`RegionOfAttraction.counts` lists them.
OUTCOMES = ("infeasible", "lost feasibility", "diverged", "not converged", "converged")


@dataclass(frozen=True)
class ClosedLoopRun:
    """One closed-loop run of an MPC on a linear plant (:func:`nominal_run`).

    Attributes
    ----------
    x : ndarray, shape (k + 1, nx_plant)
        Plant states (deviations from the nominal point), ``x[0]`` the start.
    u : ndarray, shape (k, nu)
        Inputs applied (absolute units), one per completed step.
    cost : ndarray, shape (k,)
        The optimal value of the QP at each completed step (the MPC's value function
        along the run); empty if ``record_cost=False``.
    infeasible_at : int or None
        The step at which the solver failed (:class:`~deltalib.mpc.MPCSolverError`),
        or None.
    message : str or None
        The solver's error message, or None.
    outcome : str
        One of :data:`OUTCOMES`: ``"infeasible"`` (the first QP failed),
        ``"lost feasibility"`` (a later one failed), ``"diverged"`` (the state left the
        bound), ``"converged"`` (the last state within ``tol``), or ``"not converged"``.
    """

    x: NDArray[np.float64]
    u: NDArray[np.float64]
    cost: NDArray[np.float64]
    infeasible_at: int | None
    message: str | None
    outcome: str

    @property
    def converged(self) -> bool:
        """Whether the run ended within the tolerance of the nominal point."""
        return self.outcome == "converged"


def _plant(mpc: LinearMPC, plant: Any) -> tuple[NDArray, NDArray, NDArray]:
    Ap, Bp, Cp = (np.asarray(M, dtype=float) for M in mpc.plant_discrete)
    if plant is None:
        return Ap, Bp, Cp
    try:
        A, B = (np.asarray(M, dtype=float) for M in plant)
    except (TypeError, ValueError) as exc:
        raise TypeError("nominal_run: plant must be a pair (A, B) of discrete matrices,"
                        f" got {type(plant).__name__}") from exc
    if A.shape != Ap.shape or B.shape != Bp.shape:
        raise ValueError(
            f"nominal_run: plant matrices must have the model's shapes A {Ap.shape} and"
            f" B {Bp.shape} (the same states and inputs), got {A.shape} and {B.shape}"
        )
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ValueError("nominal_run: plant matrices must be finite")
    return A, B, Cp


def _state(mpc: LinearMPC, x0: ArrayLike, func: str) -> NDArray[np.float64]:
    try:
        x = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{func}: x0 must be {mpc.nx_plant} numbers, got {x0!r:.60}") from exc
    if x.shape != (mpc.nx_plant,) or not np.all(np.isfinite(x)):
        raise ValueError(
            f"{func}: x0 must be {mpc.nx_plant} finite numbers (the plant state, a deviation"
            f" from the nominal point), got shape {np.shape(x0)}"
        )
    return x


def _positive_int(value: Any, name: str, func: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{func}: {name} must be a positive integer, got {value!r}")
    return int(value)


def _positive(value: Any, name: str, func: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{func}: {name} must be a number, got {value!r:.40}") from exc
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{func}: {name} must be a finite number > 0, got {value!r}")
    return v


def nominal_run(
    mpc: LinearMPC,
    x0: ArrayLike,
    steps: int = 200,
    *,
    u_prev: ArrayLike | None = None,
    plant: tuple[ArrayLike, ArrayLike] | None = None,
    tol: float = 1e-3,
    bound: float = 1e3,
    record_cost: bool = True,
) -> ClosedLoopRun:
    """Run the MPC in closed loop from the plant state ``x0`` and report what happened.

    The plant is the controller's own discrete model (``mpc.plant_discrete``), or
    ``plant``; it is measured exactly, ``y = C x + y_nominal``, and the reference is
    ``y_nominal``. The controller is reset to the exact state first
    (``mpc.reset(x_pred=x0, u_prev=u_prev)``), so on the nominal model its estimate is
    exact at every step.

    Parameters
    ----------
    mpc : LinearMPC
        The controller (either backend). It is reset, and left in its final state.
    x0 : array_like, shape (nx_plant,)
        The initial plant state, a deviation from the nominal point.
    steps : int, default 200
        Number of samples to run.
    u_prev : array_like, shape (nu,), optional
        The input before the first step (absolute units; default the nominal input).
    plant : pair (A, B), optional
        A different discrete plant with the model's shapes (model mismatch); the
        measurement matrix stays the model's.
    tol : float, default 1e-3
        The run has converged if the largest entry of ``|x|`` at the end is below this.
    bound : float, default 1e3
        The run has diverged (and stops) when an entry of ``|x|`` exceeds this.
    record_cost : bool, default True
        Keep the optimal QP value of each step (costs a little time per step).

    Returns
    -------
    ClosedLoopRun

    Raises
    ------
    TypeError, ValueError
        On a wrong shape, a non-finite value, or a non-positive ``steps``, ``tol`` or
        ``bound``. A failing QP is not an error: it is the outcome.
    """
    func = "nominal_run"
    x = _state(mpc, x0, func)
    steps = _positive_int(steps, "steps", func)
    tol = _positive(tol, "tol", func)
    bound = _positive(bound, "bound", func)
    A, B, C = _plant(mpc, plant)
    mpc.reset(x_pred=x, u_prev=u_prev)
    r = np.asarray(mpc.y_nominal, dtype=float).copy()
    u_nom = np.asarray(mpc.u_nominal, dtype=float)
    X, U, J = [x], [], []
    failed, message, outcome = None, None, None
    for k in range(steps):
        try:
            u = mpc.step(C @ x + r, r)
        except MPCSolverError as exc:
            failed, message = k, str(exc)
            outcome = "infeasible" if k == 0 else "lost feasibility"
            break
        if record_cost:
            J.append(mpc.last_solution.cost)
        U.append(np.array(u, dtype=float))
        x = A @ x + B @ (u - u_nom)
        X.append(x)
        if not np.all(np.abs(x) <= bound):
            outcome = "diverged"
            break
    if outcome is None:
        outcome = "converged" if np.max(np.abs(X[-1])) < tol else "not converged"
    nu = mpc.nu
    return ClosedLoopRun(
        x=np.array(X), u=np.array(U).reshape(-1, nu), cost=np.array(J, dtype=float),
        infeasible_at=failed, message=message, outcome=outcome,
    )


def feasible(mpc: LinearMPC, x0: ArrayLike, *, u_prev: ArrayLike | None = None) -> bool:
    """Whether the MPC's first QP from the plant state ``x0`` has a solution.

    Parameters
    ----------
    mpc : LinearMPC
        The controller; it is reset to ``x0`` (and ``u_prev``) and takes one step.
    x0 : array_like, shape (nx_plant,)
        The plant state, a deviation from the nominal point.
    u_prev : array_like, shape (nu,), optional
        The previous input (absolute units; default the nominal input).

    Returns
    -------
    bool
        False if the solver raises :class:`~deltalib.mpc.MPCSolverError`.
    """
    return nominal_run(mpc, x0, 1, u_prev=u_prev, record_cost=False).outcome != "infeasible"


def grid_states(
    n_states: int,
    dims: Sequence[int],
    first: ArrayLike,
    second: ArrayLike,
    fixed: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The states of a grid over two coordinates, the others held fixed.

    Parameters
    ----------
    n_states : int
        Length of a state.
    dims : pair of int
        The two coordinates the grid varies.
    first, second : array_like, 1-D
        Their values; the grid has ``len(first) * len(second)`` points.
    fixed : array_like, shape (n_states,), optional
        Values of the other coordinates (default zero).

    Returns
    -------
    ndarray, shape (len(first) * len(second), n_states)
        Row ``i * len(second) + j`` has ``first[i]`` and ``second[j]``: reshape a result
        per point to ``(len(first), len(second))``.

    Raises
    ------
    ValueError
        If ``dims`` is not two distinct valid indices or a shape is wrong.
    """
    func = "grid_states"
    n = _positive_int(n_states, "n_states", func)
    d = [int(i) for i in dims]
    if len(d) != 2 or d[0] == d[1] or not all(0 <= i < n for i in d):
        raise ValueError(f"{func}: dims must be two distinct indices in 0..{n - 1}, got {dims}")
    a = np.asarray(first, dtype=float).reshape(-1)
    b = np.asarray(second, dtype=float).reshape(-1)
    if a.size == 0 or b.size == 0:
        raise ValueError(f"{func}: first and second must not be empty")
    base = np.zeros(n) if fixed is None else np.asarray(fixed, dtype=float).reshape(-1)
    if base.shape != (n,):
        raise ValueError(f"{func}: fixed must have shape ({n},), got {base.shape}")
    pts = np.tile(base, (a.size * b.size, 1))
    A, B = np.meshgrid(a, b, indexing="ij")
    pts[:, d[0]] = A.ravel()
    pts[:, d[1]] = B.ravel()
    return pts


@dataclass(frozen=True)
class RegionOfAttraction:
    """The outcome of a closed-loop run from each of many initial states.

    Attributes
    ----------
    states : ndarray, shape (N, nx_plant)
        The initial states.
    outcomes : ndarray of str, shape (N,)
        One of :data:`OUTCOMES` per state.
    infeasible_at : ndarray of int, shape (N,)
        The step at which the QP failed, -1 where it never did.
    """

    states: NDArray[np.float64]
    outcomes: NDArray[np.str_]
    infeasible_at: NDArray[np.int64]

    @property
    def converged(self) -> NDArray[np.bool_]:
        """Where the run converged: the estimate of the region of attraction."""
        return self.outcomes == "converged"

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """Where the first QP had a solution (the feasible set, sampled)."""
        return self.outcomes != "infeasible"

    @property
    def fraction(self) -> float:
        """The fraction of the states from which the run converged."""
        return float(np.mean(self.converged)) if self.outcomes.size else 0.0

    @property
    def counts(self) -> dict[str, int]:
        """How many states had each outcome, in the order of :data:`OUTCOMES`."""
        return {name: int(np.sum(self.outcomes == name)) for name in OUTCOMES}


def region_of_attraction(
    mpc: LinearMPC,
    states: ArrayLike,
    steps: int = 200,
    *,
    u_prev: ArrayLike | None = None,
    plant: tuple[ArrayLike, ArrayLike] | None = None,
    tol: float = 1e-3,
    bound: float = 1e3,
) -> RegionOfAttraction:
    """Estimate the region of attraction of the MPC's closed loop by sampling.

    Runs :func:`nominal_run` from each state. A state belongs to the estimate when
    its run converges: the QP is feasible at every step and the state ends within
    ``tol`` of the nominal point. A grid is only a sample: a region with holes or thin
    parts between the points is missed, and a run that converges slowly may not have
    converged within ``steps``.

    Parameters
    ----------
    mpc : LinearMPC
        The controller; it is reset before each run.
    states : array_like, shape (N, nx_plant)
        Initial plant states (e.g. from :func:`grid_states`).
    steps, u_prev, plant, tol, bound
        As in :func:`nominal_run`.

    Returns
    -------
    RegionOfAttraction

    Raises
    ------
    ValueError
        If ``states`` does not have one row of ``nx_plant`` entries per state.
    """
    pts = np.asarray(states, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != mpc.nx_plant:
        raise ValueError(
            f"region_of_attraction: states must have shape (N, {mpc.nx_plant}), got"
            f" {pts.shape}"
        )
    outcomes, failed = [], []
    for x0 in pts:
        run = nominal_run(mpc, x0, steps, u_prev=u_prev, plant=plant, tol=tol, bound=bound,
                          record_cost=False)
        outcomes.append(run.outcome)
        failed.append(-1 if run.infeasible_at is None else run.infeasible_at)
    return RegionOfAttraction(states=pts, outcomes=np.array(outcomes, dtype=str),
                              infeasible_at=np.array(failed, dtype=np.int64))


def soft_limit_multiplier(mpc: LinearMPC) -> float:
    """The sum of the Lagrange multipliers of the soft output limits at the last step.

    The QP relaxes every output limit ``y <= y_max + eps`` (and ``y >= y_min - eps``) by
    one slack ``eps >= 0`` with the penalty ``rho (eps^2 + eps)``. At a solution with
    ``eps = 0`` the multipliers ``lambda_i`` of these rows are those of the problem
    with hard limits, and stationarity in ``eps`` reads ``rho = sum(lambda_i) + mu``
    with ``mu >= 0``: the penalty is *exact* (the soft limits are met whenever the
    hard ones can be) only if ``rho`` is at least this sum. Below it, the optimum
    relaxes the limit although it could be met (Kerrigan & Maciejowski, 2000).

    Parameters
    ----------
    mpc : LinearMPC
        A controller with ``backend="cvxpy"`` and output limits, after a step
        (``mpc.step(y, r)``).

    Returns
    -------
    float
        ``sum(lambda_i)`` over the soft rows, in units of the cost per unit of
        output (the cost of :class:`~deltalib.mpc.LinearMPC`).

    Raises
    ------
    ValueError
        If the backend is not cvxpy, there are no output limits, or no step has been
        solved yet.
    """
    func = "soft_limit_multiplier"
    if getattr(mpc, "backend", None) != "cvxpy":
        raise ValueError(f'{func}: the multipliers are read from cvxpy; build the controller'
                         ' with backend="cvxpy"')
    data = mpc._solver.data
    if data.eps is None:
        raise ValueError(f"{func}: the controller has no output limits (y_min, y_max), so"
                         " no soft constraint and no multiplier")
    rows = [c for c in mpc.problem.constraints
            if any(v.id == data.eps.id for v in c.variables())]
    values = [c.dual_value for c in rows]
    if not values or any(v is None for v in values):
        raise ValueError(f"{func}: no solution yet; call mpc.step(y, r) first")
    return float(sum(np.sum(np.asarray(v, dtype=float)) for v in values))
