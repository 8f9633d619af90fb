"""Checks for the exercises of chapter 17 (Stability and feasibility with constraints).

* :func:`check_guarantee_choice`: a conceptual choice, what the terminal cost and the
  terminal constraint guarantee (feedback on each option);
* :func:`check_is_invariant`: a function that decides with linear programs whether a
  polyhedron is positively invariant under ``x+ = A x``;
* :func:`check_recoverable_bound`: a function that gives the largest state of an
  unstable scalar mode from which bounded inputs can still bring it back;
* :func:`check_exact_weight`: a function that turns the multipliers of the soft rows
  into the smallest slack weight of an exact penalty;
* :func:`check_horizon_prediction`: a committed prediction, how the region of
  attraction of the terminal-constrained MPC changes with the horizon.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none prints
the expected value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from ..mpc.terminal_set import maximal_admissible_set
from ._common import call_student, fail, grade_choice, succeed, tiered_hint

__all__ = [
    "GUARANTEE_OPTIONS",
    "HORIZON_OPTIONS",
    "check_exact_weight",
    "check_guarantee_choice",
    "check_horizon_prediction",
    "check_is_invariant",
    "check_recoverable_bound",
    "exact_weight",
    "is_invariant",
    "recoverable_bound",
]


# ------------------------------------------------------------------ the guarantee
#: The options of :func:`check_guarantee_choice`: what the terminal ingredients give.
GUARANTEE_OPTIONS: dict[str, str] = {
    "a": "The QP has a solution from every initial state, whatever the limits.",
    "b": "If the QP has a solution at the first step and the plant is the model, it has "
         "one at every later step, and the state converges to the target.",
    "c": "The loop stays stable for any plant whose parameters are within 20 % of the "
         "model's.",
    "d": "The soft output limits are met at every step.",
}

_GUARANTEE_FEEDBACK = {
    "a": ("the terminal constraint is hard: from a state too far away no plan reaches "
          "the terminal set within the horizon, and the first QP is infeasible "
          "(MPCSolverError); the guarantee starts where the first QP is feasible",
          "look at the grey points of the region-of-attraction figure"),
    "c": ("the argument shifts the *predicted* plan by one step; it needs the next state "
          "to be the predicted one, i.e. the plant to be the model. Robustness to a "
          "given mismatch needs another argument (robust or tube MPC)",
          "which step of the proof uses x(k+1) = A x(k) + B u(k)?"),
    "d": ("the output limits are soft: the slack may relax them, and they are not part "
          "of the terminal set. Whether they hold depends on the slack weight (exact "
          "penalty), not on the terminal ingredients",
          "which limits does the terminal set of LinearMPC contain?"),
}


def check_guarantee_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`GUARANTEE_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        One of ``"a"``, ``"b"``, ``"c"``, ``"d"``.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right option.
    """
    return grade_choice(
        answer, GUARANTEE_OPTIONS, "b", _GUARANTEE_FEEDBACK, hint=hint, name="my_choice",
        first_hint="the argument is about the nominal model and starts from a feasible QP",
        wrong="option {letter!r} does not hold: {why}",
        success=("recursive feasibility and convergence, for the nominal model, from every "
                 "state where the first QP is feasible: nothing more."))


# ------------------------------------------------------------------ invariance
def is_invariant(A: Any, G: Any, g: Any, tol: float = 1e-9) -> bool:
    """The reference answer: ``max Psi_i A x`` over ``{Psi x <= psi}`` is ``<= psi_i`` for all i.

    Parameters
    ----------
    A : array_like, shape (n, n)
    G : array_like, shape (m, n)
        ``Psi``, the rows of the polyhedron.
    g : array_like, shape (m,)
        ``psi``, its right-hand sides.
    tol : float
        Tolerance relative to ``max(1, |psi_i|)``.

    Returns
    -------
    bool
        True if ``{x : Psi x <= psi}`` (bounded) is positively invariant under ``x+ = A x``.
    """
    A, G, g = (np.asarray(M, dtype=float) for M in (A, G, g))
    for i in range(G.shape[0]):
        res = linprog(-(G[i] @ A), A_ub=G, b_ub=g, bounds=(None, None), method="highs")
        if res.status != 0 or -res.fun > g[i] + tol * max(1.0, abs(g[i])):
            return False
    return True


def _box(n: int, size: float = 1.0) -> tuple[NDArray, NDArray]:
    return np.vstack([np.eye(n), -np.eye(n)]), np.full(2 * n, size)


def _invariance_cases() -> list[tuple[str, NDArray, NDArray, NDArray]]:
    rot = 0.9 * np.array([[np.cos(0.8), -np.sin(0.8)], [np.sin(0.8), np.cos(0.8)]])
    Gb, gb = _box(2)
    Gm, gm = maximal_admissible_set(rot, Gb, gb)
    shear = np.array([[0.5, 0.6], [0.0, 0.5]])
    return [
        ("x+ = diag(0.5, -0.8) x in the unit box", np.diag([0.5, -0.8]), Gb, gb),
        ("a rotation by 0.8 rad scaled by 0.9 in the unit box", rot, Gb, gb),
        ("the same rotation in its maximal admissible set", rot, Gm, gm),
        ("a stable shear [[0.5, 0.6], [0, 0.5]] in the unit box", shear, Gb, gb),
        ("an unstable diag(1.1, 0.5) in the unit box", np.diag([1.1, 0.5]), Gb, gb),
        ("a 3-state contraction 0.3 I in the box of size 2", 0.3 * np.eye(3), *_box(3, 2.0)),
    ]


def check_is_invariant(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(A, G, g) -> bool``: is ``{x : Psi x <= psi}`` invariant under ``x+ = A x``?

    ``G`` and ``g`` hold ``Psi`` and ``psi``.

    Six cases, three invariant and three not (see :func:`is_invariant`); two of the
    three that are not have a stable ``A``.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the function answers right on every case.
    """
    for what, A, G, g in _invariance_cases():
        ok, got = call_student(func, A, G, g, what="is_invariant(A, G, g)")
        if not ok:
            return False
        if not isinstance(got, (bool, np.bool_)):
            return fail(f"your function returned {got!r:.40} for {what}; it should return "
                        "True or False", "return a comparison or a combination of them")
        expected = is_invariant(A, G, g)
        if bool(got) == expected:
            continue
        if expected:
            return fail(f"your function says {what} is not invariant, but it is", tiered_hint((
                "compare the maximum of each row G_i A x over the set with g_i, not with 0",
                "for each row i: maximise G[i] @ A @ x subject to G x <= g (linprog "
                "minimises, so pass -(G[i] @ A) and bounds=(None, None)); the set is "
                "invariant if every maximum is <= g[i] (plus a small tolerance)"), hint))
        return fail(f"your function says {what} is invariant, but it is not", tiered_hint((
            "a set is invariant only if the image of *every* point stays inside: check "
            "every row, over the whole set",
            "the stable eigenvalues are not enough: a stable A can still push a corner "
            "out. Maximise G[i] @ A @ x over {G x <= g} for every row i (free variables: "
            "bounds=(None, None) in linprog)"), hint))
    return succeed("your function tells invariant sets from the others, including a "
                   "stable system whose box is not invariant.")


# ------------------------------------------------------------------ recoverable bound
def recoverable_bound(a: float, b: float, u_max: float) -> float:
    """The reference answer: ``u_max |b| / (a - 1)`` for ``z+ = a z + b u``, ``a > 1``.

    Parameters
    ----------
    a : float
        The unstable mode's pole (``a > 1``).
    b : float
        Its input gain.
    u_max : float
        The input limit, ``|u| <= u_max``.

    Returns
    -------
    float
        The supremum of ``|z|`` from which ``|z(k)|`` can be kept bounded (and brought
        to zero): at this ``z`` the largest input only holds the mode still.
    """
    return float(u_max * abs(b) / (a - 1.0))


def check_recoverable_bound(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(a, b, u_max) -> float``, the largest recoverable ``|z|``.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the function gives ``u_max |b| / (a - 1)`` (relative tolerance 1e-6)
        on four modes, one with a negative input gain.
    """
    cases = [(1.186, 0.04, 0.5), (1.05, 2.0, 1.0), (2.0, -0.5, 3.0), (1.001, 1e-3, 10.0)]
    for a, b, u_max in cases:
        what = f"a = {a}, b = {b}, u_max = {u_max}"
        ok, got = call_student(func, a, b, u_max, what="recoverable_bound(a, b, u_max)")
        if not ok:
            return False
        try:
            value = float(got)
        except (TypeError, ValueError):
            return fail(f"your function returned {got!r:.40} for {what}; it should return "
                        "one number", "return a float")
        expected = recoverable_bound(a, b, u_max)
        if np.isfinite(value) and abs(value - expected) <= 1e-6 * expected:
            continue
        if np.isfinite(value) and abs(value + expected) <= 1e-6 * expected:
            return fail(f"for {what} your bound is negative", tiered_hint((
                "the bound is on |z|: the sign of b only says which way to push",
                "use abs(b)"), hint))
        if np.isfinite(value) and abs(value - u_max * abs(b) / a) <= 1e-6 * expected:
            return fail(f"for {what} you divide by a", tiered_hint((
                "hold the mode still: z = a z + b u has to have a solution with |u| <= u_max",
                "z = a z + b u gives (a - 1) z = -b u, so |z| = |b| u_max / (a - 1)"), hint))
        return fail(f"for {what} your bound is not where the largest input just holds the "
                    "mode", tiered_hint(("beyond the bound |z| grows whatever |u| <= u_max does",
                                   "solve z = a z + b u for |z| with |u| = u_max"), hint))
    return succeed("your bound is where the largest input only just holds the unstable "
                   "mode; beyond it no controller can bring it back.")


# ------------------------------------------------------------------ exact weight
def exact_weight(duals: Any) -> float:
    """The reference answer: the sum of all multipliers of the soft rows.

    Parameters
    ----------
    duals : sequence of array_like
        The dual values of the constraints that share one slack (as cvxpy gives them:
        one array per constraint object).

    Returns
    -------
    float
        The smallest linear slack weight for which the penalty is exact.
    """
    return float(sum(np.sum(np.asarray(d, dtype=float)) for d in duals))


def check_exact_weight(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(duals) -> float``, the smallest exact slack weight.

    ``duals`` is a list of arrays, the dual values of the soft constraint rows that
    share the slack (one array per cvxpy constraint), as
    :func:`~deltalib.mpc.stability.soft_limit_multiplier` reads them.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the function gives the sum of all multipliers on three examples.
    """
    cases = [
        [np.array([0.0, 0.0, 3.5, 12.0, 0.0])],
        [np.array([0.0, 4.0]), np.array([1.5, 0.0, 5.0])],
        [np.array([2.0]), np.zeros(3), np.array([0.25, 0.25])],
    ]
    for duals in cases:
        what = "duals = [" + ", ".join(np.array2string(d, precision=3) for d in duals) + "]"
        ok, got = call_student(func, [d.copy() for d in duals], what="exact_weight(duals)")
        if not ok:
            return False
        try:
            value = float(got)
        except (TypeError, ValueError):
            return fail(f"your function returned {got!r:.40} for {what}; it should return "
                        "one number", "return a float")
        expected = exact_weight(duals)
        if abs(value - expected) <= 1e-9 * max(1.0, expected):
            continue
        flat = np.concatenate(duals)
        if abs(value - flat.max()) <= 1e-9:
            return fail(f"for {what} you give the largest multiplier", tiered_hint((
                "all rows share one slack: relaxing it relaxes every row at once",
                "the derivative of the cost in eps is rho minus the sum of all multipliers "
                "of the rows eps relaxes"), hint))
        if abs(value - np.sum(duals[0])) <= 1e-9:
            return fail(f"for {what} you use only the first constraint's multipliers",
                        tiered_hint(("the slack relaxes every soft constraint object",
                               "sum over every array in the list"), hint))
        return fail(f"for {what} your weight is not the exact-penalty threshold", tiered_hint((
            "stationarity in eps at eps = 0: rho = (sum of the multipliers) + mu, mu >= 0",
            "return the sum of every entry of every array"), hint))
    return succeed("the penalty is exact once the linear slack weight exceeds the sum of "
                   "the multipliers of the rows the slack relaxes.")


# ------------------------------------------------------------------ prediction
#: The options of :func:`check_horizon_prediction`.
HORIZON_OPTIONS: dict[str, str] = {
    "a": "It grows (or at least does not shrink).",
    "b": "It shrinks.",
    "c": "It stays the same: the terminal set decides it.",
}

_HORIZON_FEEDBACK = {
    "b": ("a longer plan can always start with the old plan and then apply the LQR law "
          "inside the terminal set, which keeps it there within the limits: every state "
          "that was feasible stays feasible",
          "the terminal set is invariant under the LQR law, with admissible inputs"),
    "c": ("the terminal set is the same, but with more steps the plan can start further "
          "away from it and still reach it",
          "the feasible set is the set of states that can reach the terminal set in p "
          "steps within the limits"),
}


def check_horizon_prediction(answer: Any, hint: int = 1) -> bool:
    """Check the prediction among :data:`HORIZON_OPTIONS` (a letter).

    The question: with the terminal constraint, what happens to the set of states from
    which the first QP is feasible when the horizon grows (same limits and weights)?

    Parameters
    ----------
    answer : str
        One of ``"a"``, ``"b"``, ``"c"``.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right option.
    """
    return grade_choice(
        answer, HORIZON_OPTIONS, "a", _HORIZON_FEEDBACK, hint=hint, name="my_prediction",
        first_hint="think of a plan of p + 1 steps built from one of p steps",
        wrong="option {letter!r} does not hold: {why}",
        success=("the feasible sets are nested: a plan of p steps plus one LQR step is a "
                 "plan of p + 1 steps, so the region can only grow with the horizon."))
