"""deltalib: the model, kinematics and controllers of the Delta Robot MPC book.

The chapters of the book call these functions; their docstrings say which equation
each one implements. Units are SI throughout (m, rad, s, kg, N m); degrees appear
only for display and in the paper's published model.
"""

# Subpackages reached as dl.paper (the paper) and dl.exercises is imported on demand.
from . import paper  # noqa: E402  (after the modules it uses)
from .dynamics import (
    coriolis,
    forward_dynamics,
    gravity_torque,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    nonlinear_plant,
    potential_energy,
)
from .kinematics import (
    UnreachableError,
    elbow_positions,
    fk,
    fk_both,
    ik,
    jacobian,
    platform_joints,
    reachable,
    sample_workspace,
    singularity_measures,
)
from .linear import OperatingPoint, holding_torque, linearize, operating_point
from .mpc import (
    DiskMargin,
    KalmanFilter,
    LinearMPC,
    MPCSolution,
    MPCSolverError,
    pbh_unobservable_modes,
    prediction_matrices,
)
from .mpc.robustness import (
    LoopMargins,
    disk_margin,
    loop_at_a_time,
    loop_margins,
    with_input_delay,
)
from .mpc.stability import (
    ClosedLoopRun,
    RegionOfAttraction,
    feasible,
    grid_states,
    nominal_run,
    region_of_attraction,
    soft_limit_multiplier,
)
from .mpc.terminal_set import (
    AdmissibleSet,
    lqr_terminal_set,
    maximal_admissible_set,
    polytope_vertices,
    project_2d,
    slice_2d,
)
from .robot import AZIMUTHS_DEG, DeltaRobot
from .simulation import SimulationResult, simulate

__version__ = "0.1.0"

__all__ = [
    "paper",
    "AZIMUTHS_DEG",
    "AdmissibleSet",
    "ClosedLoopRun",
    "DeltaRobot",
    "DiskMargin",
    "KalmanFilter",
    "LinearMPC",
    "LoopMargins",
    "MPCSolution",
    "MPCSolverError",
    "OperatingPoint",
    "RegionOfAttraction",
    "SimulationResult",
    "UnreachableError",
    "coriolis",
    "disk_margin",
    "elbow_positions",
    "feasible",
    "fk",
    "fk_both",
    "forward_dynamics",
    "gravity_torque",
    "grid_states",
    "holding_torque",
    "ik",
    "inverse_dynamics",
    "jacobian",
    "kinetic_energy",
    "linearize",
    "loop_at_a_time",
    "loop_margins",
    "lqr_terminal_set",
    "mass_matrix",
    "maximal_admissible_set",
    "nonlinear_plant",
    "nominal_run",
    "operating_point",
    "pbh_unobservable_modes",
    "platform_joints",
    "polytope_vertices",
    "potential_energy",
    "prediction_matrices",
    "project_2d",
    "reachable",
    "region_of_attraction",
    "sample_workspace",
    "simulate",
    "slice_2d",
    "singularity_measures",
    "soft_limit_multiplier",
    "with_input_delay",
]
