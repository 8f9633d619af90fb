"""Checks for the exercises of chapter 6 (Dynamics).

* :func:`check_gravity_torque`: the gravity vector ``Gamma`` as the gradient of the
  potential energy, by central finite differences;
* :func:`check_mass_matrix`: the lumped-mass matrix ``M = I_a + m_p J^T J`` from the
  robot's parameters and the Jacobian;
* :func:`check_rod_energy`: the kinetic energy of a uniform rod from the velocities of
  its ends, against which the lumped forearm is judged;
* :func:`check_move_time_choice`: a prediction, how the three parts of the torque of
  a motion change when the motion is made twice as fast (feedback on each option).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none
prints the expected value. ``hint=2`` gives a more detailed hint than ``hint=1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..dynamics import (
    arm_inertia,
    elbow_mass,
    gravity_torque,
    mass_matrix,
    platform_mass,
)
from ..kinematics import jacobian, sample_workspace
from ..robot import DeltaRobot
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
    "MOVE_TIME_OPTIONS",
    "check_gravity_torque",
    "check_mass_matrix",
    "check_move_time_choice",
    "check_rod_energy",
]


def _test_poses(robot: DeltaRobot, n: int = 3) -> np.ndarray:
    """A few poses spread over the workspace (fixed seed, so messages are repeatable)."""
    return sample_workspace(robot, 40, seed=11)[1][:: 40 // n][:n]


def _deg(theta: np.ndarray) -> str:
    return f"theta = {np.array2string(np.degrees(theta), precision=1)} deg"


def _robots(robot: DeltaRobot) -> tuple[DeltaRobot, DeltaRobot]:
    """The robot, and the same robot carrying a payload."""
    return robot, robot.with_payload(robot.payload + 0.5 * robot.platform_mass + 0.1)


def _where(rob: DeltaRobot, theta: np.ndarray) -> str:
    return f"at {_deg(theta)}" + (f" with a payload of {rob.payload:.2f} kg"
                                  if rob.payload else "")


def _form_problem(got: Any, shape: tuple[int, ...], name: str, at: str) -> str | None:
    """What is wrong with the form of an answer (None, not numbers, shape), or None."""
    if got is None:
        return f"{name} {at} is None: did you forget to return it?"
    g = array_or_none(got)
    if g is None:
        return f"{name} {at} should be numbers, got {type(got).__name__}"
    if g.shape != shape:
        return f"{name} {at} has shape {g.shape}, expected {shape}"
    if not np.all(np.isfinite(g)):
        return f"{name} {at} contains NaN or inf"
    return None


# ------------------------------------------------------------------ gravity
def check_gravity_torque(func: Callable[[DeltaRobot, np.ndarray], Any],
                         robot: DeltaRobot | None = None, hint: int = 1) -> bool:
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
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with ``gravity_torque`` at every test pose.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    for rob in _robots(robot):
        g = rob.gravity
        for theta in _test_poses(rob):
            ok, got = call_student(func, rob, theta.copy(), what="your gravity function")
            if not ok:
                return False
            at = _where(rob, theta)
            problem = _form_problem(got, (3,), "Gamma", at)
            if problem:
                return fail(problem, tiered_hint((
                    "return a numpy array of three torques in N m",
                    "one entry per joint: the derivative of V with respect to theta_i"), hint))
            expected = gravity_torque(rob, theta)
            if close(got, expected, rtol=1e-4):
                continue
            arr = np.asarray(got, dtype=float)
            arm = -g * (rob.upper_arm_mass * rob.upper_arm_com * rob.upper_arm
                        + elbow_mass(rob) * rob.upper_arm) * np.cos(theta)
            plat = platform_mass(rob) * g * jacobian(rob, theta)[2]
            if np.all(arr == 0):
                return fail(f"Gamma {at} is zero", tiered_hint((
                    "fill in the loop: one central difference of the potential energy "
                    "per joint",
                    "entry i is V at theta + h e_i minus V at theta - h e_i, over the total "
                    "step"), hint))
            if close(got, -expected, rtol=1e-4):
                return fail(f"Gamma {at} has the wrong sign", tiered_hint((
                    "Gamma is +dV/dtheta",
                    "the plus step comes first in the difference"), hint))
            if close(got, arm, rtol=1e-4):
                return fail(f"Gamma {at} holds the arms but not the platform", tiered_hint((
                    "the platform's weight counts too",
                    "differentiate the whole potential_energy, which includes the "
                    "platform's height"), hint))
            if close(got, plat, rtol=1e-4):
                return fail(f"Gamma {at} holds the platform but not the arms", tiered_hint((
                    "the upper arms and elbows have weight too",
                    "differentiate the whole potential_energy, which includes the arms"),
                    hint))
            if rob.payload and close(got, gravity_torque(rob.with_payload(0.0), theta),
                                     rtol=1e-4):
                return fail(f"Gamma {at} ignores the payload", tiered_hint((
                    "use the robot you are given", "potential_energy(robot, theta) "
                    "counts robot.payload: do not build another robot"), hint))
            if close(got, expected, rtol=3e-2):
                err = float(np.max(np.abs(arr - expected)) / np.max(np.abs(expected)))
                return fail(
                    f"Gamma {at} is close but not accurate enough: its largest error is "
                    f"about {100 * err:.0g} % of the largest torque (the check allows "
                    "0.01 %)",
                    tiered_hint(("the truncation error of your difference is too large",
                                 "step both ways (a central difference) and use a small "
                                 "step"), hint))
            return fail(f"Gamma {at} is not the gradient of the potential energy",
                        tiered_hint((
                            "perturb one joint angle at a time and keep the others fixed",
                            "entry i is the change of V when only theta_i moves, divided "
                            "by the size of that move"), hint))
    return succeed("your Gamma(theta) is the gradient of the potential energy, with and "
                   "without payload. It is the torque that holds the robot still.")


# ------------------------------------------------------------------ mass matrix
def check_mass_matrix(func: Callable[[DeltaRobot, np.ndarray], Any],
                      robot: DeltaRobot | None = None, hint: int = 1) -> bool:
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
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with ``mass_matrix`` at every test pose.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    for rob in _robots(robot):
        for theta in _test_poses(rob):
            ok, got = call_student(func, rob, theta.copy(), what="your mass matrix function")
            if not ok:
                return False
            at = _where(rob, theta)
            problem = _form_problem(got, (3, 3), "M", at)
            if problem:
                return fail(problem, tiered_hint((
                    "return a numpy array of shape (3, 3), in kg m^2",
                    "a scalar times np.eye(3) plus a scalar times J.T @ J is 3 x 3"), hint))
            expected = mass_matrix(rob, theta)
            if close(got, expected, rtol=1e-8):
                continue
            jac = jacobian(rob, theta)
            ia = arm_inertia(rob) * np.eye(3)
            mp = platform_mass(rob)
            L = rob.upper_arm
            wrong = [
                (ia + mp * jac @ jac.T, "uses J J^T instead of J^T J",
                 ("the order of the product matters",
                  "the platform's kinetic energy is 1/2 m_p |J thd|^2; write |J thd|^2 as "
                  "thd^T (...) thd")),
                (ia, "has only the arms' inertia", ("the platform moves too",
                                                    "add the platform's part, from its "
                                                    "kinetic energy")),
                (mp * jac.T @ jac, "has only the platform's part",
                 ("the arms turn too", "add the arms' inertia on the diagonal")),
                (ia - rob.motor_inertia * np.eye(3) + mp * jac.T @ jac,
                 "misses the motor inertia",
                 ("each motor's rotor turns with its arm",
                  "the arm's inertia about its joint includes robot.motor_inertia")),
                (ia - elbow_mass(rob) * L**2 * np.eye(3) + mp * jac.T @ jac,
                 "misses the elbow masses",
                 ("the elbow point masses turn with the arms",
                  "a point mass at distance L from the axis adds its mass times L^2")),
                (ia - rob.forearm_mass_split * rob.forearm_mass * L**2 * np.eye(3)
                 + mp * jac.T @ jac, "misses the forearms' share at the elbows",
                 ("part of each forearm's mass sits at its elbow",
                  "the elbow mass includes forearm_mass_split times forearm_mass")),
                (ia + rob.moving_platform_mass * jac.T @ jac,
                 "uses a platform mass without the forearms' share",
                 ("the rest of each forearm's mass sits at the platform",
                  "three forearms give (1 - forearm_mass_split) of their mass to the "
                  "platform")),
                (ia + (mp - rob.payload) * jac.T @ jac, "ignores the payload",
                 ("the payload moves with the platform",
                  "the platform point mass includes robot.payload")),
            ]
            for candidate, what, hints in wrong:
                if close(got, candidate, rtol=1e-8):
                    return fail(f"your M {at} {what}", tiered_hint(hints, hint))
            arr = np.asarray(got, dtype=float)
            if not np.allclose(arr, arr.T, rtol=1e-10, atol=0.0):
                return fail(f"your M {at} is not symmetric", tiered_hint((
                    "a mass matrix is symmetric",
                    "both terms, the diagonal arm inertia and m_p J^T J, are symmetric"),
                    hint))
            if close(got, expected, rtol=1e-2):
                return fail(f"your M {at} is close: one mass or inertia is a little off",
                            tiered_hint((
                                "compare each field you use with the list in the exercise",
                                "recompute m_e, m_p and the arm inertia from the lumped "
                                "masses and the kinetic energy of the chapter"), hint))
            return fail(f"your M {at} is not the lumped-mass matrix", tiered_hint((
                "M is the arms' inertia on the diagonal plus the platform's part",
                "check each mass and inertia term, and which product of J you use"), hint))
    return succeed("your mass matrix matches the lumped-mass model, with and without "
                   "payload.")


# ------------------------------------------------------------------ rod energy
def _rod_cases() -> list[tuple[str, float, NDArray[np.float64], NDArray[np.float64]]]:
    """(description, mass, v_a, v_b) of rigid rods: the end velocities differ by a
    rotation about an axis across the rod (the rod direction is random)."""
    rng = np.random.default_rng(6)
    cases = [("a rod translating at 1 m/s", 0.2, np.array([1.0, 0.0, 0.0]),
              np.array([1.0, 0.0, 0.0])),
             ("a rod spinning about its centre", 0.3, np.array([0.0, 0.5, 0.0]),
              np.array([0.0, -0.5, 0.0]))]
    for k, mass in enumerate((0.1, 0.6, 1.7)):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        spin = np.cross(axis, rng.normal(size=3))       # across the rod
        v_a = rng.normal(size=3)
        cases.append((f"a random rigid motion ({k + 1})", mass, v_a, v_a + spin))
    return cases


def _rod_energy(mass: float, v_a: NDArray[np.float64], v_b: NDArray[np.float64]) -> float:
    return float(mass / 6 * (v_a @ v_a + v_a @ v_b + v_b @ v_b))


def check_rod_energy(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(mass, v_a, v_b)``, the kinetic energy of a thin uniform rigid rod.

    The velocity varies linearly along a rigid rod, from ``v_a`` at one end to ``v_b``
    at the other, so the kinetic energy is the integral of
    ``mass / 2 |v(s)|^2 ds`` over ``s`` in [0, 1], which is
    ``mass / 6 (|v_a|^2 + v_a . v_b + |v_b|^2)``. Checked on five rods (a translation,
    a spin about the centre and random rigid motions) to 1e-9 relative.

    Parameters
    ----------
    func : callable
        The student's function ``func(mass, v_a, v_b) -> float`` (kg, m/s, m/s -> J).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the energy is right for every rod.
    """
    if not callable(func):
        return fail(f"the answer should be a function of (mass, v_a, v_b), got "
                    f"{type(func).__name__}",
                    tiered_hint(("define it with def ...: and pass the function itself",
                                 "def my_rod_energy(mass, v_a, v_b): ... return energy"),
                                hint))
    for what, mass, v_a, v_b in _rod_cases():
        ok, got = call_student(func, mass, v_a.copy(), v_b.copy(),
                               what="my_rod_energy(mass, v_a, v_b)")
        if not ok:
            return False
        arr = array_or_none(got)
        if got is None:
            return fail(f"your energy for {what} is None: did you forget to return it?",
                        "end the function with return energy")
        if isinstance(got, bool) or arr is None or arr.size != 1 \
                or not np.all(np.isfinite(arr)):
            return fail(f"your energy for {what} should be one finite number in J, got "
                        f"{type(got).__name__}",
                        tiered_hint(("return a float",
                                     "a kinetic energy is a scalar: use dot products of "
                                     "the velocities"), hint))
        value = float(arr.reshape(()))
        expected = _rod_energy(mass, v_a, v_b)
        if abs(value - expected) <= 1e-9 * max(expected, 1e-12):
            continue
        lumped = mass / 4 * (v_a @ v_a + v_b @ v_b)
        centre = (v_a + v_b) / 2
        translation = mass / 2 * centre @ centre
        diagnoses = [
            (lumped, "is the lumped model's: two masses m/2 at the ends",
             ("the mass is spread along the rod, not at its ends",
              "integrate mass/2 |v(s)|^2 over the rod, with v(s) = (1 - s) v_a + s v_b")),
            (translation, "is only the translation of the centre of mass",
             ("the rod also turns: it has rotational energy",
              "a spinning rod whose centre is still has kinetic energy too")),
            (2 * expected, "is twice too large", ("kinetic energy has a factor 1/2",
                                                  "the integrand is mass/2 |v(s)|^2")),
            (mass / 6 * (v_a @ v_a + v_b @ v_b), "misses the cross term",
             ("|v(s)|^2 has a term in v_a . v_b",
              "expand |(1 - s) v_a + s v_b|^2 before integrating over s")),
        ]
        for candidate, wrong, hints in diagnoses:
            if abs(value - candidate) <= 1e-9 * max(abs(candidate), 1e-12):
                return fail(f"your energy for {what} {wrong}", tiered_hint(hints, hint))
        if abs(value - expected) <= 3e-2 * expected:
            return fail(f"your energy for {what} is "
                        f"{miss_text(value, expected, rtol=1e-9)}",
                        "compute it exactly: the integral has a closed form")
        return fail(f"your energy for {what} is not the rod's kinetic energy", tiered_hint((
            "the velocity along a rigid rod varies linearly between its ends",
            "integrate mass/2 |v(s)|^2 for s from 0 to 1, v(s) = (1 - s) v_a + s v_b"),
            hint))
    return succeed("the kinetic energy of a uniform rod, for translation, spin and "
                   "random rigid motions.")


# ------------------------------------------------------------------ move time
#: The options of :func:`check_move_time_choice`: what halving ``MOVE_TIME`` (same path,
#: twice as fast) does to the three parts of equation (14).
MOVE_TIME_OPTIONS: dict[str, str] = {
    "a": "The inertial and the Coriolis parts double; the gravity part stays the same.",
    "b": "The inertial part grows four times, the Coriolis part doubles; the gravity part "
         "stays the same.",
    "c": "The inertial and the Coriolis parts grow four times; the gravity part stays the "
         "same.",
    "d": "All three parts grow four times.",
}

_MOVE_FEEDBACK = {
    "a": ("the rates double, but the accelerations grow four times: theta_ddot scales "
          "with 1 / MOVE_TIME^2",
          "write theta(t) = path(t / T): what does the chain rule give for two time "
          "derivatives?"),
    "b": ("P(theta, theta_dot) is itself linear in theta_dot, so the Coriolis torque "
          "P theta_dot is quadratic in the rates",
          "look at P = m_p J^T J_dot: J_dot is proportional to theta_dot"),
    "d": ("Gamma(theta) depends on the pose only, and the path of poses is the same",
          "which of M theta_ddot, P theta_dot and Gamma contains no time derivative?"),
}


def check_move_time_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`MOVE_TIME_OPTIONS` (a letter).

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
        answer, MOVE_TIME_OPTIONS, "c", _MOVE_FEEDBACK, hint=hint,
        success="on the same path twice as fast, theta_dot doubles and theta_ddot grows "
                "four times; M theta_ddot and the quadratic P theta_dot grow four times, "
                "Gamma(theta) does not change. Halve MOVE_TIME and see.",
        first_hint="how does each term of equation (14) depend on the rates and the "
                   "accelerations?")
