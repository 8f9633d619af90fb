"""Checks for the exercises of chapter 3 (Inverse kinematics).

* :func:`check_ik_arm`: a student's inverse kinematics of one arm,
  ``my_ik_arm(robot, p, i) -> theta_i``, compared with :func:`deltalib.ik` at points
  drawn from the workspaces of two robots;
* :func:`check_axis_bottom`: a function ``axis_bottom(robot)`` that finds the lowest
  reachable point of the central axis by bisection with :func:`deltalib.reachable`,
  run on three robots;
* :func:`check_axis_formula`: a closed-form ``axis_bottom_formula(robot)`` of the same
  height, on robots whose joint limit does and does not bind;
* :func:`check_ik_count_choice`: how many joint-angle triples put the platform at one
  point (a choice among :data:`IK_COUNT_OPTIONS`, feedback on each wrong option).

Every check runs the student's function on more than one robot, so a hard-coded
number or length is caught. When an answer is wrong the check recomputes the typical
mistakes (knee-in branch, degrees, sign of z, no platform offset, no out-of-plane
component, joint limits ignored, ...) and names the one that matches. A message says
what differs and where, never the expected value; ``hint=2`` gives a more detailed
hint than the default ``hint=1``. Each check prints ``Correct: ...`` and returns True,
or prints ``Not yet: ...`` and a ``Hint: ...`` and returns False; none raises on a
wrong answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..kinematics import fk, ik, reachable, sample_workspace
from ..robot import DeltaRobot
from ._common import (
    call_student,
    fail,
    grade_choice,
    miss_text,
    resolve_robot,
    succeed,
    tiered_hint,
)

__all__ = [
    "IK_COUNT_OPTIONS",
    "check_axis_bottom",
    "check_axis_formula",
    "check_ik_arm",
    "check_ik_count_choice",
]

_HARD_CODED = ("your function was right on the first robot and wrong on a robot with "
               "other dimensions: did you hard-code a length or a number?",
               "use robot.base_radius, robot.platform_radius, robot.upper_arm, "
               "robot.forearm and robot.theta_max, never the numbers of one robot")


def _fmt_mm(p: np.ndarray) -> str:
    mm = np.round(1e3 * np.asarray(p), 1) + 0.0
    return np.array2string(mm, precision=1, suppress_small=True) + " mm"


def _wrap(angle: Any) -> Any:
    """Angles wrapped to (-pi, pi]."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def _describe(value: Any) -> str:
    """What a wrong answer is (its type, and shape for arrays), without its numbers."""
    arr = np.asarray(value, dtype=object) if isinstance(value, (list, tuple)) else value
    shape = getattr(arr, "shape", None)
    kind = type(value).__name__
    return f"a {kind} of shape {shape}" if shape else f"a {kind}"


def _other_robot(robot: DeltaRobot) -> DeltaRobot:
    """A second robot with other proportions, to catch hard-coded numbers."""
    return robot.replace(
        base_radius=1.3 * robot.base_radius,
        platform_radius=0.6 * robot.platform_radius,
        upper_arm=1.1 * robot.upper_arm,
        forearm=1.15 * robot.forearm,
        name=f"{robot.name} (modified: other radii and lengths)",
    )


def _scalar(value: Any) -> float | None:
    """One float (finite or not), or None for anything that is not one number."""
    if value is None or isinstance(value, (bool, np.bool_)) or callable(value):
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.size != 1:
        return None
    return float(arr.reshape(-1)[0])


# ------------------------------------------------------------------ one arm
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


def _ik_variants(robot: DeltaRobot, p: np.ndarray, i: int,
                 expected: float) -> list[tuple[float, str, str, str]]:
    """Typical wrong answers for arm ``i`` at ``p``.

    Each is (value, what differs, first hint: where to look, second hint: more).
    """
    R, r = robot.base_radius, robot.platform_radius
    other = ik(robot, p, check_limits=False)
    arms = ("this is the angle of another arm",
            "which azimuth did you use for arm i?",
            "in code the arms are numbered i = 0, 1, 2 (the text says 1, 2, 3): use "
            "robot.azimuths[i]")
    return [
        (_arm_angle(robot, p, i, knee_out=False),
         "your angle is on the other branch, knee-in",
         "compare the two elbows of the branch figure",
         "the book's robot works knee-out, with the elbow on the outer side of the line "
         "from the joint to the platform joint: which sign in eq-ik-branches is that?"),
        (math.degrees(expected), "your angle looks like degrees",
         "the library works in radians",
         "np.arccos and np.arctan2 already return radians: do not convert"),
        (-expected, "your angle has the wrong sign",
         "positive theta swings the elbow DOWN",
         "in the arm's plane the elbow is at (L cos theta, -L sin theta)"),
        (_arm_angle(robot, p, i, z_sign=-1.0),
         "the direction to the platform joint is measured the wrong way up",
         "look at the sign of z in beta",
         "the platform is below the base (z < 0) and theta is measured downwards: "
         "beta must be positive for a point below the joint"),
        (_arm_angle(robot, p, i, offset=R),
         "the shift of p misses the platform radius",
         "the forearm ends at the platform joint p + r u_i, not at p",
         "both radii enter the shift of eq-ik-arm-frame"),
        (_arm_angle(robot, p, i, offset=R + r),
         "the platform radius enters the shift with the wrong sign",
         "the platform joint p + r u_i lies further out than p",
         "it is therefore closer to the actuated joint R u_i, not farther from it"),
        (_arm_angle(robot, p, i, offset=0.0),
         "the origin is still at the centre of the base",
         "the cosine rule works in a triangle with a corner at the actuated joint",
         "express the platform joint relative to R u_i first, eq-ik-arm-frame"),
        (_arm_angle(robot, p, i, use_y=False),
         "your forearm has its full length in the arm's plane",
         "the platform joint is generally out of the arm's plane",
         "seen in the arm's plane the forearm looks shorter, eq-ik-leff"),
        (float(other[(i + 1) % 3]), *arms),
        (float(other[(i - 1) % 3]), *arms),
    ]


def _as_angle(value: Any) -> tuple[float | None, str | None]:
    """A student's return value as one float, or a message saying what it is."""
    if value is None:
        return None, "is None: did you forget to return theta?"
    if isinstance(value, (bool, np.bool_)):
        return None, "should be a number (an angle in rad), got a boolean"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None, f"should be a number (an angle in rad), got {_describe(value)}"
    if arr.size == 3:
        return None, ("has 3 numbers: return only the angle of arm i (one float), not "
                      "all three")
    if arr.size != 1:
        return None, f"should be one number, got an array of shape {arr.shape}"
    return float(arr.reshape(-1)[0]), None


_IK_GENERIC = (
    "check each step against the chapter's equations: the shift to the actuated joint, "
    "the projected forearm, the cosine rule, the branch",
    "print your x, y, z for this p and arm and compare them with "
    "deltalib.kinematics.arm_frame(robot, p[None]) (each is an array, one entry per "
    "arm); if they agree, the error is in l_eff, alpha or beta",
)


def check_ik_arm(func: Callable[[DeltaRobot, np.ndarray, int], float],
                 robot: DeltaRobot | str | None = None, *, n_points: int = 8,
                 hint: int = 1) -> bool:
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
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if every angle agrees with :func:`deltalib.ik` to 1e-7 rad (modulo
        2 pi). Otherwise False, after printing the first point and arm that differ,
        how far off the angle is and a hint that names the likely mistake.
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
                if got is None:
                    return fail(f"the result {at} {problem}",
                                "return one float, the angle theta_i in rad")
                if k_robot == 1 and not (math.isfinite(got)
                                         and abs(float(_wrap(got - theta[i]))) <= 1e-7):
                    return fail(f"{_HARD_CODED[0]} (the robot was {rob.name}, {at})",
                                tiered_hint((_HARD_CODED[1], _HARD_CODED[1] + "; the "
                                             "robot's attributes are read inside your "
                                             "function, from its robot argument"), hint))
                if not math.isfinite(got):
                    return fail(f"the result {at} is {got}, though the point is reachable",
                                tiered_hint((
                                    "the argument of arccos must lie in [-1, 1] at a "
                                    "reachable point: check l_eff and the cosine rule",
                                    "print rho, L and l_eff for this point: they are the "
                                    "three sides of a triangle, so each is at most the "
                                    "sum of the other two"), hint))
                expected = float(theta[i])
                if abs(float(_wrap(got - expected))) <= 1e-7:
                    continue
                msg = (f"{at} your angle is not the knee-out angle of ik: it is "
                       + miss_text(got, expected, atol=1e-7, unit=" rad"))
                for candidate, what, first, second in _ik_variants(rob, p, i, expected):
                    if math.isfinite(candidate) and abs(float(_wrap(got - candidate))) < 1e-6:
                        return fail(f"{at} {what}", tiered_hint((first, second), hint))
                return fail(msg, tiered_hint(_IK_GENERIC, hint))
    return succeed(
        f"your arm IK agrees with deltalib.ik for the 3 arms at {2 * n_points} points "
        f"of two robots' workspaces"
    )


# ------------------------------------------------------------------ axis bottom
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


def _axis_robots(robot: DeltaRobot) -> list[DeltaRobot]:
    """The notebook's robot, one with other dimensions, and one with a lower limit."""
    return [robot, _other_robot(robot),
            robot.replace(theta_max=math.radians(70.0),
                          name=f"{robot.name} (modified: theta_max = 70 deg)")]


def _axis_formula_robots(robot: DeltaRobot) -> list[DeltaRobot]:
    """Robots whose joint limit binds at the bottom of the axis, and one where it does not."""
    return [*_axis_robots(robot),
            robot.replace(theta_max=math.radians(150.0),
                          name=f"{robot.name} (modified: theta_max = 150 deg)")]


def _axis_diagnosis(rob: DeltaRobot, z: float, expected: float,
                    tol: float) -> tuple[str, str, str] | None:
    """(what is wrong, first hint, second hint) for a typical wrong height, or None."""
    z_home = float(fk(rob, np.zeros(3))[2])
    z_start = -(rob.upper_arm + rob.forearm)
    if z > 0 and abs(-z - expected) <= tol:
        return ("your height is above the base",
                "the platform hangs below the base, so z is negative",
                "the frame has z up and its origin in the base plane")
    if abs(1e-3 * z - expected) <= tol:
        return ("your height looks like millimetres", "deltalib works in metres",
                "give z in m; fk and reachable take and return metres")
    free = _axis_bottom_reference(rob, check_limits=False)
    if abs(z - free) <= tol and abs(free - expected) > tol:
        return ("your height is the lowest point when the joint limits are ignored",
                "keep the joint limits: near the bottom an arm reaches theta_max",
                "reachable(robot, p) checks the joint limits unless check_limits=False; "
                "with them, the bottom is where an upper arm reaches robot.theta_max")
    if abs(z - z_start) <= tol:
        return ("your height is the unreachable starting guess -(L + l)",
                "return the reachable end of the bracket",
                "the loop must halve the bracket many times before you return z_in")
    if abs(z - z_home) <= tol:
        return ("your height is the home pose's, the starting guess",
                "the bracket never moved",
                "inside the loop, move z_in down to z_mid when z_mid is reachable, "
                "otherwise move z_out up to z_mid")
    return None


def _check_axis_function(func: Any, robots: list[DeltaRobot], *, tol: float, what: str,
                         generic: tuple[str, str], hint: int) -> bool | None:
    """Run ``func`` on each robot; False after a message, None if all are right."""
    if not callable(func):
        kind = type(func).__name__
        return fail(f"{what.split('(')[0]} should be a function of the robot, got {kind}"
                    " (a number cannot be tried on other robots)",
                    f"pass the function itself: the check calls {what} on several robots")
    answers: list[float] = []
    for k, rob in enumerate(robots):
        with np.errstate(all="ignore"):
            ok, value = call_student(func, rob, what=what)
        if not ok:
            return False
        where = f"for the robot {rob.name!r}"
        if value is None:
            return fail(f"{what} returned None {where}: did you forget to return z?",
                        "end the function with return and the height in m")
        z = _scalar(value)
        if z is None:
            return fail(f"{what} {where} should return one number (the height z in m), "
                        f"got {_describe(value)}",
                        "return only z, not the point (0, 0, z)")
        if not math.isfinite(z):
            return fail(f"{what} {where} returned {z}",
                        tiered_hint(("every number in the computation must stay finite",
                                     "a square root of a negative number or a division "
                                     "by zero gives nan or inf: print the pieces"), hint))
        expected = _axis_bottom_reference(rob)
        if abs(z - expected) <= tol:
            answers.append(z)
            continue
        if k > 0 and any(abs(z - a) <= 1e-12 for a in answers):
            first = robots[0]
            if (rob.base_radius, rob.upper_arm) == (first.base_radius, first.upper_arm):
                return fail(f"{what} {where} returned the same height as for the first "
                            "robot, which has the same lengths and another joint limit",
                            tiered_hint((
                                "does your answer depend on robot.theta_max?",
                                "at the bottom of the axis an upper arm is at its limit "
                                "theta_max (or, if the limit is large, arm and forearm "
                                "are in line): the height depends on which"), hint))
            return fail(f"{what} {where} returned the same height as for the first robot",
                        tiered_hint(_HARD_CODED, hint))
        diagnosis = _axis_diagnosis(rob, z, expected, tol)
        if diagnosis is not None:
            wrong, first, second = diagnosis
            return fail(f"{what} {where}: {wrong}", tiered_hint((first, second), hint))
        miss = miss_text(1e3 * z, 1e3 * expected, atol=1e3 * tol, unit=" mm")
        return fail(f"{what} {where} is {miss}", tiered_hint(generic, hint))
    return None


def check_axis_bottom(func: Callable[[DeltaRobot], Any],
                      robot: DeltaRobot | str | None = None, *, tol: float = 1e-5,
                      hint: int = 1) -> bool:
    """Check a function that finds the lowest reachable height on the central axis.

    ``func(robot)`` must return the lowest ``z`` (m) such that ``(0, 0, z)`` is
    reachable within the joint limits, found by bisection. The check runs it on the
    notebook's robot, on a robot with other dimensions and on one with a lower
    joint limit, so a number that is right for one robot does not pass.

    Parameters
    ----------
    func : callable
        The student's function ``axis_bottom(robot) -> float``.
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    tol : float, default 1e-5
        Accepted error in m (0.01 mm).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``func`` is within ``tol`` of the bisection answer with joint limits
        on every robot; otherwise False, after printing what is wrong and a hint.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    generic = ("your height is reachable but not the lowest, or not reachable: the "
               "bracket did not close on the edge",
               "keep halving until z_in - z_out is below 1e-6 m; z_in must only ever "
               "take reachable heights and z_out unreachable ones, and you return z_in")
    result = _check_axis_function(func, _axis_robots(robot), tol=tol,
                                  what="axis_bottom(robot)", generic=generic, hint=hint)
    if result is not None:
        return result
    return succeed("your bisection finds the lowest reachable point of the axis on three "
                   f"robots (within {1e3 * tol:.2g} mm)")


def check_axis_formula(func: Callable[[DeltaRobot], Any],
                       robot: DeltaRobot | str | None = None, *, tol: float = 1e-7,
                       hint: int = 1) -> bool:
    """Check a closed form for the lowest reachable height on the central axis.

    ``func(robot)`` must return, without a search, the lowest ``z`` (m) of the
    central axis that the robot reaches within its joint limits. It is compared with
    the bisection answer on four robots: the notebook's, one with other dimensions,
    one with ``theta_max = 70`` deg and one with ``theta_max = 150`` deg, where the
    joint limit no longer binds.

    Parameters
    ----------
    func : callable
        The student's function ``axis_bottom_formula(robot) -> float``.
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    tol : float, default 1e-7
        Accepted error in m.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with the bisection to ``tol`` on the four robots.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    generic = ("your height differs from the bisection's: which configuration is the "
               "robot in at the bottom, and does it hold for every theta_max?",
               "at the bottom either an upper arm is at its limit robot.theta_max, or "
               "each upper arm and its forearm are in line; write the closure of one "
               "arm in its plane (the platform joint is at x = -(R - r)) for the case "
               "that applies, and take the lower root")
    result = _check_axis_function(func, _axis_formula_robots(robot), tol=tol,
                                  what="axis_bottom_formula(robot)", generic=generic,
                                  hint=hint)
    if result is not None:
        return result
    return succeed("your closed form agrees with the bisection on four robots, with the "
                   "joint limit binding and not binding")


# ------------------------------------------------------------------ how many solutions
#: The options of :func:`check_ik_count_choice`: how many joint-angle triples put the
#: platform centre at one point well inside the reachable region (limits ignored).
IK_COUNT_OPTIONS: dict[str, str] = {
    "a": "One: the knee-in angles describe the same pose as the knee-out ones.",
    "b": "Two: all three arms knee-out, or all three knee-in.",
    "c": "Eight: each arm takes knee-out or knee-in on its own, 2 x 2 x 2.",
    "d": "Infinitely many: each forearm can turn about the line from its elbow to its "
         "platform joint.",
}

_COUNT_FEEDBACK = {
    "a": ("knee-in puts the elbow elsewhere, at another angle theta_i, as the branch "
          "figure shows: it is another pose of the arm with the same platform position",
          "look at the two angles of the branch figure: are they equal?"),
    "b": ("nothing ties the branches of different arms together",
          "the closure equation of arm i contains theta_i only, so each arm picks its "
          "branch independently of the other two"),
    "d": ("turning a forearm about that line moves neither its elbow nor its platform "
          "joint, so it does not change theta_i",
          "in the arm's plane the elbow lies on two circles: how many points can two "
          "circles share?"),
}


def check_ik_count_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`IK_COUNT_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True for the right letter.
    """
    return grade_choice(
        answer, IK_COUNT_OPTIONS, "c", _COUNT_FEEDBACK, hint=hint,
        first_hint="the closure equation of each arm contains one angle only",
        success="the three arms are independent, and each has two elbow positions in "
                "its plane, so up to 2 x 2 x 2 = 8 triples; the robot is assembled "
                "knee-out and stays in one of them.",
    )
