"""What one MPC step returns besides the input: the plan, and the error when there is none."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["DAQP_STATUS", "MPCSolution", "MPCSolverError"]

#: DAQP exit flags (daqp/include/constants.h), for error messages.
DAQP_STATUS = {
    2: "soft optimal",
    1: "optimal",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "nonconvex",
    -6: "overdetermined initial active set",
    -7: "time limit",
    -8: "unsupported",
}


class MPCSolverError(RuntimeError):
    """The QP solver did not return an optimal solution.

    Attributes
    ----------
    solver : str
        The solver that failed (``"DAQP"``, ``"CLARABEL"``, ``"OSQP"``, ...).
    status : str
        Its status, e.g. ``"infeasible"``.
    """

    def __init__(self, message: str, *, solver: str, status: str):
        super().__init__(message)
        self.solver = solver
        self.status = status


@dataclass(frozen=True)
class MPCSolution:
    """What the controller planned at one step (all in the model's units).

    Attributes
    ----------
    du : ndarray, shape (m, nu)
        The optimal moves ``Delta u(k+i|k)``, ``i = 0..m-1``.
    u : ndarray, shape (p, nu)
        The planned inputs ``u(k+i|k)``, ``i = 0..p-1`` (constant after ``m`` moves).
    y : ndarray, shape (p, ny)
        The predicted outputs ``y(k+i|k)``, ``i = 1..p``.
    reference : ndarray, shape (p, ny)
        The reference the prediction was compared with, ``r(k+1..k+p)``.
    x_hat : ndarray
        The filtered estimate ``x(k|k)`` of the augmented state (plant, then
        disturbance states) the prediction started from.
    slack : float
        The output-limit relaxation ``varepsilon`` (0 when no output limit is set).
    cost : float
        The value of the whole cost at the optimum (terminal cost included).
    solver : str
        The solver used.
    status : str
        Its status.
    """

    du: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    reference: NDArray[np.float64]
    x_hat: NDArray[np.float64]
    slack: float
    cost: float
    solver: str
    status: str
