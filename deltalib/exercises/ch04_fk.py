"""Checks for the exercises of chapter 4 (Forward kinematics).

* :func:`check_sphere_centres`: the three "virtual" sphere centres, the elbows
  shifted by ``-r u_i``, for given joint angles;
* :func:`check_fk`: a student's forward kinematics ``my_fk(robot, theta) -> p``
  (linear elimination and a quadratic), compared with :func:`deltalib.fk`;
* :func:`check_collinear_choice`: what three spheres of equal radius share when their
  centres are distinct and on one line (a choice among :data:`COLLINEAR_OPTIONS`);
* :func:`check_shortest_forearm`: a function ``shortest_forearm(robot, theta)``, the
  shortest forearm with which the three forearms still meet at a pose.

Test poses are the home pose ``theta = 0`` (where all sphere centres are at the same
height, which breaks some elimination orders) and poses drawn from the robot's
workspace with :func:`deltalib.sample_workspace`; then a robot with other dimensions
catches hard-coded numbers. When an answer is wrong the check recomputes the typical
mistakes (upper solution, elbows not shifted, shift of the wrong sign, millimetres,
...) and names the one that matches. A message says what differs and where, never the
expected value; ``hint=2`` gives a more detailed hint than the default ``hint=1``.
Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False; none raises on a wrong answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..kinematics import elbow_positions, fk, fk_both, sample_workspace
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
    "COLLINEAR_OPTIONS",
    "check_collinear_choice",
    "check_fk",
    "check_shortest_forearm",
    "check_sphere_centres",
]

_HARD_CODED = ("did you hard-code a length?",
               "use robot.base_radius, robot.platform_radius, robot.upper_arm and "
               "robot.forearm inside your function, never one robot's numbers")

_EZ = np.array([0.0, 0.0, 1.0])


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


def _poses(robot: DeltaRobot, n: int, seed: int) -> NDArray[np.float64]:
    """The home pose followed by ``n - 1`` poses from the workspace, rad."""
    _, theta = sample_workspace(robot, max(n - 1, 1), seed=seed)
    return np.vstack([np.zeros((1, 3)), theta[: n - 1]])


def _fmt_deg(theta: NDArray[np.float64]) -> str:
    deg = np.round(np.degrees(theta), 2) + 0.0
    return np.array2string(deg, precision=2, suppress_small=True) + " deg"


def _fmt_mm(x: NDArray[np.float64]) -> str:
    mm = np.round(1e3 * np.asarray(x), 2) + 0.0
    return np.array2string(mm, precision=2, suppress_small=True) + " mm"


def _sphere_intersections(centres: ArrayLike, radius: float
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Both points at distance ``radius`` from three points (or None if none).

    Computed through the circumcentre of the triangle of the centres, as in
    :func:`deltalib.kinematics.fk`; used by the checks to build typical wrong
    answers (spheres around unshifted elbows, ...).

    Parameters
    ----------
    centres : array_like, shape (3, 3)
        One centre per row, in m.
    radius : float
        The common radius, in m.

    Returns
    -------
    (low, high) or None
        The intersection below and above the plane of the centres, in m; None if
        the spheres do not meet or the centres are collinear.
    """
    c = np.asarray(centres, dtype=float)
    a, b = c[0] - c[2], c[1] - c[2]
    n = np.cross(a, b)
    n2 = float(n @ n)
    if not n2 > 1e-24:
        return None
    rel = ((a @ a) * np.cross(b, n) + (b @ b) * np.cross(n, a)) / (2 * n2)
    h2 = radius**2 - float(rel @ rel)
    if h2 < 0:
        return None
    unit = n / np.sqrt(n2)
    if unit[2] < 0:
        unit = -unit
    centre = c[2] + rel
    h = np.sqrt(h2)
    return centre - h * unit, centre + h * unit


def _centres(robot: DeltaRobot, theta: NDArray[np.float64], shift: float) -> NDArray[np.float64]:
    """Elbows moved radially by ``shift`` (``-r`` is right)."""
    return elbow_positions(robot, theta) + shift * robot.arm_directions


# ---------------------------------------------------------------- sphere centres
_CENTRE_GENERIC = (
    "compare your rows with eq-fk-centres: the elbow of arm i, then the shift by the "
    "platform radius",
    "print your elbow of arm 0 at theta = 0: it should be at distance R + L from the "
    "axis, in the base plane; then check the shift by -r u_i and the height "
    "-L sin(theta_i)",
)


def _centre_diagnosis(robot: DeltaRobot, theta: NDArray[np.float64],
                      got: NDArray[np.float64] | None) -> tuple[str, str, str] | None:
    """(what differs, first hint, second hint) for a typical wrong answer, or None."""
    R, r, L = robot.base_radius, robot.platform_radius, robot.upper_arm
    u = robot.arm_directions
    right = _centres(robot, theta, -r)
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    mixed = ("the arms are mixed up", "row i belongs to arm i",
             "use robot.azimuths[i] and theta[i] together, for the same i")
    candidates = [
        (elbow_positions(robot, theta),
         ("these are the elbows themselves", "shift each elbow by -r u_i",
          "the platform CENTRE, not the platform joint, must be at distance l from "
          "the sphere centre")),
        (_centres(robot, theta, +r),
         ("the shift has the wrong sign", "the platform joint is at p + r u_i",
          "so the centre is the elbow MINUS r u_i")),
        ((R - r) * u + L * (c * u + s * _EZ),
         ("the heights have the wrong sign", "positive theta swings the elbow down",
          "the elbow is at height -L sin(theta_i)")),
        (right.T,
         ("rows and columns are swapped", "row i must be the centre of arm i",
          "use np.array([c0, c1, c2]) or np.vstack, not np.column_stack")),
        (-r * u + L * (c * u - s * _EZ),
         ("the base radius is missing", "the actuated joint sits at R u_i",
          "the elbow is R u_i + L (...), so the centre starts from (R - r) u_i")),
        (_centres(robot, np.radians(theta), -r),
         ("theta was converted again", "theta is already in radians",
          "do not convert it with np.radians")),
        (_centres(robot, theta[[1, 2, 0]], -r), mixed),
        (_centres(robot, theta[[2, 0, 1]], -r), mixed),
    ]
    if got is not None and got.shape == (3, 3) and np.allclose(got, 1e3 * right, atol=1e-6):
        return ("your centres look like millimetres", "deltalib works in metres",
                "the robot's lengths are in m: do not scale them")
    for candidate, texts in candidates:
        if close(got, candidate, atol=1e-9):
            return texts
    return None


def check_sphere_centres(func: Callable[[DeltaRobot, NDArray[np.float64]], Any],
                         robot: DeltaRobot | str | None = None, *, n_poses: int = 6,
                         hint: int = 1) -> bool:
    """Check a student's sphere centres ``func(robot, theta) -> (3, 3)``.

    Row ``i`` must be ``E_i - r u_i``: the elbow of arm ``i`` shifted towards the
    axis by the platform radius, in m.

    Parameters
    ----------
    func : callable
        The student's function ``(robot, theta) -> array of shape (3, 3)``.
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    n_poses : int, default 6
        Number of test poses per robot (the first is the home pose).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if every centre agrees to 1e-9 m; otherwise False, after printing the
        first pose and arm that differ, by how much, and a hint naming the likely
        mistake.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    shape_hint = "return an array of shape (3, 3): one row (x, y, z) per arm, in m"
    for k_robot, rob in enumerate((robot, _other_robot(robot))):
        for theta in _poses(rob, n_poses, seed=11 + k_robot):
            with np.errstate(all="ignore"):
                ok, value = call_student(func, rob, theta.copy(),
                                         what="my_sphere_centres(robot, theta)")
            if not ok:
                return False
            at = f"at theta = {_fmt_deg(theta)}"
            if value is None:
                return fail(f"the result {at} is None: did you forget to return it?",
                            shape_hint)
            got = array_or_none(value)
            if got is None:
                return fail(f"the result {at} should be an array of numbers, got "
                            + _describe(value), shape_hint)
            if got.shape != (3, 3):
                return fail(f"the result {at} has shape {got.shape}, expected (3, 3): one "
                            "row (x, y, z) per arm", shape_hint)
            expected = _centres(rob, theta, -rob.platform_radius)
            if close(got, expected, atol=1e-9):
                continue
            if not np.all(np.isfinite(got)):
                return fail(f"the result {at} contains NaN or inf",
                            tiered_hint(_CENTRE_GENERIC, hint))
            if k_robot == 1:
                return fail(f"{at} your centres are wrong for {rob.name}, though right on "
                            "the notebook's robot", tiered_hint(_HARD_CODED, hint))
            err = np.linalg.norm(got - expected, axis=1)
            i = int(np.argmax(err))
            diagnosis = _centre_diagnosis(rob, theta, got)
            if diagnosis is not None:
                what, first, second = diagnosis
                return fail(f"{at} {what}", tiered_hint((first, second), hint))
            return fail(f"{at} your centre of arm i = {i} is off by about "
                        f"{1e3 * err[i]:.1g} mm (the check allows 1e-06 mm)",
                        tiered_hint(_CENTRE_GENERIC, hint))
    return succeed(
        f"your sphere centres agree with the elbows shifted by -r u_i at {2 * n_poses} "
        "poses of two robots"
    )


# ------------------------------------------------------------------- full FK
_FK_GENERIC = (
    "test the pieces one by one: does fk(robot, theta) satisfy your two linear "
    "equations M p = w, and your quadratic in z?",
    "with p = fk(robot, theta), print M @ p - w (zero if the planes are right) and "
    "a z^2 + b z + c at z = p[2] (zero if the quadratic is right); the first that is "
    "not zero holds the mistake",
)

_HOME_HINT = (
    "at the home pose all three sphere centres are at the same height: which "
    "denominator of yours is then zero?",
    "solve the linear equations for x and y (their 2 x 2 determinant involves only x "
    "and y differences) and keep z as the unknown of the quadratic",
)


def _fk_diagnosis(robot: DeltaRobot, theta: NDArray[np.float64],
                  got: NDArray[np.float64] | None) -> tuple[str, str, str] | None:
    """(what differs, first hint, second hint) for a typical wrong answer, or None."""
    r, ell = robot.platform_radius, robot.forearm
    low, high = fk_both(robot, theta)
    if close(got, high, atol=1e-7):
        return ("this is the other intersection, above the plane of the sphere centres",
                "the platform hangs below the elbows",
                "take the root of the quadratic with the smaller z")
    if got is not None and got.shape == (3,) and np.allclose(got, 1e3 * low, atol=1e-4):
        return ("your point looks like millimetres", "deltalib works in metres",
                "the robot's lengths are in m: do not scale the result")
    for shift, texts in (
        (0.0, ("you intersected spheres around the elbows themselves",
               "shift each elbow by -r u_i first",
               "the sphere of radius l around E_i - r u_i contains the platform centre")),
        (+r, ("the shift of the elbows has the wrong sign",
              "the platform joint is at p + r u_i",
              "the sphere centres are E_i - r u_i")),
    ):
        sol = _sphere_intersections(_centres(robot, theta, shift), ell)
        if sol is not None and any(close(got, s, atol=1e-7) for s in sol):
            return texts
    sol = _sphere_intersections(_centres(robot, np.radians(theta), -r), ell)
    if sol is not None and any(close(got, s, atol=1e-7) for s in sol):
        return ("theta was converted again", "theta is already in radians",
                "do not convert it with np.radians")
    return None


def check_fk(func: Callable[[DeltaRobot, NDArray[np.float64]], Any],
             robot: DeltaRobot | str | None = None, *, n_poses: int = 8,
             hint: int = 1) -> bool:
    """Check a student's forward kinematics ``func(robot, theta) -> p``.

    ``p`` (shape (3,), m) must be the platform centre, the lower intersection of
    the three spheres of radius ``l`` around the shifted elbows. It is compared
    with :func:`deltalib.fk` at the home pose and at poses from the workspace, on
    the notebook's robot and then on a robot with other dimensions.

    Parameters
    ----------
    func : callable
        The student's function ``(robot, theta) -> array of shape (3,)``.
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    n_poses : int, default 8
        Number of test poses per robot (the first is the home pose).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if every position agrees to 1e-7 m; otherwise False, after printing
        the first pose that differs, by how much, and a hint naming the likely
        mistake.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    shape_hint = "return the lower solution only, a point of shape (3,), in m"
    for k_robot, rob in enumerate((robot, _other_robot(robot))):
        for theta in _poses(rob, n_poses, seed=21 + k_robot):
            at = f"at theta = {_fmt_deg(theta)}"
            home = not np.any(theta)
            if callable(func) and home:
                try:
                    with np.errstate(all="ignore"):
                        value = func(rob, theta.copy())
                except Exception as exc:  # noqa: BLE001 - any student error becomes feedback
                    return fail(f"my_fk(robot, theta) raised {type(exc).__name__} {at} "
                                f"(the home pose): {exc}", tiered_hint(_HOME_HINT, hint))
            else:
                with np.errstate(all="ignore"):
                    ok, value = call_student(func, rob, theta.copy(),
                                             what="my_fk(robot, theta)")
                if not ok:
                    return False
            if value is None:
                return fail(f"the result {at} is None: did you forget to return p?",
                            shape_hint)
            got = array_or_none(value)
            if got is None:
                return fail(f"the result {at} should be an array of numbers, got "
                            + _describe(value), shape_hint)
            if got.shape in {(2, 3), (3, 2)}:
                return fail(f"the result {at} has shape {got.shape}: both solutions?",
                            shape_hint)
            if got.shape != (3,):
                return fail(f"the result {at} has shape {got.shape}, expected (3,): the "
                            "point (x, y, z)", shape_hint)
            expected = fk(rob, theta)
            if close(got, expected, atol=1e-7):
                continue
            if not np.all(np.isfinite(got)):
                return fail(f"the result {at} contains NaN or inf",
                            tiered_hint(_HOME_HINT if home else (
                                "a square root of a negative number or a division by "
                                "zero",
                                "the discriminant of the quadratic is positive at a "
                                "reachable pose: check its coefficients"), hint))
            if k_robot == 1:
                return fail(f"{at} your point is wrong for {rob.name}, though right on "
                            "the notebook's robot", tiered_hint(_HARD_CODED, hint))
            diagnosis = _fk_diagnosis(rob, theta, got)
            if diagnosis is not None:
                what, first, second = diagnosis
                return fail(f"{at} {what}", tiered_hint((first, second), hint))
            err = float(np.linalg.norm(got - expected))
            return fail(f"{at} your platform centre is off by about {1e3 * err:.1g} mm "
                        "(the check allows 1e-04 mm)", tiered_hint(_FK_GENERIC, hint))
    return succeed(
        f"your forward kinematics agrees with deltalib.fk at {2 * n_poses} poses of two "
        "robots, including the home pose"
    )


# ------------------------------------------------------------------ collinear centres
#: The options of :func:`check_collinear_choice`: the points at distance l from three
#: distinct sphere centres on one line.
COLLINEAR_OPTIONS: dict[str, str] = {
    "a": "Two points, mirror images of each other across the line.",
    "b": "A whole circle of points around the line.",
    "c": "No point at all, whatever the radius l.",
    "d": "Exactly one point, if l is the distance between the outer centres.",
}

_COLLINEAR_FEEDBACK = {
    "a": ("two mirror images are what three centres NOT on one line give; on a line, "
          "turning a solution about the line would give a third one",
          "a point at equal distance from two centres lies on the plane that bisects "
          "them: draw those planes for two pairs of centres on one line"),
    "b": ("a point of a circle around the line is at the same distance from every "
          "centre only if the centres are at the same place along the line",
          "a point at distance rho from the line and at position s along it is at "
          "distance sqrt(rho^2 + (s - s_i)^2) from the centre at s_i: can that be the "
          "same for three different s_i?"),
    "d": ("the midpoint of the outer centres is at distance l from those two, but "
          "not from the middle centre",
          "equidistant from two centres means on their bisecting plane: where do the "
          "bisecting planes of two different pairs meet?"),
}


def check_collinear_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`COLLINEAR_OPTIONS` (a letter).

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
        answer, COLLINEAR_OPTIONS, "c", _COLLINEAR_FEEDBACK, hint=hint,
        first_hint="where are the points at equal distance from two of the centres?",
        success="the points equidistant from two centres form the plane that bisects "
                "them, perpendicular to the line; two different pairs give two parallel, "
                "distinct planes, which never meet. A circle of solutions needs two "
                "centres to coincide.",
    )


# ------------------------------------------------------------------ shortest forearm
def _circumradius(c: NDArray[np.float64]) -> float:
    """Radius of the circle through the three rows of ``c`` (inf if they are in line)."""
    a, b = c[0] - c[2], c[1] - c[2]
    n = np.cross(a, b)
    n2 = float(n @ n)
    if not n2 > 0:
        return math.inf
    rel = ((a @ a) * np.cross(b, n) + (b @ b) * np.cross(n, a)) / (2 * n2)
    return float(np.linalg.norm(rel))


def _forearm_variants(robot: DeltaRobot, theta: NDArray[np.float64]
                      ) -> list[tuple[float, tuple[str, str, str]]]:
    """Typical wrong answers at ``theta``: (value, (what, first hint, second hint))."""
    r = robot.platform_radius
    c = _centres(robot, theta, -r)
    centroid = c.mean(axis=0)
    sides = [np.linalg.norm(c[i] - c[j]) for i, j in ((0, 1), (1, 2), (2, 0))]
    flat = c.copy()
    flat[:, 2] = 0.0
    low, high = fk_both(robot, theta)
    return [
        (float(np.max(np.linalg.norm(c - centroid, axis=1))),
         ("you measured from the centroid of the centres",
          "the centroid is equidistant from the vertices only for an equilateral "
          "triangle (the home pose)",
          "the solutions lie on the line through the circumcentre, the point of the "
          "triangle's plane at the same distance from all three vertices")),
        (_circumradius(elbow_positions(robot, theta)),
         ("you used the elbows, not the sphere centres",
          "the spheres are centred on the elbows shifted by -r u_i",
          "use the centres of eq-fk-centres")),
        (_circumradius(_centres(robot, theta, +r)),
         ("the centres are shifted the wrong way", "the centres are E_i - r u_i",
          "the platform joint is at p + r u_i, so the centre is the elbow minus r u_i")),
        (0.5 * max(sides),
         ("half the longest side is the smallest sphere around the centres, not what "
          "decides whether the spheres meet",
          "the solutions lie on the line through the circumcentre, perpendicular to "
          "the triangle",
          "the point of that line nearest to the centres is the circumcentre itself: "
          "what is its distance to them?")),
        (_circumradius(flat),
         ("you used the centres projected on the horizontal plane",
          "the triangle of the centres is generally tilted",
          "compute the circumcentre in 3-D, eq-fk-circumcentre")),
        (2 * _circumradius(c),
         ("this is the diameter", "the forearm must reach from the circumcentre to a "
          "vertex", "a radius, not a diameter")),
        (float(np.linalg.norm(low - high) / 2),
         ("this is the height h of the solutions above the circumcentre",
          "h is computed with the robot's own forearm length",
          "the shortest forearm is the one for which h = 0")),
        (robot.forearm,
         ("this is the robot's own forearm length",
          "the answer depends on the pose, not on robot.forearm",
          "with a forearm shorter than robot.forearm the spheres may still meet: "
          "down to which length?")),
    ]


def check_shortest_forearm(func: Callable[[DeltaRobot, NDArray[np.float64]], Any],
                           robot: DeltaRobot | str | None = None, *, n_poses: int = 6,
                           hint: int = 1) -> bool:
    """Check ``func(robot, theta)``, the shortest forearm with which a pose closes.

    For the joint angles ``theta`` (rad) the three spheres of radius ``l`` around
    the sphere centres meet if and only if ``l`` is at least the circumradius of the
    triangle of the centres; ``func`` must return that length in m. It is compared
    at the home pose and at workspace poses of the notebook's robot and of a robot
    with other dimensions.

    Parameters
    ----------
    func : callable
        The student's function ``shortest_forearm(robot, theta) -> float``.
    robot : DeltaRobot or str, optional
        The notebook's robot (default: the book's default robot).
    n_poses : int, default 6
        Number of test poses per robot (the first is the home pose).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if every length agrees to a relative 1e-7.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    generic = ("the spheres meet when the forearm reaches from the line of the "
               "solutions to the centres: where on that line is it shortest?",
               "eq-fk-circumcentre: the solutions are p = o -+ h n, with h^2 = l^2 - "
               "|o - c_3|^2; which l makes h = 0?")
    right: list[float] = []
    for k_robot, rob in enumerate((robot, _other_robot(robot))):
        for theta in _poses(rob, n_poses, seed=31 + k_robot):
            at = f"at theta = {_fmt_deg(theta)}"
            with np.errstate(all="ignore"):
                ok, value = call_student(func, rob, theta.copy(),
                                         what="shortest_forearm(robot, theta)")
            if not ok:
                return False
            if value is None:
                return fail(f"the result {at} is None: did you forget to return it?",
                            "return one number, a length in m")
            if isinstance(value, (bool, np.bool_)):
                got = None
            else:
                arr = array_or_none(value)
                got = float(arr.reshape(-1)[0]) if arr is not None and arr.size == 1 else None
            if got is None:
                return fail(f"the result {at} should be one number (a length in m), got "
                            + _describe(value),
                            "return a float, not the centre or the three distances")
            if not math.isfinite(got):
                return fail(f"the result {at} is {got}", tiered_hint((
                    "the centres are not in line at this pose, so no division is by zero",
                    "print the cross product n = a x b and |n|^2: it is not zero here"),
                    hint))
            expected = _circumradius(_centres(rob, theta, -rob.platform_radius))
            if abs(got - expected) <= 1e-7 * expected:
                right.append(got)
                continue
            if k_robot == 1:
                return fail(f"{at} your length is wrong for {rob.name}, though right on "
                            "the notebook's robot", tiered_hint(_HARD_CODED, hint))
            if any(abs(got - g) <= 1e-12 for g in right):
                return fail(f"{at} your length is the same as at an earlier pose, where it "
                            "was right", tiered_hint((
                                "the answer must change with theta",
                                "compute it from the sphere centres of this theta, not "
                                "from a number"), hint))
            for candidate, (what, first, second) in _forearm_variants(rob, theta):
                if math.isfinite(candidate) and abs(got - candidate) <= 1e-7 * abs(candidate):
                    return fail(f"{at} {what}", tiered_hint((first, second), hint))
            if abs(got - 1e3 * expected) <= 1e-4 * expected:
                return fail(f"{at} your length looks like millimetres",
                            "deltalib works in metres")
            return fail(f"{at} your length is "
                        + miss_text(got, expected, rtol=1e-7), tiered_hint(generic, hint))
    return succeed(f"your shortest forearm is the circumradius of the sphere centres at "
                   f"{2 * n_poses} poses of two robots")
