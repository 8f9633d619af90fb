"""Checks for the exercises of chapter 5 (velocity kinematics, statics, singularities).

* :func:`check_jacobian_fd` -- a finite-difference Jacobian of ``fk``;
* :func:`check_holding_torque` -- the joint torques that hold a payload, ``tau = J^T f``;
* :func:`check_stretched_arm_choice` -- a conceptual choice: what a force along a
  stretched arm costs near a serial singularity (feedback on each option);
* :func:`check_platform_speed` -- a function that gives the fastest platform speed when
  every motor may turn at a given speed, checked on several robots, poses and speeds.

Every check draws its test poses from the robot's workspace
(:func:`~deltalib.kinematics.sample_workspace`), so it works for any preset. Each
prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a ``Hint:
...`` and returns False; none raises on a wrong answer, and none prints the expected
value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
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
    "STRETCHED_ARM_OPTIONS",
    "check_holding_torque",
    "check_jacobian_fd",
    "check_platform_speed",
    "check_stretched_arm_choice",
]


def _test_poses(robot: DeltaRobot, n: int, seed: int) -> NDArray[np.float64]:
    _, theta = sample_workspace(robot, n, seed=seed)
    return theta


def _deg(theta: NDArray[np.float64]) -> str:
    return np.array2string(np.degrees(theta), precision=1) + " deg"


def _shape_problem(got: Any, shape: tuple[int, ...], name: str, at: str) -> str | None:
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


# ------------------------------------------------------------------ Jacobian
def check_jacobian_fd(func: Callable[[DeltaRobot, NDArray[np.float64]], ArrayLike],
                      robot: DeltaRobot | None = None, hint: int = 1) -> bool:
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
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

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
        at = f"at theta = {_deg(theta)}"
        problem = _shape_problem(got, (3, 3), "your Jacobian", at)
        if problem:
            return fail(problem, tiered_hint((
                "return a numpy array of shape (3, 3)",
                "one column per joint, one row per coordinate x, y, z, in m/rad"), hint))
        g = np.asarray(got, dtype=float)
        expected = jacobian(robot, theta)
        if np.allclose(g, expected, atol=1e-6, rtol=0.0):
            continue
        if close(g, expected.T, rtol=1e-3):
            return fail(f"your Jacobian {at} is the transpose of J", tiered_hint((
                "rows and columns are swapped",
                "p_dot = J theta_dot multiplies theta_dot_j by column j, so the derivative "
                "with respect to theta_j fills jac[:, j]"), hint))
        if close(g, -expected, rtol=1e-3):
            return fail(f"your Jacobian {at} has the wrong sign", tiered_hint((
                "every entry has the right size and the opposite sign",
                "the difference is fk at the plus step minus fk at the minus step, divided "
                "by a positive step"), hint))
        if close(g, expected * math.pi / 180, rtol=1e-3):
            return fail(f"your Jacobian {at} is in m per degree", tiered_hint((
                "the check wants m/rad",
                "theta and the step h are in radians already: do not convert"), hint))
        if close(g, expected * 1e3, rtol=1e-3):
            return fail(f"your Jacobian {at} is in mm/rad", tiered_hint((
                "the check wants m/rad", "fk returns metres: do not scale it"), hint))
        err = np.abs(g - expected)
        col = int(np.argmax(err.max(axis=0)))
        if close(g, expected, rtol=2e-2):
            return fail(
                f"your Jacobian {at} is close but not accurate enough: its largest error "
                f"is about {float(err.max()):.0e} m/rad, in column {col} (the check allows "
                "1e-6 m/rad)",
                tiered_hint((
                    "the truncation error of your difference is too large",
                    "a central difference, stepping both ways, has an error that shrinks "
                    "like h**2; a one-sided one only like h (see the step figure)"), hint))
        return fail(f"your Jacobian {at} is not J: column {col} differs most",
                    tiered_hint((
                        "column j is the change of the platform position when only theta_j "
                        "moves, divided by the size of that move",
                        "perturb one joint at a time, leave the other two unchanged, and "
                        "divide the change of fk by the total step"), hint))
    return succeed("your finite-difference Jacobian agrees with deltalib's J = J_x^-1 J_theta "
                   "at 4 poses of the workspace (to 1e-6 m/rad).")


# ------------------------------------------------------------------ holding torque
def _holding(robot: DeltaRobot, theta: NDArray[np.float64], mass: float) -> NDArray[np.float64]:
    force = np.array([0.0, 0.0, mass * robot.gravity])  # the platform pushes up
    return jacobian(robot, theta).T @ force


def check_holding_torque(
    func: Callable[[DeltaRobot, NDArray[np.float64], float], ArrayLike],
    robot: DeltaRobot | None = None, hint: int = 1,
) -> bool:
    """Check the joint torques that hold a payload still, ``tau = J^T f``.

    The student's ``func(robot, theta, mass)`` must return the three joint torques
    (N m, shape (3,)) that the motors apply, in addition to what they need for the
    robot's own weight, to hold a payload of ``mass`` kg still at the pose ``theta``.
    The motors must make the platform push *up* on the payload with
    ``f = (0, 0, mass * robot.gravity)``, so ``tau = J^T f``. Compared at three poses
    and masses to 1e-6 relative.

    Parameters
    ----------
    func : callable
        ``func(robot, theta, mass) -> array of shape (3,)``, in N m.
    robot : DeltaRobot or str, optional
        The robot to test on (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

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
        at = f"at theta = {_deg(theta)} with a {mass} kg payload"
        problem = _shape_problem(got, (3,), "your torque vector", at)
        if problem:
            return fail(problem, tiered_hint((
                "return a numpy array of shape (3,): one torque per joint, in N m",
                "J^T f is a 3 x 3 matrix times a 3-vector"), hint))
        g = np.asarray(got, dtype=float)
        expected = _holding(robot, theta, mass)
        if np.allclose(g, expected, atol=1e-9, rtol=1e-6):
            continue
        jac = jacobian(robot, theta)
        f_up = np.array([0.0, 0.0, mass * robot.gravity])
        if close(g, -expected, rtol=1e-3):
            return fail(f"your torques {at} have the wrong sign", tiered_hint((
                "f is the force the platform exerts on the payload, not the payload's "
                "weight",
                "the weight pulls down, so the platform must push up: f points along +z"),
                hint))
        if close(g, jac @ f_up, rtol=1e-3) or close(g, -(jac @ f_up), rtol=1e-3):
            return fail(f"your torques {at} use J where J^T belongs", tiered_hint((
                "use the transpose",
                "J maps joint speeds to platform speeds; by virtual work forces map back "
                "to torques with the transpose"), hint))
        if close(g, expected / mass, rtol=1e-3):
            return fail(f"your torques {at} do not grow with the payload's mass",
                        tiered_hint(("the force depends on the mass",
                                     "the weight of the payload is its mass times g"), hint))
        if close(g, expected / robot.gravity, rtol=1e-3):
            return fail(f"your torques {at} are in kg m, not N m", tiered_hint((
                "f is a force in N", "multiply the mass by robot.gravity"), hint))
        return fail(f"your torques {at} do not hold the payload", tiered_hint((
            "build the force the platform exerts on the payload, then map it to the joints",
            "the force is vertical and as large as the payload's weight; forces map to "
            "torques as in the Forces paragraph (virtual work)"), hint))
    return succeed("tau = J^T f: the torques hold the payload at 3 poses of the workspace.")


# ------------------------------------------------------------------ the stretched arm
#: The options of :func:`check_stretched_arm_choice`: what a force along a stretched
#: arm costs in motor torque near a serial (type I) singularity.
STRETCHED_ARM_OPTIONS: dict[str, str] = {
    "a": "It grows without bound: the motors can no longer resist a force along the arm.",
    "b": "It tends to zero: the straight arm carries the force like a column, and the "
         "platform, for the same reason, can hardly move along that line.",
    "c": "It stays about the same: a type I singularity affects the speeds of the "
         "platform, not the forces.",
    "d": "It is the same for a force in any direction; only the speeds depend on the "
         "direction.",
}

_STRETCHED_FEEDBACK = {
    "a": ("that is the parallel (type II) singularity, where J blows up. At a type I pose "
          "a column of J vanishes, so its smallest singular value goes to zero, and "
          "tau = J^T f with f along that direction shrinks with it",
          "write J = U S V^T and compute J^T f for f along the left singular vector of "
          "the smallest singular value"),
    "c": ("J^T has the same singular values as J: the direction in which the platform "
          "loses speed is the one in which a force costs the least torque",
          "compare the singular values of J and of J^T"),
    "d": ("the torque per newton, |J^T f| / |f|, ranges from the smallest to the largest "
          "singular value of J over the directions of f, a factor kappa apart",
          "compute np.linalg.norm(J.T @ f) for f along each left singular vector of J"),
}


def check_stretched_arm_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`STRETCHED_ARM_OPTIONS` (a letter).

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
        answer, STRETCHED_ARM_OPTIONS, "b", _STRETCHED_FEEDBACK, hint=hint,
        success="along the stretched arm the smallest singular value of J goes to zero, "
                "and J^T u_min = sigma_min v_min: the arm carries the force and the motors "
                "need almost no torque. Slow and strong are the same direction.",
        first_hint="use tau = J^T f and the singular values of J at the type I pose")


# ------------------------------------------------------------------ fastest speed
def _fastest(robot: DeltaRobot, theta: NDArray[np.float64], omega: float) -> float:
    jac = jacobian(robot, theta)
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    return float(np.max(np.linalg.norm(corners @ jac.T, axis=1)) * omega)


def _speed_cases(robot: DeltaRobot) -> list[tuple[DeltaRobot, NDArray[np.float64], float]]:
    """(robot, theta, omega): the given robot at three poses, and every other preset."""
    cases = [(robot, th, w) for th, w in zip(_test_poses(robot, 3, seed=7), (1.0, 3.0, 0.5),
                                             strict=True)]
    for name in DeltaRobot.PRESETS:
        other = DeltaRobot.preset(name)
        if other != robot:
            cases.append((other, _test_poses(other, 1, seed=8)[0], 2.0))
    return cases


def check_platform_speed(func: Any, robot: DeltaRobot | None = None,
                         hint: int = 1) -> bool:
    """Check a function giving the fastest platform speed under per-motor speed limits.

    The student's ``func(robot, theta, omega)`` must return the largest platform speed
    ``|J theta_dot|`` in m/s over all joint speeds with ``|theta_dot_i| <= omega`` for
    each motor independently. The joint speeds fill a cube; the platform speed is a
    convex function of them, so its largest value sits at one of the cube's 8 corners.
    It is checked on the given robot at three poses and speeds, and on the other
    presets, to 0.1 %. A number (an answer for one pose) does not pass.

    Parameters
    ----------
    func : callable
        ``func(robot, theta, omega) -> float``, in m/s.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the speed agrees in every case; otherwise False, after printing what
        differs, for which case, and a hint.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    if not callable(func):
        return fail(f"the answer should be a function of (robot, theta, omega), got "
                    f"{type(func).__name__}",
                    tiered_hint((
                        "a number is the answer for one pose only; the check tries other "
                        "poses, speeds and robots",
                        "define def my_fastest_speed(robot, theta, omega): ... return speed, "
                        "and pass the function itself, without calling it"), hint))
    for rob, theta, omega in _speed_cases(robot):
        at = f"for {rob.name} at theta = {_deg(theta)} with omega = {omega:g} rad/s"
        ok, got = call_student(func, rob, theta.copy(), omega, what="your speed function")
        if not ok:
            return False
        if got is None:
            return fail(f"your speed {at} is None: did you forget to return it?",
                        "end the function with return speed")
        arr = array_or_none(got)
        if isinstance(got, bool) or arr is None or arr.size != 1 \
                or not np.all(np.isfinite(arr)):
            return fail(f"your speed {at} should be one finite number in m/s, got "
                        f"{type(got).__name__}",
                        tiered_hint(("return the speed |p_dot|, a float, not the velocity "
                                     "vector",
                                     "np.linalg.norm of a velocity vector is its speed"),
                                    hint))
        value = float(arr.reshape(()))
        expected = _fastest(rob, theta, omega)
        if abs(value - expected) <= 1e-3 * expected:
            continue
        jac = jacobian(rob, theta)
        column = omega * float(np.max(np.linalg.norm(jac, axis=0)))
        ball = omega * float(np.linalg.norm(jac, 2))
        if abs(value - 1e3 * expected) <= 1e-3 * 1e3 * expected:
            return fail(f"your speed {at} is in mm/s", tiered_hint((
                "the check wants m/s", "jacobian returns m/rad: do not scale it"), hint))
        if abs(value - column) <= 1e-3 * column:
            return fail(f"your speed {at} is that of one motor turning alone", tiered_hint((
                "all three motors may turn at once",
                "each motor may turn at +omega or -omega at the same time as the others"),
                hint))
        if abs(value - ball) <= 1e-3 * ball:
            return fail(f"your speed {at} is omega times the largest singular value of J",
                        tiered_hint((
                            "that bound is for |theta_dot| <= omega, a ball; here each motor "
                            "is limited on its own, a cube",
                            "the largest value of a convex function over a cube is at one "
                            "of its corners"), hint))
        if abs(value * omega - expected) <= 1e-3 * expected and omega != 1.0:
            return fail(f"your speed {at} does not scale with omega", tiered_hint((
                "use the function's omega argument",
                "the joint speeds at the corners are omega times signs"), hint))
        if abs(value - expected) <= 3e-2 * expected:
            return fail(f"your speed {at} is "
                        f"{miss_text(value, expected, rtol=1e-3)}",
                        tiered_hint(("are all 8 sign patterns tried?",
                                     "itertools.product((-1, 1), repeat=3) lists them"),
                                    hint))
        side = "too high" if value > expected else "too low"
        return fail(f"your speed {at} is {side}", tiered_hint((
            "p_dot = J theta_dot; which allowed joint speeds make it longest?",
            "try every theta_dot whose entries are each +omega or -omega, and keep the "
            "largest platform speed"), hint))
    return succeed(f"your function gives the fastest platform speed in all "
                   f"{len(_speed_cases(robot))} cases (poses, speeds and robots).")
