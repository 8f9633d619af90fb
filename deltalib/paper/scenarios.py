"""The controller and the three test scenarios of the paper's section 4 (Figures 4-6).

The paper gives the model (its equation (15), :func:`deltalib.paper.paper_model`), says
that the controller is the MPC Toolbox's linear MPC (Bemporad et al., 2000) and shows
three runs; it gives no sample time, horizons, weights or limits. :func:`controller`
holds our choices (justified in its docstring), :func:`run` makes the runs, and
:func:`steady_state_error` measures them.

:mod:`deltalib.paper` re-exports everything here; this module imports the model from
:mod:`deltalib.paper.model` (no cycle).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..mpc import LinearMPC
from ..simulation import SimulationResult, simulate
from .model import paper_model

__all__ = [
    "DT",
    "HORIZON",
    "CONTROL_HORIZON",
    "TORQUE_LIMIT",
    "TORQUE_RATE_LIMIT",
    "DISTURBANCE",
    "SCENARIOS",
    "Scenario",
    "controller",
    "run",
    "steady_state_error",
]

#: Sample time in s (see :func:`controller`).
DT = 0.05
#: Prediction horizon p (samples), the Toolbox default: 0.5 s.
HORIZON = 10
#: Control horizon m (moves), the Toolbox default.
CONTROL_HORIZON = 2
#: Torque limit ``abs(tau_i) <= TORQUE_LIMIT`` in N m.
TORQUE_LIMIT = 2.5
#: Torque rate limit ``abs(tau_i(k) - tau_i(k-1)) <= TORQUE_RATE_LIMIT`` in N m per sample.
TORQUE_RATE_LIMIT = 1.5
#: A constant unmodelled input disturbance for the tests, in N m (a few tenths).
DISTURBANCE = np.array([0.3, -0.2, 0.25])


@dataclass(frozen=True)
class Scenario:
    """A piecewise-constant joint-angle reference (degrees).

    Attributes
    ----------
    name : str
        ``"fig4"``, ``"fig5"`` or ``"fig6"``.
    description : str
        What the paper shows.
    times : tuple of float
        Switching times in s, the first 0.
    values : ndarray, shape (len(times), 3)
        The reference in degrees from each switching time on.
    duration : float
        Length of the run in s.
    """

    name: str
    description: str
    times: tuple[float, ...]
    values: NDArray[np.float64]
    duration: float

    def reference(self, t: float) -> NDArray[np.float64]:
        """The reference at time ``t`` (s), shape (3,), in degrees."""
        i = int(np.searchsorted(np.asarray(self.times), t + 1e-12, side="right")) - 1
        return self.values[max(i, 0)].copy()

    @property
    def constant(self) -> bool:
        """True if the reference never changes."""
        return len(self.times) == 1

    def segments(self) -> list[tuple[float, float]]:
        """The (start, end) times in s of the constant stretches."""
        ends = list(self.times[1:]) + [self.duration]
        return list(zip(self.times, ends, strict=True))


_SEQUENCE = np.array([10.0, 0.0, -20.0, 0.0])

SCENARIOS: dict[str, Scenario] = {
    "fig4": Scenario(
        "fig4", "Figure 4: all three joints to 10 deg.", (0.0,),
        np.array([[10.0, 10.0, 10.0]]), 3.0,
    ),
    "fig5": Scenario(
        "fig5", "Figure 5: all three joints to -20 deg.", (0.0,),
        np.array([[-20.0, -20.0, -20.0]]), 3.0,
    ),
    "fig6": Scenario(
        "fig6",
        "Figure 6: different, fast-changing angles: each joint runs through the printed"
        " sequence 10, 0, -20, 0 deg, joint 2 one step and joint 3 two steps ahead in the"
        " (cyclic) sequence, switching every 1.5 s.",
        (0.0, 1.5, 3.0, 4.5),
        np.column_stack([np.roll(_SEQUENCE, -k) for k in range(3)]),
        6.0,
    ),
}


def controller(**overrides: Any) -> LinearMPC:
    """The linear MPC that reproduces the paper's Figures 4-6 on ``paper_model()``.

    The paper names the MPC Toolbox controller (Bemporad et al., 2000) and gives none
    of its settings. We keep the Toolbox's defaults wherever they work and say why we
    change the rest (``deltalib/paper/scenarios.py`` holds the numbers as constants):

    * **Sample time** ``dt = 0.05`` s (:data:`DT`), which the Toolbox cannot default.
      The model has open-loop poles at ``+-3.41 rad/s`` (time constant 0.29 s) and
      undamped pairs at ``+-1.49j`` and ``+-1.46j`` rad/s; 0.05 s is about a sixth of
      the unstable time constant, and the joints settle (2 % band) in about 0.5 s,
      i.e. 10 samples.
    * **Horizons** ``p = 10`` (0.5 s, :data:`HORIZON`) and ``m = 2``
      (:data:`CONTROL_HORIZON`): the Toolbox defaults. A longer horizon slows the
      response: with ``p = 20`` the joints settle in about 1.05 s, but the last
      hundredths of a degree take more than 2 s, too slow for Figure 6's changes.
    * **Weights**: the Toolbox defaults, output 1 (per deg), rate 0.1 (per N m),
      input 0.
    * **Torque limits** ``|tau_i| <= 2.5 N m`` (:data:`TORQUE_LIMIT`) and
      ``|tau_i(k) - tau_i(k-1)| <= 1.5 N m`` per sample, i.e. 30 N m/s
      (:data:`TORQUE_RATE_LIMIT`). The paper gives no actuator data. In this model
      holding the scenarios' poses needs at most 0.15 N m and the test disturbance is
      0.3 N m, so 2.5 N m is ample for holding; without limits the 20 deg steps of Figure 5 ask
      for 3.6 N m and 4.8 N m per sample in the first samples. With our limits the rate
      limit binds for a few samples at each large step (Figures 5 and 6) and shapes
      the start of the response; the torque never exceeds 1.9 N m.
    * **Disturbance model** ``"input"``: one integrator per joint torque (equation
      (16) with ``B_d = B_U``, (17) with ``A_bar = B_bar = C_bar = I``), instead of the Toolbox's
      default output integrators (``disturbance_model="output"``). With output
      integrators the estimate of a constant torque disturbance converges with time
      constants of about 20 s (estimator poles at ``|z| = 0.9975``: the model's
      undamped modes near ``z = 1`` are hard to tell from an output offset); under
      :data:`DISTURBANCE` the Figure 4 error is still 1.8 deg after 3 s and 0.17 deg
      after 20 s. With input integrators it is below 1e-4 deg after 1.5 s. Without a
      disturbance both models give the same tracking.

    Parameters
    ----------
    **overrides
        Keyword arguments passed to :class:`~deltalib.mpc.LinearMPC` instead of ours
        (e.g. ``horizon=10``, ``disturbance_model="output"``, ``backend="cvxpy"``).

    Returns
    -------
    LinearMPC
    """
    settings: dict[str, Any] = {
        "dt": DT,
        "horizon": HORIZON,
        "control_horizon": CONTROL_HORIZON,
        "output_weight": 1.0,
        "rate_weight": 0.1,
        "input_weight": 0.0,
        "u_min": -TORQUE_LIMIT,
        "u_max": TORQUE_LIMIT,
        "du_max": TORQUE_RATE_LIMIT,
        "disturbance_model": "input",
    }
    settings.update(overrides)
    model = settings.pop("model", None) or paper_model()
    return LinearMPC(model, **settings)


def _scenario(scenario: str | Scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if scenario not in SCENARIOS:
        raise ValueError(
            f"unknown scenario {scenario!r}; choose one of {', '.join(SCENARIOS)}"
        )
    return SCENARIOS[scenario]


def run(
    scenario: str | Scenario,
    backend: str = "qp",
    input_disturbance: ArrayLike | Callable[[float], ArrayLike] | None = None,
    *,
    preview: bool = False,
    duration: float | None = None,
    **overrides: Any,
) -> SimulationResult:
    """Re-make one of the paper's runs: :func:`controller` on ``paper_model()``.

    Parameters
    ----------
    scenario : {"fig4", "fig5", "fig6"} or Scenario
        ``"fig4"``: [10, 10, 10] deg; ``"fig5"``: [-20, -20, -20] deg; ``"fig6"``: the
        paper prints "[10, 0, -20, 0] deg for the three angles"; we read it as a
        piecewise-constant sequence 10 -> 0 -> -20 -> 0 deg switching every 1.5 s, with
        each joint at a different point of the (cyclic) sequence, so that at every
        moment the three joints have different references that all change at once
        (see :data:`SCENARIOS`).
    backend : {"qp", "cvxpy"}, default "qp"
        The controller's QP backend.
    input_disturbance : array_like (3,) or callable, optional
        Torque added to the plant input in N m, unknown to the controller (e.g.
        :data:`DISTURBANCE`).
    preview : bool, default False
        Let the controller see the future reference (the Toolbox's ``sim`` does not by
        default, and the paper does not say).
    duration : float, optional
        Length of the run in s (default: the scenario's).
    **overrides
        Passed to :func:`controller`.

    Returns
    -------
    SimulationResult
        Angles ``y`` and references ``r`` in deg, torques ``u`` in N m.
    """
    sc = _scenario(scenario)
    ctrl = controller(backend=backend, **overrides)
    reference = sc.values[0] if sc.constant else sc.reference
    return simulate(
        paper_model(), ctrl, reference, sc.duration if duration is None else duration,
        input_disturbance=input_disturbance, preview=preview, output_unit="deg",
        input_unit="N m",
    )


def steady_state_error(
    result: SimulationResult, scenario: str | Scenario, window: float = 0.25
) -> float:
    """Largest ``abs(y - r)`` (deg) over the last ``window`` s of each constant stretch.

    Parameters
    ----------
    result : SimulationResult
        A run of ``scenario``.
    scenario : str or Scenario
        The scenario, for its switching times.
    window : float, default 0.25
        Length in s of the end of each stretch that counts as steady state.

    Returns
    -------
    float
        The largest absolute error over those samples and all joints, in deg.
    """
    sc = _scenario(scenario)
    err = np.abs(result.y - result.r)
    worst = 0.0
    for start, end in sc.segments():
        end = min(end, result.t[-1] + 1e-9)
        mask = (result.t >= end - window - 1e-9) & (result.t < end - 1e-9)
        if end >= result.t[-1]:
            mask |= np.isclose(result.t, result.t[-1])
        mask &= result.t >= start
        if mask.any():
            worst = max(worst, float(err[mask].max()))
    return worst
