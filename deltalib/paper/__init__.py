"""The paper, in code: its published model and the controller of its figures.

Two modules, one direction of import:

* :mod:`deltalib.paper.model`: equation (15) verbatim (:func:`paper_model`), the
  change to joint coordinates, and what the printed numbers imply (inertia,
  stiffness, the rounding study);
* :mod:`deltalib.paper.scenarios`: the MPC of Figures 4-6 (:func:`controller`), the
  three scenarios and :func:`run`; it imports the model, never the other way round.

``import deltalib as dl`` makes this package available as ``dl.paper``.
"""

from .model import (
    COORDINATES,
    A,
    B,
    C,
    D,
    MechanicalBlocks,
    RoundingStudy,
    implied_inertia,
    implied_stiffness,
    joint_coordinate_transform,
    mechanical_blocks,
    paper_model,
    printed_resolution,
    relative_asymmetry,
    rounding_study,
)
from .scenarios import (
    CONTROL_HORIZON,
    DISTURBANCE,
    DT,
    HORIZON,
    SCENARIOS,
    TORQUE_LIMIT,
    TORQUE_RATE_LIMIT,
    Scenario,
    controller,
    run,
    steady_state_error,
)

__all__ = [
    "A",
    "B",
    "C",
    "CONTROL_HORIZON",
    "COORDINATES",
    "D",
    "DISTURBANCE",
    "DT",
    "HORIZON",
    "MechanicalBlocks",
    "RoundingStudy",
    "SCENARIOS",
    "Scenario",
    "TORQUE_LIMIT",
    "TORQUE_RATE_LIMIT",
    "controller",
    "implied_inertia",
    "implied_stiffness",
    "joint_coordinate_transform",
    "mechanical_blocks",
    "paper_model",
    "printed_resolution",
    "relative_asymmetry",
    "rounding_study",
    "run",
    "steady_state_error",
]
