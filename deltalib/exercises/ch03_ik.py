"""Checks for the exercises of chapter 3 (Inverse kinematics).

* :func:`check_ik_arm`: a student's inverse kinematics of one arm,
  ``my_ik_arm(robot, p, i) -> theta_i``, compared with :func:`deltalib.ik` at points
  drawn from the robot's workspace;
* :func:`check_axis_bottom`: the lowest point of the central axis the robot can
  reach (a number, found by bisection with :func:`deltalib.reachable`).

The function check runs on the robot of the notebook and on a second robot with
other dimensions, so an answer that hard-codes one robot's numbers is caught. When an
answer is wrong the check recomputes the typical mistakes (knee-in branch, degrees,
sign of z, no platform offset, no out-of-plane component, ...) and names the one
that matches. Each check prints ``Correct: ...`` and returns True, or prints
``Not yet: ...`` and a ``Hint: ...`` and returns False; none raises on a wrong
answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..kinematics import fk, ik, reachable, sample_workspace
from ..robot import DeltaRobot
from ._common import call_student, fail, resolve_robot, succeed

__all__ = ["check_axis_bottom", "check_ik_arm"]

_STEPS = (
    "in arm i's frame compute q = p + r u_i - R u_i, x = q.u_i, y = q.v_i, z = q_z; "
    "then l_eff = sqrt(l^2 - y^2), rho = hypot(x, z), "
    "alpha = arccos((rho^2 + L^2 - l_eff^2) / (2 rho L)), beta = arctan2(-z, x) and "
    "theta_i = beta - alpha (knee-out)"
)


def _fmt_mm(p: np.ndarray) -> str:
    mm = np.round(1e3 * np.asarray(p), 1) + 0.0
    return np.array2string(mm, precision=1, suppress_small=True) + " mm"


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def _other_robot(robot: DeltaRobot) -> DeltaRobot:
    """A second robot with other proportions, to catch hard-coded numbers."""
    return robot.replace(
        base_radius=1.3 * robot.base_radius,
        platform_radius=0.6 * robot.platform_radius,
        upper_arm=1.1 * robot.upper_arm,
        forearm=1.15 * robot.forearm,
        name=f"{robot.name} (modified: other radii and lengths)",
    )


def _arm_angle(robot: DeltaRobot, p: np.ndarray, i: int, *, offset: float | None = None,
               use_y: bool = True, z_sign: float = 1.0, knee_out: bool = True) -> float:
    """Angle of arm ``i`` at ``p``, optionally with one of the typical mistakes.

    ``offset`` is the radial shift subtracted from ``p`` (``R - r`` when right),
    ``use_y=False`` forgets the out-of-plane component, ``z_sign=-1`` uses
    ``arctan2(z, x)`` instead of ``arctan2(-z, x)``, ``knee_out=False`` is the other
    branch. NaN when the variant has no solution.
    """
    R, r, L, ell = robot.base_radius, robot.platform_radius, robot.upper_arm, robot.forearm
    off = R - r if offset is None else offset
    a = robot.azimuths[i]
    u = np.array([math.cos(a), math.sin(a), 0.0])
    v = np.array([-math.sin(a), math.cos(a), 0.0])
    q = np.asarray(p, dtype=float) - off * u
    x, y, z = float(q @ u), float(q @ v), float(q[2])
    leff2 = ell**2 - y**2 if use_y else ell**2
    rho = math.hypot(x, z)
    if rho == 0.0:
        return math.nan
    c = (rho**2 + L**2 - leff2) / (2 * rho * L)
    if not -1.0 <= c <= 1.0:
        return math.nan
    alpha = math.acos(c)
    beta = math.atan2(-z_sign * z, x)
    return float(_wrap(beta - alpha if knee_out else beta + alpha))


def _variants(robot: DeltaRobot, p: np.ndarray, i: int, expected: float) -> dict[str, float]:
    """Typical wrong answers for arm ``i`` at ``p``, each keyed by its hint."""
    R, r = robot.base_radius, robot.platform_radius
    return {
        "you took the knee-in branch (beta + alpha): the book's robot works knee-out, "
        "with the elbow on the outer side of the line from the joint to the platform "
        "joint, so theta_i = beta - alpha": _arm_angle(robot, p, i, knee_out=False),
        "your angle is in degrees: the library works in radians (np.arccos and "
        "np.arctan2 already return radians, so do not convert)": math.degrees(expected),
        "your angle has the wrong sign: positive theta swings the elbow DOWN, so the "
        "elbow is at (L cos theta, -L sin theta) in the arm's plane":
            -expected,
        "check the sign of z: the platform is below the base (z < 0) and the elbow "
        "angle is measured downwards, so beta = arctan2(-z, x)":
            _arm_angle(robot, p, i, z_sign=-1.0),
        "you forgot the platform radius: the forearm ends at the platform joint "
        "p + r u_i, so shift p by -(R - r) u_i, not by -R u_i":
            _arm_angle(robot, p, i, offset=R),
        "the shift has the wrong sign for r: the platform joint is p + r u_i and the "
        "actuated joint R u_i, so q = p - (R - r) u_i": _arm_angle(robot, p, i, offset=R + r),
        "you forgot to move the origin to the actuated joint: q = p + r u_i - R u_i":
            _arm_angle(robot, p, i, offset=0.0),
        "you forgot the out-of-plane component y: the platform joint is generally not "
        "in the arm's vertical plane, so in that plane the forearm looks shorter, "
        "l_eff = sqrt(l^2 - y^2)": _arm_angle(robot, p, i, use_y=False),
        "these are the angles of another arm: in code the arms are numbered i = 0, 1, "
        "2 (the text says 1, 2, 3)": float(ik(robot, p, check_limits=False)[(i + 1) % 3]),
        "these are the angles of another arm: in code the arms are numbered i = 0, 1, "
        "2 (the text says 1, 2, 3), so use robot.azimuths[i]":
            float(ik(robot, p, check_limits=False)[(i - 1) % 3]),
    }


def _as_angle(value: Any) -> tuple[float | None, str | None]:
    """A student's return value as one float, or a message saying what it is."""
    if value is None:
        return None, "is None: did you forget to return theta?"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None, f"should be a number (an angle in rad), got {value!r}"
    if arr.size == 3:
        return None, ("has 3 numbers: return only the angle of arm i (one float), not "
                      "all three")
    if arr.size != 1:
        return None, f"should be one number, got an array of shape {arr.shape}"
    return float(arr.reshape(-1)[0]), None


def check_ik_arm(func: Callable[[DeltaRobot, np.ndarray, int], float],
                 robot: DeltaRobot | None = None, *, n_points: int = 8) -> bool:
    """Check a student's inverse kinematics of one arm.

    ``func(robot, p, i)`` must return ``theta_i`` in rad, the knee-out angle of arm
    ``i`` (0, 1 or 2) that puts the platform centre at ``p`` (m). It is compared with
    :func:`deltalib.ik` at ``n_points`` points of :func:`deltalib.sample_workspace`,
    for the three arms, first on ``robot`` and then on a robot with other
    dimensions.

    Parameters
    ----------
    func : callable
        The student's function ``(robot, p, i) -> float``.
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    n_points : int, default 8
        Number of test points per robot.

    Returns
    -------
    bool
        True if every angle agrees with :func:`deltalib.ik` to 1e-7 rad (modulo
        2 pi). Otherwise False, after printing the first point and arm that differ
        and a hint that names the likely mistake.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    for k_robot, rob in enumerate((robot, _other_robot(robot))):
        points, thetas = sample_workspace(rob, n_points, seed=3 + k_robot)
        for p, theta in zip(points, thetas, strict=True):
            for i in range(3):
                with np.errstate(all="ignore"):
                    ok, value = call_student(func, rob, p.copy(), i,
                                             what=f"my_ik_arm(robot, p, {i})")
                if not ok:
                    return False
                got, problem = _as_angle(value)
                at = f"for p = {_fmt_mm(p)} and arm i = {i}"
                if problem:
                    return fail(f"the result {at} {problem}", f"follow the steps: {_STEPS}")
                if not math.isfinite(got) and k_robot == 1:
                    return fail(
                        f"the result {at} is {got} for {rob.name} (your function was "
                        "right on the notebook's robot)",
                        "did you hard-code a length? Use robot.base_radius, "
                        "robot.platform_radius, robot.upper_arm and robot.forearm",
                    )
                if not math.isfinite(got):
                    return fail(
                        f"the result {at} is {got}",
                        "this point is reachable, so the argument of arccos must lie in "
                        "[-1, 1]: check l_eff = sqrt(l^2 - y^2) and the cosine rule "
                        "(rho^2 + L^2 - l_eff^2) / (2 rho L)",
                    )
                expected = float(theta[i])
                if abs(float(_wrap(got - expected))) <= 1e-7:
                    continue
                msg = (f"{at} your angle is {got:.6f} rad ({math.degrees(got):.3f} deg), "
                       f"ik gives {expected:.6f} rad ({math.degrees(expected):.3f} deg)")
                if k_robot == 1:
                    msg += f"; the robot was {rob.name}"
                    return fail(
                        msg + " (your function was right on the notebook's robot)",
                        "did you hard-code a length? Use robot.base_radius, "
                        "robot.platform_radius, robot.upper_arm and robot.forearm",
                    )
                hint = None
                for text, candidate in _variants(rob, p, i, expected).items():
                    if math.isfinite(candidate) and abs(float(_wrap(got - candidate))) < 1e-6:
                        hint = text
                        break
                return fail(msg, hint or f"follow the steps: {_STEPS}")
    return succeed(
        f"your arm IK agrees with deltalib.ik for the 3 arms at {2 * n_points} points "
        f"of two robots' workspaces"
    )


def _axis_bottom_reference(robot: DeltaRobot, *, check_limits: bool = True,
                          tol: float = 1e-10) -> float:
    """Lowest reachable ``z`` on the central axis ``x = y = 0``, by bisection.

    Starts from the home pose's height (reachable) and ``-(L + l)`` (out of reach)
    and halves the bracket with :func:`deltalib.reachable`.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    check_limits : bool, default True
        Respect the joint limits (as :func:`deltalib.reachable` does by default).
    tol : float, default 1e-10
        Width of the final bracket, in m.

    Returns
    -------
    float
        The lowest reachable height in m (negative).
    """
    z_in = float(fk(robot, np.zeros(3))[2])
    z_out = -(robot.upper_arm + robot.forearm)
    while z_in - z_out > tol:
        z_mid = 0.5 * (z_in + z_out)
        if reachable(robot, [0.0, 0.0, z_mid], check_limits=check_limits):
            z_in = z_mid
        else:
            z_out = z_mid
    return z_in


def check_axis_bottom(z_bottom: Any, robot: DeltaRobot | None = None, *,
                      tol: float = 1e-4) -> bool:
    """Check the lowest reachable height on the central axis.

    Parameters
    ----------
    z_bottom : float
        The student's answer, in m (negative: below the base).
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    tol : float, default 1e-4
        Accepted error in m (0.1 mm).

    Returns
    -------
    bool
        True if ``z_bottom`` is within ``tol`` of the bisection answer with joint
        limits; otherwise False, after printing what is wrong and a hint.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    name = "z_bottom"
    if callable(z_bottom):
        return fail(f"{name} is a function; the check needs the number",
                    "call it first: z_bottom = axis_bottom(robot), then check z_bottom")
    if z_bottom is None:
        return fail(f"{name} is None: did your function return its result?",
                    "finish the bisection loop and return z_in, the reachable end of "
                    "the bracket")
    try:
        arr = np.asarray(z_bottom, dtype=float)
    except (TypeError, ValueError):
        return fail(f"{name} should be a number (a height in m), got {z_bottom!r}")
    if arr.size != 1:
        return fail(f"{name} should be one number (the height z in m), got shape "
                    f"{arr.shape}", "return only z, not the point (0, 0, z)")
    z = float(arr.reshape(-1)[0])
    if not math.isfinite(z):
        return fail(f"{name} is {z}", "start the bisection from two finite heights")
    expected = _axis_bottom_reference(robot)
    if abs(z - expected) <= tol:
        return succeed(
            f"the lowest reachable point of the axis is z = {1e3 * z:.2f} mm for "
            f"{robot.name} (within {1e3 * tol:.1f} mm)"
        )
    z_home = float(fk(robot, np.zeros(3))[2])
    z_start = -(robot.upper_arm + robot.forearm)
    mm = f"{1e3 * z:.2f} mm" if abs(z) < 100 else f"{z:.4g} m"
    if z > 0 and abs(-z - expected) <= tol:
        return fail(f"{name} = {mm} is above the base",
                    "the platform hangs below the base, so z is negative")
    if abs(1e-3 * z - expected) <= tol:
        return fail(f"{name} = {z:.2f} looks like millimetres",
                    "deltalib works in metres: give z in m")
    free = _axis_bottom_reference(robot, check_limits=False)
    if abs(z - free) <= tol:
        return fail(
            f"{name} = {mm} is the lowest point when the joint limits are ignored",
            "reachable(robot, p) checks the joint limits unless you pass "
            "check_limits=False; keep them: near the bottom an arm hits theta_max "
            f"= {math.degrees(robot.theta_max):.0f} deg",
        )
    if abs(z - z_start) <= tol:
        return fail(f"{name} = {mm} is the unreachable starting guess -(L + l)",
                    "return the reachable end of the bracket (z_in), after the loop "
                    "has halved it many times")
    if abs(z - z_home) <= tol:
        return fail(f"{name} = {mm} is the home pose's height, the starting guess",
                    "inside the loop, move z_in down to z_mid when z_mid is reachable, "
                    "otherwise move z_out up to z_mid")
    with np.errstate(all="ignore"):  # huge answers overflow inside reachable
        z_ok = bool(reachable(robot, [0.0, 0.0, z]))
    if not z_ok:
        return fail(f"{name} = {mm}: the robot cannot reach (0, 0, z) there",
                    "the answer must be reachable: return z_in, not z_out, and make "
                    "sure z_in only ever takes reachable values")
    return fail(
        f"{name} = {mm} is reachable, but there are reachable points of the axis more "
        f"than {1e3 * tol:.1f} mm below it",
        "keep halving the bracket until z_in - z_out is below 1e-6 m; z_in must stay "
        "reachable and z_out unreachable",
    )
