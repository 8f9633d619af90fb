"""Checks for the exercises of chapter 14 (End-effector tracking).

* :func:`check_cartesian_error`: a function that turns measured joint angles and the
  desired path into the Cartesian tracking error in mm;
* :func:`check_peak_joint_speed`: the largest joint speed a path asks for, in deg/s;
* :func:`check_path_in_workspace`: a function that says whether a path stays
  reachable with a clearance.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..kinematics import fk, reachable, sample_workspace
from ..robot import DeltaRobot
from ..tracking import comfortable_height, peak_joint_speed
from ..trajectory import CartesianPath, pick_and_place
from ._common import call_student, compare, fail, resolve_robot, succeed

__all__ = ["check_cartesian_error", "check_path_in_workspace", "check_peak_joint_speed"]


def check_cartesian_error(func: Callable[..., Any], robot: DeltaRobot | None = None) -> bool:
    """Check ``func(robot, theta, p_ref) -> error_mm``, the Cartesian tracking error.

    The expected answer is ``1000 * |fk(robot, theta) - p_ref|`` per row: the
    distance in mm between where the measured joint angles put the platform and
    where the path wants it. The check uses poses drawn from the robot's workspace,
    each measured a few millimetres away from its desired point.

    Parameters
    ----------
    func : callable
        The student's function: ``theta`` of shape (n, 3) in rad and ``p_ref`` of
        shape (n, 3) in m in, an array of shape (n,) in mm out.
    robot : DeltaRobot or str, optional
        The robot to test on (default the book's default robot).

    Returns
    -------
    bool
        True if ``func`` agrees with the reference to 1e-6 mm.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    p_true, theta = sample_workspace(robot, 8, seed=14)
    rng = np.random.default_rng(14)
    offset = rng.normal(size=(8, 3))
    offset *= (rng.uniform(0.5, 5.0, size=(8, 1)) * 1e-3
               / np.linalg.norm(offset, axis=1, keepdims=True))
    p_ref = p_true + offset  # desired points a few mm from where the robot is
    expected = 1e3 * np.linalg.norm(fk(robot, theta) - p_ref, axis=1)
    ok, got = call_student(func, robot, theta.copy(), p_ref.copy(), what="your function")
    if not ok:
        return False
    hint = ("compute p = fk(robot, theta) (m), then np.linalg.norm(p - p_ref, axis=1) and "
            "multiply by 1000 for mm")
    if got is not None:
        try:
            g = np.asarray(got, dtype=float)
        except (TypeError, ValueError):
            g = None
        if g is not None and g.shape == expected.shape and np.all(np.isfinite(g)):
            if np.allclose(g * 1e3, expected, rtol=1e-6, atol=1e-9):
                return fail("your errors are 1000 times too small: they are in m, not mm",
                            "multiply the distance by 1000")
            if np.allclose(g, expected**2, rtol=1e-6, atol=1e-9) or np.allclose(
                    g, (expected / 1e3) ** 2, rtol=1e-6, atol=1e-15):
                return fail("your errors look squared: you returned the squared distance",
                            "take the square root, or use np.linalg.norm(..., axis=1)")
        elif g is not None and g.shape == (8, 3):
            return fail("your function returned one error per axis (shape (8, 3)); the "
                        "Cartesian error is one distance per sample, shape (8,)",
                        "take the norm over the x, y, z columns: np.linalg.norm(d, axis=1)")
        elif g is not None and g.shape == ():
            return fail("your function returned one number; expected one error per sample, "
                        "shape (8,)", "do not take the max or mean: return the whole array")
    if not compare(got, expected, name="the error", at="for 8 poses from the workspace",
                   atol=1e-6, rtol=1e-6, unit=" mm", hint=hint):
        return False
    return succeed(f"the Cartesian errors of 8 workspace poses match "
                   f"(largest {expected.max():.3f} mm).")


def _path(path: Any) -> CartesianPath | None:
    if isinstance(path, CartesianPath):
        return path
    fail(f"path should be a CartesianPath (from deltalib.trajectory), got "
         f"{type(path).__name__}", "pass the path object, e.g. the chapter's cycle")
    return None


def check_peak_joint_speed(value: Any, robot: DeltaRobot, path: CartesianPath) -> bool:
    """Check the largest joint speed that ``path`` asks of ``robot``, in deg/s.

    Parameters
    ----------
    value : float
        The student's answer in deg/s.
    robot : DeltaRobot or str
        The robot, or a preset name.
    path : CartesianPath
        The path.

    Returns
    -------
    bool
        True if within 1 % of ``max |J^-1 p_dot|`` over the path.
    """
    robot = resolve_robot(robot, default=False)
    if robot is None:
        return False
    path = _path(path)
    if path is None:
        return False
    try:
        expected = math.degrees(peak_joint_speed(robot, path))
    except ValueError as exc:
        return fail(f"the path is not reachable by this robot: {exc}",
                    "check the path with path_in_workspace first")
    hint = ("get theta_dot from joint_reference(robot, path, t, derivatives=True) on a fine "
            "time grid (or differentiate the angles), take the largest absolute value over "
            "all joints and times, and convert rad/s to deg/s")
    if value is None:
        return fail("your answer is None: assign the number to the variable", hint)
    try:
        v = float(np.asarray(value, dtype=float).reshape(()))
    except (TypeError, ValueError):
        return fail(f"your answer should be one number in deg/s, got {value!r}", hint)
    if not math.isfinite(v):
        return fail(f"your answer is {v}", hint)
    if math.isclose(v, expected, rel_tol=0.01):
        return succeed(f"the peak joint speed is {expected:.1f} deg/s "
                       f"({math.radians(expected):.2f} rad/s).")
    if math.isclose(v, math.radians(expected), rel_tol=0.01):
        return fail(f"{v:.4g} looks like rad/s; the question asks for deg/s",
                    "convert with np.degrees(...)")
    if math.isclose(abs(v), expected, rel_tol=0.01):
        return fail(f"{v:.4g} has the wrong sign: a speed is a magnitude",
                    "take np.abs(...) before the max")
    cartesian = float(np.linalg.norm(path.evaluate(np.linspace(0, path.duration, 2001))[1],
                                     axis=1).max())
    if math.isclose(v, cartesian, rel_tol=0.01) or math.isclose(v, 1e3 * cartesian,
                                                                rel_tol=0.01):
        return fail(f"{v:.4g} is the platform's peak speed, not a joint speed",
                    "map the platform velocity to joint rates with the Jacobian, "
                    "theta_dot = J^-1 p_dot")
    return fail(f"your peak joint speed is {v:.4g} deg/s, expected about {expected:.4g} deg/s",
                hint)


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


def check_path_in_workspace(func: Callable[..., Any], robot: DeltaRobot | None = None) -> bool:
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

    Returns
    -------
    bool
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    hint = ("sample the path at a few hundred times with path.position(t), add the six "
            "offsets (+-margin along x, y, z) to each point, and require reachable(robot, "
            "points) to be True everywhere (np.all)")
    for description, path, margin, expected in _test_paths(robot):
        ok, got = call_student(func, robot, path, margin, what="your function")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {description}", hint)
        if isinstance(got, np.ndarray) and got.size != 1:
            return fail(f"your function returned an array of shape {got.shape} for "
                        f"{description}; expected one True or False", "wrap it in np.all(...)")
        try:
            answer = bool(got)
        except (TypeError, ValueError):
            return fail(f"your function returned {got!r} for {description}; expected True "
                        "or False", hint)
        if answer != expected:
            return fail(f"for {description} (margin {1e3 * margin:.0f} mm) your function says "
                        f"{answer}, expected {expected}", hint)
    return succeed("your function tells reachable paths from unreachable ones, margin "
                   "included.")
