"""Checks for the exercises of chapter 14 (End-effector tracking).

* :func:`check_cartesian_error`: a function that turns measured joint angles and the
  desired path into the Cartesian tracking error in mm;
* :func:`check_peak_joint_speed`: a function giving the largest joint speed a path asks
  of a robot, in deg/s, checked on several robots and paths;
* :func:`check_path_in_workspace`: a function that says whether a path stays
  reachable with a clearance;
* :func:`check_time_scaling`: a prediction of how the peak joint speed and
  acceleration change when the cycle is run in half the time;
* :func:`check_lag_choice`: a conceptual choice, why gravity compensation hardly
  reduces the tracking error of the cycle (feedback on each option).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none prints
the expected value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..kinematics import fk, reachable, sample_workspace
from ..robot import DeltaRobot
from ..tracking import comfortable_height, peak_joint_speed, standard_cycle
from ..trajectory import CartesianPath, circle, pick_and_place
from ._common import (
    array_or_none,
    call_student,
    fail,
    grade_choice,
    miss_text,
    resolve_robot,
    succeed,
    tiered_hint,
)

__all__ = [
    "LAG_OPTIONS",
    "check_cartesian_error",
    "check_lag_choice",
    "check_path_in_workspace",
    "check_peak_joint_speed",
    "check_time_scaling",
]


def _scalar(value: Any) -> float | None:
    """A finite float, or None (also for bools, text and arrays of several values)."""
    if isinstance(value, bool):
        return None
    arr = array_or_none(value)
    if arr is None or arr.size != 1 or not np.all(np.isfinite(arr)):
        return None
    return float(arr.reshape(()))


# ------------------------------------------------------------ cartesian error
def _error_case(robot: DeltaRobot, n: int = 8, seed: int = 14
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(theta, p_ref, expected error in mm) of ``n`` poses for the Cartesian-error check."""
    p_true, theta = sample_workspace(robot, n, seed=seed)
    rng = np.random.default_rng(seed)
    offset = rng.normal(size=(n, 3))
    offset *= (rng.uniform(0.5, 5.0, size=(n, 1)) * 1e-3
               / np.linalg.norm(offset, axis=1, keepdims=True))
    p_ref = p_true + offset  # desired points a few mm from where the robot is
    return theta, p_ref, 1e3 * np.linalg.norm(fk(robot, theta) - p_ref, axis=1)


_ERROR_CASES = ((8, 14), (5, 15))  # (number of poses, seed): two sets, so no constant passes


def _error_diagnosis(got: Any, expected: np.ndarray, at: str, hint: int,
                     general: str) -> bool:
    """True if ``got`` is the expected error; otherwise a message (no expected value)."""
    n = expected.size
    if got is None:
        return fail(f"your function returned None {at}: did you forget to return it?",
                    general)
    g = array_or_none(got)
    if g is None:
        return fail(f"your function returned {type(got).__name__} {at}; expected numbers, "
                    "one error per sample", general)
    if g.shape == (n, 3):
        return fail(f"your function returned one error per axis (shape ({n}, 3)); the "
                    f"Cartesian error is one distance per sample, shape ({n},)", tiered_hint((
                        "combine the x, y, z differences of a sample into one length",
                        "take the norm over the columns: np.linalg.norm(d, axis=1)"), hint))
    if g.shape == ():
        return fail("your function returned one number; expected one error per sample, "
                    f"shape ({n},)", "do not take the max or mean: return the whole array")
    if g.shape != expected.shape:
        return fail(f"your function returned shape {g.shape} {at}, expected ({n},)", general)
    if not np.all(np.isfinite(g)):
        return fail(f"your errors {at} contain NaN or inf", general)
    if np.allclose(g * 1e3, expected, rtol=1e-6, atol=1e-9):
        return fail("your errors are 1000 times too small: they are in m, not mm",
                    tiered_hint(("look at the unit", "multiply the distance by 1000"), hint))
    if np.allclose(g, expected**2, rtol=1e-6, atol=1e-9) or np.allclose(
            g, (expected / 1e3) ** 2, rtol=1e-6, atol=1e-15):
        return fail("your errors look squared: you returned the squared distance",
                    tiered_hint(("a distance is the square root of the sum of squares",
                                 "use np.linalg.norm(..., axis=1)"), hint))
    err = np.abs(g - expected)
    if np.any(err > 1e-6 + 1e-6 * np.abs(expected)):
        k = int(np.argmax(err))
        return fail(f"your error {at} is wrong at sample {k}: "
                    f"{miss_text(g[k], expected[k], rtol=1e-6, atol=1e-6, unit=' mm')}",
                    general)
    return True


def check_cartesian_error(func: Callable[..., Any], robot: DeltaRobot | None = None,
                          hint: int = 1) -> bool:
    """Check ``func(robot, theta, p_ref) -> error_mm``, the Cartesian tracking error.

    The expected answer is ``1000 * |fk(robot, theta) - p_ref|`` per row: the
    distance in mm between where the measured joint angles put the platform and
    where the path wants it. The check uses poses drawn from the robot's workspace,
    each measured a few millimetres away from its desired point (two sets of 8 and 5
    poses), and allows 1e-6 mm plus 1e-6 relative.

    Parameters
    ----------
    func : callable
        The student's function: ``theta`` of shape (n, 3) in rad and ``p_ref`` of
        shape (n, 3) in m in, an array of shape (n,) in mm out.
    robot : DeltaRobot or str, optional
        The robot to test on (default the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with the reference.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    general = tiered_hint((
        "the error is a distance in task space: where the measured angles put the platform "
        "against where the path wants it",
        "forward kinematics of theta gives the platform position in m; take the length of "
        "its difference to p_ref, row by row, in mm"), hint)
    for n, seed in _ERROR_CASES:
        theta, p_ref, expected = _error_case(robot, n, seed)
        ok, got = call_student(func, robot, theta.copy(), p_ref.copy(), what="your function")
        if not ok:
            return False
        if not _error_diagnosis(got, expected, f"for {n} poses from the workspace", hint,
                                general):
            return False
    return succeed("the Cartesian errors of two sets of workspace poses match.")


# ---------------------------------------------------------- peak joint speed
def _path(path: Any) -> CartesianPath | None:
    if isinstance(path, CartesianPath):
        return path
    fail(f"path should be a CartesianPath (from deltalib.trajectory), got "
         f"{type(path).__name__}", "pass the path object, e.g. the chapter's cycle")
    return None


def _speed_cases(robot: DeltaRobot, path: CartesianPath | None
                 ) -> list[tuple[str, DeltaRobot, CartesianPath]]:
    """(description, robot, path) on which the peak-speed function is evaluated."""
    other = DeltaRobot.preset("abb_irb360" if robot.name != "abb_irb360" else "book_default")
    z = comfortable_height(other)
    cases = [] if path is None else [("the path you passed", robot, path)]
    cases += [
        ("the standard cycle in 0.3 s per way", robot, standard_cycle(robot, move_time=0.3)),
        (f"a 60 mm circle on the {other.name} robot", other,
         circle(np.array([0.0, 0.0, z]), 0.06, 0.8)),
    ]
    return cases


def check_peak_joint_speed(func: Callable[..., Any], robot: DeltaRobot | None = None,
                           path: CartesianPath | None = None, hint: int = 1) -> bool:
    """Check ``func(robot, path) -> deg/s``, the largest joint speed a path asks for.

    The expected answer is ``max |J^-1 p_dot|`` over the joints and the path, in deg/s
    (:func:`deltalib.tracking.peak_joint_speed`), to 1 %. It is evaluated on the given
    robot and path and on two more (a faster cycle, and a circle on another robot), so
    that a number copied from an output does not pass.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, path)`` returning one number in deg/s.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default the book's default robot).
    path : CartesianPath, optional
        The notebook's path (default: only the check's own paths).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the peak speed is right on every robot and path.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    if path is not None and _path(path) is None:
        return False
    if not callable(func) and _scalar(func) is not None:
        return fail("give a function my_peak_speed(robot, path), not a number: the check "
                    "evaluates it on other robots and paths too",
                    "wrap your computation in def my_peak_speed(robot, path): ... return ...")
    general = tiered_hint((
        "the joint rates follow from the platform velocity through the Jacobian",
        "sample joint_reference(robot, path, t, derivatives=True) on a fine grid of t, take "
        "the largest absolute rate over joints and times, and convert it to deg/s"), hint)
    for what, rob, pth in _speed_cases(robot, path if isinstance(path, CartesianPath) else None):
        try:
            expected = math.degrees(peak_joint_speed(rob, pth))
        except ValueError as exc:
            return fail(f"{what} is not reachable by this robot: {exc}",
                        "check the path with path_in_workspace first")
        ok, got = call_student(func, rob, pth, what="your function")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {what}: did you forget to return?",
                        general)
        v = _scalar(got)
        if v is None:
            return fail(f"your function returned {type(got).__name__} {got!r:.40} for {what}; "
                        "expected one number in deg/s", general)
        if math.isclose(v, expected, rel_tol=0.01):
            continue
        if math.isclose(v, math.radians(expected), rel_tol=0.01):
            return fail(f"for {what} your speed looks like rad/s; the question asks for deg/s",
                        tiered_hint(("look at the unit", "convert with np.degrees(...)"), hint))
        if math.isclose(-v, expected, rel_tol=0.01):
            return fail(f"for {what} your speed has the wrong sign: a speed is a magnitude",
                        tiered_hint(("a joint turning backwards is as fast as one turning "
                                     "forwards", "take np.abs(...) before the max"), hint))
        t = np.linspace(0, pth.duration, 2001)
        cartesian = float(np.linalg.norm(pth.evaluate(t)[1], axis=1).max())
        if math.isclose(v, cartesian, rel_tol=0.01) or math.isclose(v, 1e3 * cartesian,
                                                                    rel_tol=0.01):
            return fail(f"for {what} your number is the platform's peak speed, not a joint "
                        "speed", tiered_hint((
                            "the joints turn; the platform translates",
                            "map the platform velocity to joint rates with the Jacobian, "
                            "theta_dot = J^-1 p_dot"), hint))
        return fail(f"your peak joint speed for {what} is "
                    f"{miss_text(v, expected, rtol=0.01)}", general)
    return succeed("your function gives the peak joint speed on every robot and path "
                   "tested.")


# ----------------------------------------------------------- time scaling
def check_time_scaling(speed_factor: Any, acceleration_factor: Any, hint: int = 1) -> bool:
    """Check a prediction: the factors by which halving the cycle time scales the peaks.

    Running the same geometric path in half the time, ``p(2 t)``, multiplies every
    velocity by 2 and every acceleration by 4 (the joint rates, ``J^-1 p_dot``, scale
    like the platform velocity; the joint accelerations, ``J^-1 (p_ddot - J_dot
    theta_dot)``, like the platform acceleration). Answers within 1 % pass.

    Parameters
    ----------
    speed_factor : float
        The predicted ratio of the new peak joint speed to the old one.
    acceleration_factor : float
        The predicted ratio of the new peak joint acceleration to the old one.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if both factors are right.
    """
    values = []
    for name, value in (("my_speed_factor", speed_factor),
                        ("my_acceleration_factor", acceleration_factor)):
        v = _scalar(value)
        if v is None:
            return fail(f"{name} should be one number (a ratio new / old), got "
                        f"{value!r:.40}", f"set {name} = ... (a number)")
        values.append(v)
    s, a = values
    chain = tiered_hint((
        "write the new path as p_new(t) = p(c t) and differentiate it",
        "d/dt p(c t) = c p'(c t): each time derivative brings one factor c, here with the "
        "path run twice as fast"), hint)
    if not math.isclose(s, 2.0, rel_tol=0.01):
        if math.isclose(s, 0.5, rel_tol=0.01):
            return fail("your speed factor is inverted: the time halves, the speeds do not",
                        chain)
        if math.isclose(s, 1.0, rel_tol=0.01):
            return fail("your speed factor says nothing changes, but the same path is run in "
                        "half the time", chain)
        if math.isclose(s, 4.0, rel_tol=0.01):
            return fail("your speed factor is the one of a second derivative", chain)
        return fail("your speed factor is not right", chain)
    if not math.isclose(a, 4.0, rel_tol=0.01):
        if math.isclose(a, 2.0, rel_tol=0.01):
            return fail("your acceleration factor is the same as the speed's; an acceleration "
                        "is one more time derivative", chain)
        if math.isclose(a, 0.25, rel_tol=0.01):
            return fail("your acceleration factor is inverted", chain)
        if math.isclose(a, 8.0, rel_tol=0.01):
            return fail("your acceleration factor counts one time derivative too many", chain)
        return fail("your acceleration factor is not right", chain)
    return succeed("speeds double and accelerations quadruple: the inertial torques grow "
                   "with 1/T^2 while gravity's share stays, which is what limits the cycle "
                   "time.")


# ----------------------------------------------------------- choice
#: The options of :func:`check_lag_choice`: why gravity compensation hardly reduces the
#: tracking error of the fast cycle while the inverse-dynamics feedforward does.
LAG_OPTIONS: dict[str, str] = {
    "a": "The gravity-compensated kind adds the holding torque of the design pose, which "
         "is wrong along the path.",
    "b": "The error comes from the torque that accelerates the robot, which a feedback "
         "controller produces only after an error has appeared; gravity changes slowly "
         "along the path and the disturbance estimator already removes most of it, while "
         "the feedforward supplies the acceleration torque before any error appears.",
    "c": "The linear model is wrong away from the design pose; re-linearising along the "
         "path (the ltv kind) would remove the lag.",
    "d": "It does help, but only on the nominal robot; the lag is the unknown payload's "
         "fault.",
}

_LAG_FEEDBACK = {
    "a": ("it adds the gravity torque of the pose measured at each sample, Gamma(y)",
          "look at the controller table: the gravity kind applies Gamma(y) + v"),
    "c": ("chapter 13 ran the ltv kind on a large move: it lags like the linear and gravity "
          "kinds, because its model, however right at rest, does not know the motion ahead",
          "compare the largest errors of linear, gravity and ltv in chapter 13's large-move "
          "table"),
    "d": ("on the nominal robot, without payload, the linear and gravity kinds already miss "
          "the 1 mm target while the feedforward meets it",
          "read the nominal rows of the table that compares the kinds"),
}


def check_lag_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`LAG_OPTIONS` (a letter).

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
        answer, LAG_OPTIONS, "b", _LAG_FEEDBACK, hint=hint,
        success="the lag is the motion's acceleration torque produced late by feedback; the "
                "feedforward produces it on time, gravity compensation does not touch it.",
        first_hint="ask which torque the fast cycle needs that the error-driven controllers "
                   "can only produce once an error exists")


# ---------------------------------------------------------- path in workspace
def _test_paths(robot: DeltaRobot) -> list[tuple[str, CartesianPath, float, bool]]:
    """(description, path, margin, expected answer) for the workspace check."""
    z = comfortable_height(robot)
    reach = robot.upper_arm + robot.forearm
    inside = pick_and_place([-0.1 * reach, 0.0, z], across=0.2 * reach)
    outside = pick_and_place([-0.1 * reach, 0.0, z], across=3.0 * reach)
    # a path that ends just inside the workspace's rim: fine with no margin, not with one
    t = np.linspace(0.0, 1.0, 401)
    rim = None
    for scale in np.linspace(3.0, 0.2, 281):
        probe = pick_and_place([0.0, 0.0, z], up=1e-3, down=1e-3, across=scale * reach)
        if np.all(reachable(robot, probe.position(t * probe.duration))):
            rim = probe
            break
    cases = [("a short cycle in the middle of the workspace", inside, 0.02, True),
             ("a cycle much wider than the robot", outside, 0.02, False)]
    if rim is not None:
        cases += [("a move that ends right at the edge, with no margin", rim, 0.0, True),
                  ("the same move with a 30 mm margin", rim, 0.03, False)]
    return cases


def check_path_in_workspace(func: Callable[..., Any], robot: DeltaRobot | None = None,
                            hint: int = 1) -> bool:
    """Check ``func(robot, path, margin) -> bool``: does the path keep a clearance?

    The expected answer is True when every point of the path, and every point
    ``margin`` away from it along +-x, +-y and +-z, is reachable within the joint
    limits (:func:`~deltalib.kinematics.reachable`), sampled finely in time. The
    check tries a path in the middle of the workspace, one far too wide, and one
    that ends at the workspace's edge, with and without a margin.

    Parameters
    ----------
    func : callable
        The student's function, returning a bool.
    robot : DeltaRobot or str, optional
        The robot (default the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    general = tiered_hint((
        "test many points along the path, and the points a margin away from each of them",
        "sample the path at a few hundred times with path.position(t), add the six offsets "
        "(+-margin along x, y, z) to each point, and require reachable(robot, points) "
        "everywhere"), hint)
    for description, path, margin, expected in _test_paths(robot):
        ok, got = call_student(func, robot, path, margin, what="your function")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {description}", general)
        if isinstance(got, np.ndarray) and got.size != 1:
            return fail(f"your function returned an array of shape {got.shape} for "
                        f"{description}; expected one True or False", "wrap it in np.all(...)")
        try:
            answer = bool(got)
        except (TypeError, ValueError):
            return fail(f"your function returned {got!r:.40} for {description}; expected "
                        "True or False", general)
        if answer != expected:
            return fail(f"for {description} (margin {1e3 * margin:.0f} mm) your function says "
                        f"{answer}, expected {expected}", general)
    return succeed("your function tells reachable paths from unreachable ones, margin "
                   "included.")
