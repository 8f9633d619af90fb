"""Checks for the exercises of chapter 7 (Linearisation).

* :func:`check_operating_torque`: the torque that holds a pose, by virtual work;
* :func:`check_state_matrix`: the linearised state matrix ``A = [[0, I], [K, 0]]``
  with ``K = -M^{-1} dGamma/dtheta``.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..dynamics import elbow_mass, gravity_stiffness, gravity_torque, mass_matrix, platform_mass
from ..kinematics import jacobian, sample_workspace
from ..linear import linearize
from ..robot import DeltaRobot
from ._common import array_or_none, call_student, close, compare, fail, resolve_robot, succeed

__all__ = ["check_operating_torque", "check_state_matrix"]


def _test_poses(robot: DeltaRobot) -> np.ndarray:
    return sample_workspace(robot, 40, seed=13)[1][[0, 13, 26]]


def _deg(theta: np.ndarray) -> str:
    return f"theta0 = {np.array2string(np.degrees(theta), precision=1)} deg"


def _torque_diagnosis(got: Any, robot: DeltaRobot, theta: np.ndarray, at: str) -> bool:
    """Compare a holding torque with Gamma(theta), naming the typical mistakes."""
    expected = gravity_torque(robot, theta)
    g = robot.gravity
    jac = jacobian(robot, theta)
    arm = -g * (robot.upper_arm_mass * robot.upper_arm_com * robot.upper_arm
                + elbow_mass(robot) * robot.upper_arm) * np.cos(theta)
    mp = platform_mass(robot)
    arr = array_or_none(got)
    if arr is not None and arr.shape == (3,) and np.all(arr == 0):
        return fail(f"tau0 {at} is zero",
                    "gravity pulls on the arms and the platform: the motors must push back")
    wrong = [
        (-expected, "has the wrong sign",
         "tau0 = Gamma(theta0) = dV/dtheta: with theta positive downwards the motors "
         "mostly push up, so tau0 is mostly negative"),
        (arm, "holds the arms but not the platform",
         "add the platform's weight mapped to the joints: m_p g J[2, :] (the z row of J)"),
        (mp * g * jac[2], "holds the platform but not the arms",
         "add each arm's own weight: -g (m_u c L + m_e L) cos theta_i"),
        (arm + mp * g * jac[:, 2], "uses the third column of J instead of its third row",
         "J^T f with f = m_p g e_z picks the z row of J: J[2, :]"),
        (arm + robot.moving_platform_mass * g * jac[2],
         "uses a platform mass without the forearms' share",
         "m_p = platform_mass + payload + 3 (1 - forearm_mass_split) forearm_mass"),
        (arm - mp * g * jac[2], "has the platform term with the wrong sign",
         "the platform's potential energy is +m_p g p_z (z up), so its torque is "
         "+m_p g dp_z/dtheta = +m_p g J[2, :]"),
        (np.degrees(expected), "looks like it was multiplied by 180/pi",
         "torques are in N m; keep angles in rad inside the computation"),
    ]
    if close(got, expected, rtol=1e-6):
        return True
    for candidate, what, hint in wrong:
        if close(got, candidate, rtol=1e-6):
            return fail(f"tau0 {at} {what}", hint)
    return compare(got, expected, name="tau0", at=at, unit=" N m", rtol=1e-6,
                   atol=1e-9 * max(1.0, float(np.abs(expected).max())),
                   hint="tau0_i = -g (m_u c L + m_e L) cos theta_i + m_p g J[2, i]")


def check_operating_torque(answer: Any, robot: DeltaRobot | None = None,
                           theta0: Any = None) -> bool:
    """Check the holding torque at an operating point, ``tau0 = Gamma(theta0)``.

    The answer is either a function ``answer(robot, theta) -> tau0`` (checked at a few
    poses of the workspace) or an array of three torques in N m for the pose
    ``theta0``. It is compared with :func:`deltalib.dynamics.gravity_torque` to 1e-6
    relative.

    Parameters
    ----------
    answer : callable or array_like, shape (3,)
        The student's function, or the student's torques in N m.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).
    theta0 : array_like, shape (3,), optional
        The operating pose in rad; needed when ``answer`` is an array.

    Returns
    -------
    bool
        True if the torques hold the robot still.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    if callable(answer):
        for theta in _test_poses(robot):
            ok, got = call_student(answer, robot, theta.copy(), what="your torque function")
            if not ok:
                return False
            if not _torque_diagnosis(got, robot, theta, f"at {_deg(theta)}"):
                return False
        return succeed("your function gives the torque that holds the robot at rest, at "
                       "every pose tested: tau0 = Gamma(theta0).")
    if theta0 is None:
        return fail("an array answer needs the pose: call check_operating_torque(tau0, robot, "
                    "theta0)", "pass theta0 (rad) as the third argument")
    th = array_or_none(theta0)
    if th is None or th.shape != (3,) or not np.all(np.isfinite(th)):
        return fail(f"theta0 should be three finite angles in rad, got {theta0!r}",
                    "pass the notebook's operating pose, e.g. op.theta")
    if answer is None:
        return fail("tau0 is None: give it a value (three torques in N m)",
                    "compute it with the formula above and assign it to tau0")
    try:
        gravity_torque(robot, th)
    except ValueError as exc:
        return fail(f"the pose theta0 is not valid: {exc}", "use a pose in the workspace")
    if not _torque_diagnosis(answer, robot, th, f"at {_deg(th)}"):
        return False
    return succeed(f"tau0 = {np.array2string(np.asarray(answer, dtype=float), precision=4)} "
                   "N m holds the robot still at this pose.")


def check_state_matrix(func: Callable[[DeltaRobot, np.ndarray], Any],
                       robot: DeltaRobot | None = None) -> bool:
    """Check a student's linearised state matrix ``A`` at rest.

    ``func(robot, theta0)`` must return the 6 x 6 matrix ``A = [[0, I], [K, 0]]`` with
    ``K = -M(theta0)^{-1} dGamma/dtheta(theta0)`` (``dGamma/dtheta`` may be computed
    by finite differences of :func:`deltalib.dynamics.gravity_torque`). It is
    compared with :func:`deltalib.linear.linearize` at a few poses, to 1e-5 relative.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta0) -> A``.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).

    Returns
    -------
    bool
        True if ``func`` agrees with ``linearize(robot, theta0).A`` at every pose.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    z, eye = np.zeros((3, 3)), np.eye(3)
    for theta in _test_poses(robot):
        ok, got = call_student(func, robot, theta.copy(), what="your state-matrix function")
        if not ok:
            return False
        at = f"at {_deg(theta)}"
        expected = linearize(robot, theta).A
        m = mass_matrix(robot, theta)
        dg = gravity_stiffness(robot, theta)
        minv = np.linalg.inv(m)
        arr = array_or_none(got)
        if arr is not None and arr.shape == (6, 6) and np.all(arr == 0):
            return fail(f"A {at} is all zeros",
                        "the top right block is the identity (d theta/dt = theta_dot) and the "
                        "bottom left block is K = -M^-1 dGamma/dtheta")
        wrong = [
            (np.block([[z, eye], [minv @ dg, z]]), "has K with the wrong sign",
             "M dthd/dt = tau - Gamma(theta): a larger Gamma pulls the acceleration down, "
             "so K = -M^-1 dGamma/dtheta"),
            (np.block([[z, eye], [-m @ dg, z]]), "multiplies by M instead of M^-1",
             "the acceleration is M^-1 (tau - Gamma): use np.linalg.solve(M, dGamma) or "
             "np.linalg.inv(M) @ dGamma"),
            (np.block([[z, eye], [-dg @ minv, z]]), "has the product in the wrong order",
             "K = -M^-1 @ dGamma (M^-1 on the left): matrix products do not commute"),
            (np.block([[z, eye], [-dg, z]]), "forgets the inverse mass matrix",
             "K = -M^-1 dGamma/dtheta: divide by the inertia"),
            (np.block([[eye, z], [z, -minv @ dg]]), "has the blocks in the wrong places",
             "order the state as [theta, theta_dot]: d theta/dt = theta_dot puts I in the "
             "top right block"),
            (np.block([[z, z], [-minv @ dg, z]]), "is missing the identity block",
             "the first three rows say d theta/dt = theta_dot: A[:3, 3:] = I"),
            (np.block([[-minv @ dg, z], [z, eye]]), "has the blocks in the wrong places",
             "A = [[0, I], [K, 0]] for the state [theta, theta_dot]"),
        ]
        if close(got, expected, rtol=1e-5):
            continue
        for candidate, what, hint in wrong:
            if close(got, candidate, rtol=1e-5):
                return fail(f"your A {at} {what}", hint)
        if not compare(got, expected, name="A", at=at, unit=" 1/s^2", rtol=1e-5,
                       atol=1e-5 * float(np.abs(expected).max()),
                       hint="A = np.block([[0, I], [K, 0]]) with K = -M^-1 dGamma/dtheta; "
                            "differentiate gravity_torque with central differences, "
                            "h = 1e-6 rad"):
            return False
    return succeed("your A has the structure [[0, I], [K, 0]] and agrees with "
                   "deltalib.linear.linearize at every pose tested.")
