"""Linear model predictive control, in the parts the book teaches.

The modules, in the order chapters 10-12 and 16-18 teach them:

* :mod:`~deltalib.mpc.formulation`: prediction matrices, the augmented model of
  equations (16)-(17), the terminal cost and the condensed QP (plain or pre-stabilised);
* :mod:`~deltalib.mpc.estimator`: the steady-state Kalman filter (:class:`KalmanFilter`);
* :mod:`~deltalib.mpc.backends`: the QP solved by DAQP or written with cvxpy;
* :mod:`~deltalib.mpc.fastpath`: the DAQP step in a handful of operations;
* :mod:`~deltalib.mpc.solution`: the plan of one step and the solver's error;
* :mod:`~deltalib.mpc.controller`: :class:`LinearMPC`, composing them;
* :mod:`~deltalib.mpc.linear_controller`: the MPC without active limits as a
  :class:`control.StateSpace`, and the loops it closes;
* :mod:`~deltalib.mpc.robustness`: loop-at-a-time loops, disk margins and input
  delays of that linear loop;
* :mod:`~deltalib.mpc.terminal_set`: maximal admissible sets (terminal constraints).
* :mod:`~deltalib.mpc.stability`: closed-loop runs, regions of attraction and the
  soft limits' multipliers (chapter 17).
"""

from .controller import LinearMPC
from .estimator import (
    KalmanFilter,
    covariance_predict,
    covariance_update,
    pbh_unobservable_modes,
)
from .formulation import (
    CondensedQP,
    PredictionMatrices,
    augmented_model,
    condense,
    lifted_prediction,
    prediction_matrices,
)
from .linear_controller import closed_loop, input_loop, unconstrained_controller
from .robustness import (
    DiskMargin,
    LoopMargins,
    disk_margin,
    loop_at_a_time,
    loop_margins,
    with_input_delay,
)
from .solution import MPCSolution, MPCSolverError
from .stability import ClosedLoopRun as ClosedLoopRun  # documented in .stability
from .stability import RegionOfAttraction as RegionOfAttraction
from .stability import feasible as feasible
from .stability import grid_states as grid_states
from .stability import nominal_run as nominal_run
from .stability import region_of_attraction as region_of_attraction
from .stability import soft_limit_multiplier as soft_limit_multiplier
from .terminal_set import (
    AdmissibleSet,
    chebyshev_center,
    lqr_terminal_set,
    maximal_admissible_set,
    polytope_vertices,
    project_2d,
    remove_redundant_rows,
    slice_2d,
)

__all__ = [
    "AdmissibleSet",
    "CondensedQP",
    "DiskMargin",
    "KalmanFilter",
    "LinearMPC",
    "LoopMargins",
    "MPCSolution",
    "MPCSolverError",
    "PredictionMatrices",
    "augmented_model",
    "chebyshev_center",
    "closed_loop",
    "condense",
    "covariance_predict",
    "covariance_update",
    "disk_margin",
    "input_loop",
    "lifted_prediction",
    "loop_at_a_time",
    "loop_margins",
    "lqr_terminal_set",
    "maximal_admissible_set",
    "pbh_unobservable_modes",
    "polytope_vertices",
    "prediction_matrices",
    "project_2d",
    "remove_redundant_rows",
    "slice_2d",
    "unconstrained_controller",
    "with_input_delay",
]
