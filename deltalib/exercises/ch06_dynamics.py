"""Checks for the exercises of chapter 6 (Dynamics).

* :func:`check_gravity_torque`: the gravity vector ``Gamma`` as the gradient of the
  potential energy, by central finite differences;
* :func:`check_mass_matrix`: the lumped-mass matrix ``M = I_a + m_p J^T J`` from the
  robot's parameters and the Jacobian.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..dynamics import (
    arm_inertia,
    elbow_mass,
    gravity_torque,
    mass_matrix,
    platform_mass,
)
from ..kinematics import jacobian, sample_workspace
from ..robot import DeltaRobot
from ._common import array_or_none, call_student, close, compare, fail, resolve_robot, succeed

__all__ = ["check_gravity_torque", "check_mass_matrix"]


def _test_poses(robot: DeltaRobot, n: int = 3) -> np.ndarray:
    """A few poses spread over the workspace (fixed seed, so messages are repeatable)."""
    return sample_workspace(robot, 40, seed=11)[1][:: 40 // n][:n]


def _deg(theta: np.ndarray) -> str:
    return f"theta = {np.array2string(np.degrees(theta), precision=1)} deg"


def check_gravity_torque(func: Callable[[DeltaRobot, np.ndarray], Any],
                         robot: DeltaRobot | None = None) -> bool:
    """Check a student's gravity vector ``Gamma(theta) = dV/dtheta``.

    ``func(robot, theta)`` must return the three joint torques in N m that hold the
    robot still at ``theta`` (shape (3,)), for example by central finite differences
    of :func:`deltalib.dynamics.potential_energy`. It is compared with
    :func:`deltalib.dynamics.gravity_torque` at a few poses of the workspace, for the
    robot given and for the same robot carrying a payload, to 1e-4 relative.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta) -> Gamma``.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).

    Returns
    -------
    bool
        True if ``func`` agrees with ``gravity_torque`` at every test pose.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    g = robot.gravity
    for rob in (robot, robot.with_payload(robot.payload + 0.5 * robot.platform_mass + 0.1)):
        for theta in _test_poses(rob):
            ok, got = call_student(func, rob, theta.copy(), what="your gravity function")
            if not ok:
                return False
            expected = gravity_torque(rob, theta)
            at = f"at {_deg(theta)}" + (f" with a payload of {rob.payload:.2f} kg"
                                        if rob.payload else "")
            arm = -g * (rob.upper_arm_mass * rob.upper_arm_com * rob.upper_arm
                        + elbow_mass(rob) * rob.upper_arm) * np.cos(theta)
            plat = platform_mass(rob) * g * jacobian(rob, theta)[2]
            if close(got, expected, rtol=1e-4):
                continue
            arr = array_or_none(got)
            if arr is not None and arr.shape == (3,) and np.all(arr == 0):
                return fail(f"Gamma {at} is zero",
                            "fill in the loop: grad[i] = (V(theta + h e_i) - V(theta - h e_i)) "
                            "/ (2 h) with V = potential_energy(robot, ...)")
            if close(got, -expected, rtol=1e-4):
                return fail(f"Gamma {at} has the wrong sign",
                            "Gamma = +dV/dtheta: the torque the motors apply to hold the "
                            "pose; check the order V(theta + h e_i) - V(theta - h e_i)")
            if close(got, arm, rtol=1e-4):
                return fail(f"Gamma {at} holds the arms but not the platform",
                            "the platform's weight counts too: differentiate the whole "
                            "potential_energy, or add m_p g J[2, :]")
            if close(got, plat, rtol=1e-4):
                return fail(f"Gamma {at} holds the platform but not the arms",
                            "the upper arms and elbows have weight too")
            if close(got, expected, rtol=3e-2):
                return fail(
                    f"Gamma {at} is {np.array2string(np.asarray(got, dtype=float), precision=5)}"
                    f" N m, close to but not within 1e-4 of "
                    f"{np.array2string(expected, precision=5)} N m",
                    "use central differences (theta + h e_i and theta - h e_i) with a small "
                    "step, h = 1e-6 rad")
            if not compare(got, expected, name="Gamma", at=at, unit=" N m", rtol=1e-4,
                           atol=1e-6 * max(1.0, float(np.abs(expected).max())),
                           hint="Gamma_i = dV/dtheta_i; perturb one joint angle at a time "
                                "and keep the others fixed"):
                return False
    return succeed("your Gamma(theta) is the gradient of the potential energy, with and "
                   "without payload. It is the torque that holds the robot still.")


def check_mass_matrix(func: Callable[[DeltaRobot, np.ndarray], Any],
                      robot: DeltaRobot | None = None) -> bool:
    """Check a student's lumped-mass matrix ``M(theta) = I_a + m_p J^T J``.

    ``func(robot, theta)`` must return the 3 x 3 mass matrix in kg m^2, built from the
    robot's parameters (arm inertia about the joint, motor inertia, elbow and
    platform point masses with the forearm split) and
    :func:`deltalib.kinematics.jacobian`. It is compared with
    :func:`deltalib.dynamics.mass_matrix` at a few poses, for the robot given and for
    the same robot with a payload, to 1e-8 relative.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta) -> M``.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).

    Returns
    -------
    bool
        True if ``func`` agrees with ``mass_matrix`` at every test pose.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    for rob in (robot, robot.with_payload(robot.payload + 0.5 * robot.platform_mass + 0.1)):
        for theta in _test_poses(rob):
            ok, got = call_student(func, rob, theta.copy(), what="your mass matrix function")
            if not ok:
                return False
            expected = mass_matrix(rob, theta)
            at = f"at {_deg(theta)}" + (f" with a payload of {rob.payload:.2f} kg"
                                        if rob.payload else "")
            jac = jacobian(rob, theta)
            ia = arm_inertia(rob) * np.eye(3)
            mp = platform_mass(rob)
            L = rob.upper_arm
            wrong = [
                (ia + mp * jac @ jac.T, "uses J J^T instead of J^T J",
                 "the platform's kinetic energy is 1/2 m_p |J thd|^2 = 1/2 thd^T (m_p J^T J) "
                 "thd"),
                (ia, "has only the arms' inertia", "add the platform's part m_p J^T J"),
                (mp * jac.T @ jac, "has only the platform's part",
                 "add the arms' inertia I_a on the diagonal"),
                (ia - rob.motor_inertia * np.eye(3) + mp * jac.T @ jac,
                 "misses the motor inertia",
                 "each arm's inertia is upper_arm_joint_inertia + motor_inertia + m_e L^2"),
                (ia - elbow_mass(rob) * L**2 * np.eye(3) + mp * jac.T @ jac,
                 "misses the elbow masses",
                 "the elbow point mass m_e = elbow_mass + forearm_mass_split * forearm_mass "
                 "sits at distance L from the joint: it adds m_e L^2"),
                (ia - rob.forearm_mass_split * rob.forearm_mass * L**2 * np.eye(3)
                 + mp * jac.T @ jac, "misses the forearms' share at the elbows",
                 "m_e = elbow_mass + forearm_mass_split * forearm_mass"),
                (ia + rob.moving_platform_mass * jac.T @ jac,
                 "uses a platform mass without the forearms' share",
                 "m_p = platform_mass + payload + 3 (1 - forearm_mass_split) forearm_mass"),
                (ia + (mp - rob.payload) * jac.T @ jac, "ignores the payload",
                 "m_p includes robot.payload (or use robot.moving_platform_mass)"),
            ]
            if close(got, expected, rtol=1e-8):
                continue
            for candidate, what, hint in wrong:
                if close(got, candidate, rtol=1e-8):
                    return fail(f"your M {at} {what}", hint)
            if not compare(got, expected, name="M", at=at, unit=" kg m^2", rtol=1e-8,
                           atol=1e-12,
                           hint="M = diag(I_arm + m_e L^2) + m_p J^T J with J = "
                                "jacobian(robot, theta); check each mass and inertia term"):
                return False
    return succeed("your mass matrix matches the lumped-mass model, with and without "
                   "payload.")
