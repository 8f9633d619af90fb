"""Checks for the exercises of chapter 13 (MPC on the nonlinear robot).

* :func:`check_gravity_feedforward`: the gravity-compensated torque
  ``tau = Gamma(y) + u_mpc``, checked at a few poses and then in a short closed loop
  on the nonlinear robot;
* :func:`check_holding_torque_payload`: the extra holding torque an unknown payload
  needs at a pose, ``m g J[2, :]`` (virtual work).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..dynamics import gravity_torque, nonlinear_plant
from ..kinematics import jacobian, sample_workspace
from ..robot import DeltaRobot
from ..robot_mpc import RobotMPC
from ..simulation import simulate
from ._common import array_or_none, call_student, close, compare, fail, resolve_robot, succeed

__all__ = ["check_gravity_feedforward", "check_holding_torque_payload"]


def _poses(robot: DeltaRobot) -> np.ndarray:
    return sample_workspace(robot, 30, seed=131)[1][[0, 10, 20]]


def _deg(theta: np.ndarray) -> str:
    return f"theta = {np.array2string(np.degrees(theta), precision=1)} deg"


# ------------------------------------------------------------------ gravity compensation
def check_gravity_feedforward(func: Callable[[DeltaRobot, np.ndarray, np.ndarray], Any],
                              robot: DeltaRobot | None = None) -> bool:
    """Check a gravity-compensated torque ``func(robot, y, u_mpc) -> Gamma(y) + u_mpc``.

    First at three poses of the workspace with a made-up MPC torque, compared with
    :func:`deltalib.dynamics.gravity_torque` to 1e-6 relative; then in a 0.3 s closed
    loop on the nonlinear robot, where the MPC's share comes from a gravity-compensated
    :class:`~deltalib.robot_mpc.RobotMPC` and the torque from ``func``: the joints must
    reach a 2-degree step to within 0.01 deg.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, y, u_mpc)``: measured angles ``y`` (rad),
        the MPC's torque ``u_mpc`` (N m), both shape (3,); returns the joint torques (N m).
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).

    Returns
    -------
    bool
        True if the torques are right and the loop tracks the step.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    rng = np.random.default_rng(13)
    theta0 = None
    for theta in _poses(robot):
        u_mpc = rng.uniform(-1.0, 1.0, 3)
        ok, got = call_student(func, robot, theta.copy(), u_mpc.copy(),
                               what="your torque function")
        if not ok:
            return False
        at = f"at {_deg(theta)} with u_mpc = {np.array2string(u_mpc, precision=3)} N m"
        gam = gravity_torque(robot, theta)
        expected = gam + u_mpc
        if close(got, expected, rtol=1e-6):
            continue
        if theta0 is None:
            from ..robot_mpc import design_pose

            theta0 = design_pose(robot)
        wrong = [
            (u_mpc, "is the MPC's torque alone",
             "add the gravity torque of the measured pose: gravity_torque(robot, y)"),
            (gam, "is the gravity torque alone",
             "add the MPC's share u_mpc: the MPC moves the robot, Gamma only holds it"),
            (u_mpc - gam, "subtracts the gravity torque",
             "Gamma(y) is the torque that holds the pose, so the motors must add it"),
            (gravity_torque(robot, theta0) + u_mpc, "uses the holding torque of the design "
             "pose, not of the measured one",
             "evaluate gravity_torque at y, the pose measured now"),
        ]
        for candidate, what, hint in wrong:
            if close(got, candidate, rtol=1e-6):
                return fail(f"the torque {at} {what}", hint)
        return compare(got, expected, name="the torque", at=at, unit=" N m", rtol=1e-6,
                       atol=1e-9, hint="tau = gravity_torque(robot, y) + u_mpc")

    # a short closed loop: the MPC's share from RobotMPC, the total from the student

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
                errors.append(f"at t = {inner.time - inner.dt:.2f} s it returned {tau!r}")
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
                    "after 0.3 s", "tau = gravity_torque(robot, y) + u_mpc at every step")
    return succeed("your torques compensate gravity at every pose tested, and in closed loop "
                   f"the robot reaches a 2-degree step to {err:.1e} deg in 0.3 s.")


# ------------------------------------------------------------------ payload
def _payload_diagnosis(got: Any, robot: DeltaRobot, theta: np.ndarray, payload: float,
                       at: str) -> bool:
    g = robot.gravity
    jac = jacobian(robot, theta)
    expected = payload * g * jac[2]
    if close(got, expected, rtol=1e-6):
        return True
    arr = array_or_none(got)
    if arr is not None and arr.shape == (3,) and np.all(arr == 0):
        return fail(f"the extra torque {at} is zero",
                    "the payload's weight m g pulls the platform down; map it to the joints "
                    "with J^T")
    wrong = [
        (-expected, "has the wrong sign",
         "the extra holding torque is +m g dp_z/dtheta = m g J[2, :] (z up, the same sign "
         "as the platform term of Gamma)"),
        (payload * g * jac[:, 2], "uses the third column of J instead of its third row",
         "J^T f with f = (0, 0, m g) picks the z row of J: J[2, :]"),
        (payload * jac[2], "forgets g",
         "the payload's weight is m g, in N: multiply by robot.gravity"),
        (gravity_torque(robot.with_payload(robot.payload + payload), theta),
         "is the whole holding torque with the payload",
         "subtract the holding torque without it: only the extra part is unknown to the MPC"),
        (np.degrees(expected), "looks like it was multiplied by 180/pi",
         "torques are in N m; keep angles in rad"),
    ]
    for candidate, what, hint in wrong:
        if close(got, candidate, rtol=1e-6):
            return fail(f"the extra torque {at} {what}", hint)
    return compare(got, expected, name="the extra torque", at=at, unit=" N m", rtol=1e-6,
                   atol=1e-9, hint="extra = m g J[2, :] with J = jacobian(robot, theta)")


def check_holding_torque_payload(answer: Any, robot: DeltaRobot | None = None,
                                 theta: Any = None, payload: float | None = None) -> bool:
    """Check the extra holding torque of an unknown payload, ``m g J[2, :]``.

    By virtual work a payload of mass ``m`` on the platform needs the extra joint torque
    ``J^T (0, 0, m g) = m g J[2, :]`` to be held still (``J`` the velocity Jacobian).
    The answer is either a function ``answer(robot, theta, m) -> (3,)`` (checked at a few
    poses and masses) or an array of three torques in N m for ``theta`` and ``payload``.
    It is compared with ``gravity_torque(robot.with_payload(m)) - gravity_torque(robot)``
    to 1e-6 relative.

    Parameters
    ----------
    answer : callable or array_like, shape (3,)
        The student's function or torques (N m).
    robot : DeltaRobot or str, optional
        The nominal robot (default: the book's default robot).
    theta : array_like, shape (3,), optional
        The pose in rad (needed for an array answer).
    payload : float, optional
        The payload in kg (needed for an array answer).

    Returns
    -------
    bool
        True if the extra torque is right.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    if callable(answer):
        for theta_k, m in zip(_poses(robot), (0.5, 1.0, 0.25), strict=True):
            ok, got = call_student(answer, robot, theta_k.copy(), m, what="your function")
            if not ok:
                return False
            if not _payload_diagnosis(got, robot, theta_k, m, f"at {_deg(theta_k)}, m = {m} kg"):
                return False
        return succeed("your function gives the extra holding torque m g J[2, :] of a payload "
                       "at every pose tested.")
    if theta is None or payload is None:
        return fail("an array answer needs the pose and the mass: call "
                    "check_holding_torque_payload(extra, robot, theta, payload)",
                    "pass theta (rad) and payload (kg) as well")
    th = array_or_none(theta)
    if th is None or th.shape != (3,) or not np.all(np.isfinite(th)):
        return fail(f"theta should be three finite angles in rad, got {theta!r}",
                    "pass the pose of the notebook, in rad")
    try:
        m = float(payload)
    except (TypeError, ValueError):
        return fail(f"payload should be a mass in kg, got {payload!r}", "e.g. payload=0.5")
    if not (np.isfinite(m) and m >= 0):
        return fail(f"payload should be a non-negative mass in kg, got {payload!r}",
                    "e.g. payload=0.5")
    if answer is None:
        return fail("the extra torque is None: give it a value (three torques in N m)",
                    "compute m g J[2, :] and assign it")
    try:
        jacobian(robot, th)
    except ValueError as exc:
        return fail(f"the pose theta is not valid: {exc}", "use a pose in the workspace")
    if not _payload_diagnosis(answer, robot, th, m, f"at {_deg(th)}, m = {m:g} kg"):
        return False
    value = np.array2string(np.asarray(answer, dtype=float), precision=4)
    return succeed(f"a {m:g} kg payload needs {value} N m more to be held at this pose.")
