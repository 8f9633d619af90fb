"""Checks for the exercises of chapter 5 (velocity kinematics, statics, singularities).

* :func:`check_jacobian_fd` -- a finite-difference Jacobian of ``fk``;
* :func:`check_holding_torque` -- the joint torques that hold a payload, ``tau = J^T f``;
* :func:`check_platform_speed` -- the fastest platform speed when every motor may
  turn at a given speed.

Every check draws its test poses from the robot's workspace
(:func:`~deltalib.kinematics.sample_workspace`), so it works for any preset.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..kinematics import jacobian, sample_workspace
from ..robot import DeltaRobot
from ._common import array_or_none, call_student, close, compare, fail, resolve_robot, succeed

__all__ = ["check_holding_torque", "check_jacobian_fd", "check_platform_speed"]


def _test_poses(robot: DeltaRobot, n: int, seed: int) -> NDArray[np.float64]:
    _, theta = sample_workspace(robot, n, seed=seed)
    return theta


def _deg(theta: NDArray[np.float64]) -> str:
    return np.array2string(np.degrees(theta), precision=1) + " deg"


def check_jacobian_fd(func: Callable[[DeltaRobot, NDArray[np.float64]], ArrayLike],
                      robot: DeltaRobot | None = None) -> bool:
    """Check a finite-difference Jacobian of the forward kinematics.

    The student's ``func(robot, theta)`` must return the (3, 3) matrix ``J`` with
    ``p_dot = J @ theta_dot``: column ``j`` is the derivative of ``fk(robot, theta)``
    with respect to ``theta[j]``, in m/rad. It is compared with
    :func:`deltalib.kinematics.jacobian` at a few poses from the workspace, to an
    absolute tolerance of 1e-6 m/rad (central differences with a step of 1e-6 to
    1e-3 rad pass; one-sided differences pass only with a small step).

    Parameters
    ----------
    func : callable
        ``func(robot, theta) -> array of shape (3, 3)``.
    robot : DeltaRobot or str, optional
        The robot to test on (default: the book's default robot).

    Returns
    -------
    bool
        True if the Jacobian agrees at every test pose; otherwise False, after
        printing what differs, at which pose, and a hint.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    for theta in _test_poses(robot, 4, seed=5):
        ok, got = call_student(func, robot, theta.copy(), what="your Jacobian function")
        if not ok:
            return False
        expected = jacobian(robot, theta)
        g = array_or_none(got)
        at = f"at theta = {_deg(theta)}"
        if g is not None and g.shape == (3, 3) and np.all(np.isfinite(g)):
            if np.allclose(g, expected, atol=1e-6, rtol=1e-5):
                continue
            err = float(np.max(np.abs(g - expected)))
            if close(g, expected.T, rtol=1e-3):
                hint = ("your matrix is the transpose of J: column j must hold "
                        "d p / d theta_j, e.g. J[:, j] = (fk(theta + h e_j) - "
                        "fk(theta - h e_j)) / (2 h)")
            elif close(g, -expected, rtol=1e-3):
                hint = ("your matrix has the wrong sign: divide fk(theta + h e_j) - "
                        "fk(theta - h e_j) by +2 h (the plus step comes first)")
            elif close(g, expected * math.pi / 180, rtol=1e-3):
                hint = ("your matrix is in m per degree: theta and the step h are in "
                        "radians, so do not convert")
            elif close(g, expected * 1e3, rtol=1e-3):
                hint = "your matrix is in mm/rad: fk returns metres, keep J in m/rad"
            elif close(g, expected, rtol=2e-2):
                hint = (f"you are close (largest error {err:.2g} m/rad) but not accurate "
                        "enough: use central differences (fk(theta + h e_j) - fk(theta - "
                        "h e_j)) / (2 h), whose error shrinks like h**2, with h about "
                        "1e-6 to 1e-4 rad")
            else:
                hint = ("perturb one joint at a time: theta_plus = theta.copy(); "
                        "theta_plus[j] += h, and divide the change of fk by the step")
            return fail(
                f"your Jacobian {at} is\n{np.array2string(g, precision=5)}\nbut J is\n"
                f"{np.array2string(expected, precision=5)} (m/rad; largest difference "
                f"{err:.3g})",
                hint,
            )
        return compare(got, expected, name="your Jacobian", at=at, atol=1e-6,
                       hint="return a numpy array of shape (3, 3): "
                            "one column per joint, one row per coordinate x, y, z")
    return succeed("your finite-difference Jacobian agrees with deltalib's J = J_x^-1 J_theta "
                   "at 4 poses of the workspace (to 1e-6 m/rad).")


def _holding(robot: DeltaRobot, theta: NDArray[np.float64], mass: float) -> NDArray[np.float64]:
    force = np.array([0.0, 0.0, mass * robot.gravity])  # the platform pushes up
    return jacobian(robot, theta).T @ force


def check_holding_torque(
    func: Callable[[DeltaRobot, NDArray[np.float64], float], ArrayLike],
    robot: DeltaRobot | None = None,
) -> bool:
    """Check the joint torques that hold a payload still, ``tau = J^T f``.

    The student's ``func(robot, theta, mass)`` must return the three joint torques
    (N m, shape (3,)) that the motors apply, in addition to what they need for the
    robot's own weight, to hold a payload of ``mass`` kg still at the pose ``theta``.
    The motors must make the platform push *up* on the payload with
    ``f = (0, 0, mass * robot.gravity)``, so ``tau = J^T f``.

    Parameters
    ----------
    func : callable
        ``func(robot, theta, mass) -> array of shape (3,)``, in N m.
    robot : DeltaRobot or str, optional
        The robot to test on (default: the book's default robot).

    Returns
    -------
    bool
        True if the torques agree at every tested pose and mass; otherwise False,
        after printing what differs, for which input, and a hint.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    poses = _test_poses(robot, 3, seed=11)
    for theta, mass in zip(poses, (0.5, 2.0, 1.25), strict=True):
        ok, got = call_student(func, robot, theta.copy(), mass, what="your torque function")
        if not ok:
            return False
        expected = _holding(robot, theta, mass)
        jac = jacobian(robot, theta)
        f_up = np.array([0.0, 0.0, mass * robot.gravity])
        g = array_or_none(got)
        at = f"at theta = {_deg(theta)} with a {mass} kg payload"
        if g is not None and g.shape == (3,) and np.all(np.isfinite(g)):
            if np.allclose(g, expected, atol=1e-9, rtol=1e-6):
                continue
            if close(g, -expected, rtol=1e-3):
                hint = ("the sign is reversed: the weight (0, 0, -m g) pulls the platform "
                        "down, so the motors must make it push up, f = (0, 0, +m g); "
                        "equivalently tau = -J^T (weight)")
            elif close(g, jac @ f_up, rtol=1e-3) or close(g, -(jac @ f_up), rtol=1e-3):
                hint = ("use the transpose: p_dot = J theta_dot maps joint speeds to "
                        "platform speeds, so forces map back with tau = J.T @ f")
            elif close(g, expected / mass, rtol=1e-3):
                hint = "multiply by the payload mass: f = (0, 0, mass * robot.gravity)"
            elif close(g, expected / robot.gravity, rtol=1e-3):
                hint = "f is a force in N: multiply the mass by robot.gravity"
            else:
                hint = ("build the force the platform must exert, f = (0, 0, mass * "
                        "robot.gravity), and map it to the joints with jacobian(robot, "
                        "theta).T @ f")
            return fail(
                f"your torques {at} are {np.array2string(g, precision=4)} N m, expected "
                f"{np.array2string(expected, precision=4)} N m",
                hint,
            )
        return compare(got, expected, name="your torque vector", at=at, unit=" N m",
                       hint="return a numpy array of shape (3,): one torque per joint, in N m")
    return succeed("tau = J^T f: the torques hold the payload at 3 poses of the workspace.")


def _fastest(robot: DeltaRobot, theta: NDArray[np.float64], omega: float) -> float:
    jac = jacobian(robot, theta)
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    return float(np.max(np.linalg.norm(corners @ jac.T, axis=1)) * omega)


def check_platform_speed(value: Any, robot: DeltaRobot | None = None,
                         theta: ArrayLike | None = None, omega: float = 1.0) -> bool:
    """Check the fastest platform speed when each motor may turn at up to ``omega``.

    With ``|theta_dot_i| <= omega`` for each motor independently, the joint speeds
    fill a cube; the platform speed ``|J theta_dot|`` is a convex function of them,
    so its largest value sits at one of the cube's 8 corners.

    Parameters
    ----------
    value : float
        The student's answer: the largest platform speed, in m/s.
    robot : DeltaRobot or str, optional
        The robot (default: the book's default robot).
    theta : array_like, shape (3,), optional
        The pose in rad (default: ``(0, 0, 0)``).
    omega : float, default 1.0
        The speed limit of each motor, in rad/s.

    Returns
    -------
    bool
        True if ``value`` agrees to 0.1 %; otherwise False, after printing what
        differs and a hint.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    theta = np.zeros(3) if theta is None else np.asarray(theta, dtype=float)
    expected = _fastest(robot, theta, omega)
    at = f"at theta = {_deg(theta)} with omega = {omega} rad/s"
    if value is None:
        return fail(f"your answer {at} is None: assign a number to the variable",
                    "compute it, e.g. with a loop over the 8 sign patterns of theta_dot")
    arr = array_or_none(value)
    if arr is None or arr.size != 1 or not np.all(np.isfinite(arr)):
        return fail(f"your answer {at} should be one finite number in m/s, got {value!r}",
                    "give the speed |p_dot| as a float, not the velocity vector")
    got = float(arr.reshape(()))
    if abs(got - expected) <= 1e-3 * expected:
        return succeed(f"the fastest platform speed {at} is {expected:.4g} m/s "
                       f"({1e3 * expected:.0f} mm/s).")
    jac = jacobian(robot, theta)
    column = omega * float(np.max(np.linalg.norm(jac, axis=0)))
    ball = omega * float(np.linalg.norm(jac, 2))
    if abs(got - 1e3 * expected) <= 1e-3 * 1e3 * expected:
        hint = "that is in mm/s: give the answer in m/s"
    elif abs(got - column) <= 1e-3 * column:
        hint = ("that is the speed when only one motor turns; all three may turn at once, "
                "each at +omega or -omega")
    elif abs(got - ball) <= 1e-3 * ball:
        hint = ("omega times the largest singular value is the fastest speed for "
                "|theta_dot| <= omega (a ball); here each motor is limited on its own (a "
                "cube): try the 8 corners theta_dot = omega * (+-1, +-1, +-1)")
    else:
        hint = ("p_dot = J @ theta_dot; try every theta_dot = omega * (+-1, +-1, +-1) and "
                "keep the largest np.linalg.norm(p_dot)")
    return fail(f"your answer {at} is {got:.4g} m/s, expected {expected:.4g} m/s", hint)
