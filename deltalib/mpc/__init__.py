"""Linear model predictive control, in the parts the book teaches.

This package is being split into its parts (formulation, estimator, backends, solution,
the controller composing them); the public names are those below.
"""

from .controller import LinearMPC, MPCSolution, MPCSolverError, prediction_matrices
from .estimator import KalmanFilter, pbh_unobservable_modes

__all__ = [
    "KalmanFilter",
    "LinearMPC",
    "MPCSolution",
    "MPCSolverError",
    "pbh_unobservable_modes",
    "prediction_matrices",
]
