"""Checks for the exercises of chapter 13 (MPC on the nonlinear robot).

* :func:`check_gravity_feedforward`: the gravity-compensated torque
  ``tau = Gamma(y) + u_mpc``, checked at a few poses and then in a short closed loop
  on the nonlinear robot;
* :func:`check_model_error`: the holding-torque error of the model linearised at the
  design pose, the disturbance the baseline's estimator has to learn;
* :func:`check_holding_torque_payload`: a function giving the extra holding torque an
  unknown payload needs at a pose (virtual work);
* :func:`check_double_integrator_choice`: a conceptual choice about the poles of the
  model the gravity-compensated MPC predicts with (feedback on each option).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none prints
the expected value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..dynamics import gravity_stiffness, gravity_torque, nonlinear_plant
from ..kinematics import jacobian, sample_workspace
from ..robot import DeltaRobot
from ..robot_mpc import RobotMPC, design_pose
from ..simulation import simulate
from ._common import (
    array_or_none,
    call_student,
    close,
    fail,
    grade_choice,
    miss_text,
    resolve_robot,
    succeed,
    tiered_hint,
)

__all__ = [
    "DOUBLE_INTEGRATOR_OPTIONS",
    "check_double_integrator_choice",
    "check_gravity_feedforward",
    "check_holding_torque_payload",
    "check_model_error",
]

_RTOL = 1e-6  # relative to the largest entry of the expected torques


def _poses(robot: DeltaRobot) -> np.ndarray:
    return sample_workspace(robot, 30, seed=131)[1][[0, 10, 20]]


def _deg(theta: np.ndarray) -> str:
    return f"theta = {np.array2string(np.degrees(theta), precision=1)} deg"


def _torque_shape(got: Any, name: str, at: str, hint: str) -> np.ndarray | None:
    """The answer as three finite torques, or None after a message (no expected value)."""
    if got is None:
        fail(f"{name} {at} is None: did you forget to return it?", hint)
        return None
    arr = array_or_none(got)
    if arr is None:
        fail(f"{name} {at} should be three numbers in N m, got {type(got).__name__} "
             f"{got!r:.60}", hint)
        return None
    if arr.shape != (3,):
        fail(f"{name} {at} has shape {arr.shape}, expected (3,): one torque per joint", hint)
        return None
    if not np.all(np.isfinite(arr)):
        fail(f"{name} {at} contains NaN or inf", hint)
        return None
    return arr


def _vector_miss(got: np.ndarray, expected: np.ndarray, unit: str = " N m") -> str:
    """Which joint is off most, in which direction and by about how much (1 digit)."""
    err = np.abs(got - expected)
    j = int(np.argmax(err))
    scale = float(np.max(np.abs(expected)))
    if scale > 0:
        side = "too high" if got[j] > expected[j] else "too low"
        size = 100 * err[j] / scale
        return (f"joint {j + 1} is {side} by about {size:.1g} % of the largest torque "
                f"(the check allows {100 * _RTOL:.2g} %)")
    return miss_text(float(got[j]), float(expected[j]), atol=1e-9, unit=unit)


# ------------------------------------------------------------------ gravity compensation
def _feedforward_loop(func: Callable[..., Any], robot: DeltaRobot,
                      general: str) -> bool | float:
    """The closed-loop part of :func:`check_gravity_feedforward`.

    A 0.3 s run on the nonlinear robot, the MPC's share from RobotMPC and the total
    torque from the student's ``func``. Returns False (after the message) or the
    final error in deg.
    """
    inner = RobotMPC(robot, "gravity", dt=0.01, horizon=20)
    errors: list[str] = []

    class _Student:
        dt, horizon, nu, ny = inner.dt, inner.horizon, 3, 3
        u_min, u_max, du_max = inner.u_min, inner.u_max, inner.du_max

        def reset(self) -> None:
            inner.reset()

        def step(self, y: np.ndarray, r: np.ndarray) -> np.ndarray:
            v = inner.step(y, r) - inner.last_feedforward
            ok, tau = call_student(func, robot, np.array(y), v, what="your torque function")
            arr = array_or_none(tau) if ok else None
            if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)):
                errors.append(f"at t = {inner.time - inner.dt:.2f} s it returned "
                              f"{tau!r:.60}")
                return np.clip(gravity_torque(robot, y) + v, self.u_min, self.u_max)
            return np.clip(arr, self.u_min, self.u_max)

    target = inner.theta0 + np.radians(2.0)
    try:
        res = simulate(nonlinear_plant(robot), _Student(), target, 0.3,
                       x0=np.r_[inner.theta0, np.zeros(3)], rtol=1e-6, atol=1e-9)
    except Exception as exc:  # noqa: BLE001 - any failure becomes feedback
        return fail(f"the closed loop with your function failed: {type(exc).__name__}: {exc}",
                    "make sure it returns three finite torques for any pose")
    if errors:
        return fail("in the closed loop your function " + errors[0],
                    "it must return three finite torques in N m for every measured pose")
    err = float(np.degrees(np.abs(res.y[-1] - target)).max())
    if err > 0.01:
        return fail(f"in the closed loop the joints end {err:.3g} deg from a 2-degree step "
                    "after 0.3 s (the check allows 0.01 deg)", general)
    return err


def check_gravity_feedforward(func: Callable[[DeltaRobot, np.ndarray, np.ndarray], Any],
                              robot: DeltaRobot | None = None, hint: int = 1) -> bool:
    """Check a gravity-compensated torque ``func(robot, y, u_mpc) -> Gamma(y) + u_mpc``.

    First at three poses of the workspace with a made-up MPC torque, compared with
    :func:`deltalib.dynamics.gravity_torque` to 1e-6 of the largest torque; then in a
    0.3 s closed loop on the nonlinear robot, where the MPC's share comes from a
    gravity-compensated :class:`~deltalib.robot_mpc.RobotMPC` and the torque from
    ``func``: the joints must reach a 2-degree step to within 0.01 deg.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, y, u_mpc)``: measured angles ``y`` (rad),
        the MPC's torque ``u_mpc`` (N m), both shape (3,); returns the joint torques (N m).
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the torques are right and the loop tracks the step.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    rng = np.random.default_rng(13)
    theta0 = design_pose(robot)
    general = tiered_hint((
        "the motors add the torque that holds the measured pose to the MPC's share",
        "use deltalib.dynamics.gravity_torque at the pose y measured now, and add u_mpc"),
        hint)
    for theta in _poses(robot):
        u_mpc = rng.uniform(-1.0, 1.0, 3)
        ok, got = call_student(func, robot, theta.copy(), u_mpc.copy(),
                               what="your torque function")
        if not ok:
            return False
        at = f"at {_deg(theta)} with u_mpc = {np.array2string(u_mpc, precision=3)} N m"
        arr = _torque_shape(got, "the torque", at, general)
        if arr is None:
            return False
        gam = gravity_torque(robot, theta)
        expected = gam + u_mpc
        if close(arr, expected, rtol=_RTOL):
            continue
        wrong = [
            (u_mpc, "is the MPC's torque alone",
             ("the holding torque of the measured pose is missing",
              "add gravity_torque(robot, y): the MPC predicts without gravity")),
            (gam, "is the gravity torque alone",
             ("the MPC's share is missing",
              "add u_mpc: the MPC moves the robot, the gravity torque only holds it")),
            (u_mpc - gam, "subtracts the gravity torque",
             ("look at the sign of the gravity term",
              "Gamma(y) is the torque that holds the pose, so the motors must add it")),
            (gravity_torque(robot, theta0) + u_mpc, "uses the holding torque of the design "
             "pose, not of the measured one",
             ("the pose that matters is the one measured now",
              "evaluate gravity_torque at y, not at design_pose(robot)")),
        ]
        for candidate, what, hints in wrong:
            if close(arr, candidate, rtol=_RTOL):
                return fail(f"the torque {at} {what}", tiered_hint(hints, hint))
        return fail(f"the torque {at} is not right: {_vector_miss(arr, expected)}", general)

    err = _feedforward_loop(func, robot, general)
    if err is False:
        return False
    return succeed("your torques compensate gravity at every pose tested, and in closed loop "
                   f"the robot reaches a 2-degree step to {err:.1e} deg in 0.3 s.")


# ------------------------------------------------------------------ model error
def _model_error(robot: DeltaRobot, theta0: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The reference of :func:`check_model_error`."""
    return (gravity_torque(robot, theta0) + gravity_stiffness(robot, theta0) @ (theta - theta0)
            - gravity_torque(robot, theta))


def _model_error_cases(robot: DeltaRobot) -> list[tuple[np.ndarray, np.ndarray]]:
    """(theta0, theta) pairs: the design pose against three poses, and one other pair."""
    theta0 = design_pose(robot)
    poses = _poses(robot)
    return [(theta0, p) for p in poses] + [(poses[0], poses[1])]


def check_model_error(func: Callable[..., Any], robot: DeltaRobot | None = None,
                      hint: int = 1) -> bool:
    r"""Check ``func(robot, theta0, theta)``, the linear model's holding-torque error.

    The model linearised at ``theta0`` believes that
    :math:`\Gamma(\theta_0) + \partial\Gamma/\partial\theta(\theta_0)(\theta - \theta_0)`
    holds the robot at ``theta``; the expected answer is that minus the true holding
    torque :math:`\Gamma(\theta)` (the chapter's ``eq-nl-model-error``), compared to 1e-6
    of its largest entry at the design pose against three poses of the workspace and
    at one pair of other poses (so an answer that ignores ``theta0`` fails).

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta0, theta) -> (3,)`` in N m, with the
        angles in rad.
    robot : DeltaRobot or str, optional
        The robot (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the error is right at every pair of poses.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    general = tiered_hint((
        "the model's holding torque is the tangent of Gamma at theta0, evaluated at theta",
        "Gamma(theta0) plus the gravity stiffness at theta0 times the step theta - theta0, "
        "minus the true Gamma(theta)"), hint)
    for theta0, theta in _model_error_cases(robot):
        ok, got = call_student(func, robot, theta0.copy(), theta.copy(), what="your function")
        if not ok:
            return False
        at = (f"for theta0 = {np.array2string(np.degrees(theta0), precision=1)} deg and "
              f"{_deg(theta)}")
        arr = _torque_shape(got, "the model error", at, general)
        if arr is None:
            return False
        expected = _model_error(robot, theta0, theta)
        if close(arr, expected, rtol=_RTOL):
            continue
        g0, g = gravity_torque(robot, theta0), gravity_torque(robot, theta)
        k0, k = gravity_stiffness(robot, theta0), gravity_stiffness(robot, theta)
        step = theta - theta0
        wrong = [
            (-expected, "has the wrong sign",
             ("it is the model's holding torque minus the true one",
              "model minus truth: Gamma(theta0) + (its stiffness at theta0) (theta - theta0) "
              "- Gamma(theta)")),
            (g0 - g, "leaves out the gravity stiffness",
             ("the linear model also knows how the holding torque changes near theta0",
              "add gravity_stiffness(robot, theta0) @ (theta - theta0)")),
            (k0 @ step - g, "leaves out the holding torque of theta0",
             ("the linear model is an expansion around Gamma(theta0)",
              "the model's torque starts from gravity_torque(robot, theta0)")),
            (g0 + k @ step - g, "uses the stiffness at theta, not at theta0",
             ("the model was linearised once, at theta0",
              "evaluate gravity_stiffness at theta0")),
            (g0 + k0 @ np.degrees(step) - g, "uses the step in degrees",
             ("the stiffness is in N m per rad", "keep theta - theta0 in rad")),
        ]
        for candidate, what, hints in wrong:
            if close(arr, candidate, rtol=_RTOL):
                return fail(f"the model error {at} {what}", tiered_hint(hints, hint))
        return fail(f"the model error {at} is not right: {_vector_miss(arr, expected)}",
                    general)
    return succeed("your function gives the linear model's holding-torque error, the "
                   "disturbance the baseline's estimator has to learn, at every pair of poses.")


# ------------------------------------------------------------------ payload
def _payload_diagnosis(got: Any, robot: DeltaRobot, theta: np.ndarray, payload: float,
                       at: str, hint: int) -> bool:
    general = tiered_hint((
        "map the payload's weight on the platform to the joints by virtual work",
        "the torques are J^T f for the platform force f = (0, 0, m g), with J = "
        "jacobian(robot, theta)"), hint)
    arr = _torque_shape(got, "the extra torque", at, general)
    if arr is None:
        return False
    g = robot.gravity
    jac = jacobian(robot, theta)
    expected = payload * g * jac[2]
    if close(arr, expected, rtol=_RTOL):
        return True
    if np.all(arr == 0):
        return fail(f"the extra torque {at} is zero", general)
    wrong = [
        (-expected, "has the wrong sign",
         ("compare it with gravity_torque: the extra torque has the sign of the platform's "
          "share of the holding torque",
          "z points up: the torque that holds the weight is +m g dp_z/dtheta")),
        (payload * g * jac[:, 2], "uses a column of J where a row belongs",
         ("J^T f picks the part of J that multiplies the z component",
          "J maps joint rates to platform velocity, so dp_z/dtheta is a row of J")),
        (payload * jac[2], "is too small by the factor g",
         ("the payload's weight is a force in N",
          "multiply the mass by robot.gravity")),
        (gravity_torque(robot.with_payload(robot.payload + payload), theta),
         "is the whole holding torque with the payload",
         ("only the extra part is unknown to the MPC",
          "subtract the holding torque of the robot without the payload")),
        (np.degrees(expected), "looks like it was multiplied by 180/pi",
         ("torques are in N m", "keep angles in rad and do not convert the result")),
    ]
    for candidate, what, hints in wrong:
        if close(arr, candidate, rtol=_RTOL):
            return fail(f"the extra torque {at} {what}", tiered_hint(hints, hint))
    return fail(f"the extra torque {at} is not right: {_vector_miss(arr, expected)}",
                general)


def _payload_cases(robot: DeltaRobot) -> list[tuple[np.ndarray, float]]:
    return list(zip(_poses(robot), (0.5, 1.0, 0.25), strict=True))


def check_holding_torque_payload(func: Callable[..., Any], robot: DeltaRobot | None = None,
                                 hint: int = 1) -> bool:
    """Check ``func(robot, theta, m)``: the extra holding torque of an unknown payload.

    By virtual work a payload of mass ``m`` on the platform needs the extra joint torque
    ``J^T (0, 0, m g)`` to be held still (``J`` the velocity Jacobian). The answer is a
    function, evaluated at three poses and masses and compared with
    ``gravity_torque(robot.with_payload(m)) - gravity_torque(robot)`` to 1e-6 of the
    largest torque; a fixed array is refused (it would be right at one pose only).

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta, m) -> (3,)``: the pose in rad, the
        mass in kg, the torques in N m.
    robot : DeltaRobot or str, optional
        The nominal robot (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the extra torque is right at every pose tested.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    if not callable(func) and array_or_none(func) is not None:
        return fail("give a function my_extra_torque(robot, theta, m), not its value: the "
                    "check evaluates it at other poses and masses",
                    "wrap your computation in def my_extra_torque(robot, theta, m): ...")
    for theta_k, m in _payload_cases(robot):
        ok, got = call_student(func, robot, theta_k.copy(), m, what="your function")
        if not ok:
            return False
        if not _payload_diagnosis(got, robot, theta_k, m, f"at {_deg(theta_k)}, m = {m} kg",
                                  hint):
            return False
    return succeed("your function gives the extra holding torque of a payload at every pose "
                   "and mass tested.")


# ------------------------------------------------------------------ choice
#: The options of :func:`check_double_integrator_choice`: what the poles of the
#: gravity-compensated MPC's model, the sampled double integrator, are.
DOUBLE_INTEGRATOR_OPTIONS: dict[str, str] = {
    "a": "It has no unstable poles: all its poles are at z = 1, on the unit circle, so "
         "its free motion stays bounded, like a stable system's.",
    "b": "Its poles are all at z = 1, two per joint, in Jordan blocks of size 2: it is "
         "not stable, not even marginally (from a nonzero speed the angle drifts without "
         "bound, a constant torque makes it grow like t^2), but its responses grow like "
         "powers of t, not exponentially.",
    "c": "It keeps the unstable poles of the linearised robot, because the mass matrix "
         "M0 is the same as in equation (15).",
    "d": "Its poles are inside the unit circle, because the friction of the robot damps "
         "every motion.",
}

_DOUBLE_INTEGRATOR_FEEDBACK = {
    "a": ("poles on the unit circle are not enough when they repeat: a repeated pole at "
          "z = 1 with a Jordan block gives responses that grow with time",
          "compute A^k for A = [[1, dt], [0, 1]]: its top-right entry is k dt, which grows "
          "without bound"),
    "c": ("the unstable poles of equation (15) come from the gravity stiffness, and "
          "gravity compensation removes gravity from what the MPC sees",
          "the double integrator M0 theta'' = v has no stiffness term at all"),
    "d": ("the model M0 theta'' = v has no damping term, and the book's robot model has "
          "no friction",
          "write the sampled model for one joint and compute its eigenvalues"),
}


def check_double_integrator_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`DOUBLE_INTEGRATOR_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right letter.
    """
    return grade_choice(
        answer, DOUBLE_INTEGRATOR_OPTIONS, "b", _DOUBLE_INTEGRATOR_FEEDBACK, hint=hint,
        success="the sampled double integrator has repeated poles at z = 1 in Jordan blocks: "
                "it is unstable, but only polynomially (responses grow like powers of t); "
                "there is no exponentially unstable pole for the MPC to fight.",
        first_hint="think of what a constant torque, or an initial speed, does to the angle "
                   "of a frictionless mass")
