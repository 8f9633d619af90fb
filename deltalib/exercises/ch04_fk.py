"""Checks for the exercises of chapter 4 (Forward kinematics).

* :func:`check_sphere_centres`: the three "virtual" sphere centres, the elbows
  shifted by ``-r u_i``, for given joint angles;
* :func:`check_fk`: a student's forward kinematics ``my_fk(robot, theta) -> p``
  (linear elimination and a quadratic), compared with :func:`deltalib.fk`.

Test poses are the home pose ``theta = 0`` (where all sphere centres are at the same
height, which breaks some elimination orders) and poses drawn from the robot's
workspace with :func:`deltalib.sample_workspace`; then a robot with other dimensions
catches hard-coded numbers. When an answer is wrong the check recomputes the typical
mistakes (upper solution, elbows not shifted, shift of the wrong sign, millimetres,
...) and names the one that matches. Each check prints ``Correct: ...`` and returns
True, or prints ``Not yet: ...`` and a ``Hint: ...`` and returns False; none raises
on a wrong answer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..kinematics import elbow_positions, fk, fk_both, sample_workspace
from ..robot import DeltaRobot
from ._common import array_or_none, call_student, close, fail, resolve_robot, succeed

__all__ = ["check_fk", "check_sphere_centres"]

_EZ = np.array([0.0, 0.0, 1.0])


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
_CENTRE_STEPS = (
    "row i is E_i - r u_i = (R - r) u_i + L (cos theta_i u_i - sin theta_i e_z), with "
    "u_i = (cos a_i, sin a_i, 0) and a_i = robot.azimuths[i]"
)


def _centre_diagnosis(robot: DeltaRobot, theta: NDArray[np.float64],
                      got: NDArray[np.float64] | None) -> str | None:
    R, r, L = robot.base_radius, robot.platform_radius, robot.upper_arm
    u = robot.arm_directions
    right = _centres(robot, theta, -r)
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    candidates = [
        (elbow_positions(robot, theta),
         "these are the elbows themselves: shift each one by -r u_i (towards the axis) "
         "so that the platform CENTRE, not the platform joint, is at distance l from it"),
        (_centres(robot, theta, +r),
         "the shift has the wrong sign: the platform joint is at p + r u_i, so the "
         "centre is the elbow MINUS r u_i"),
        ((R - r) * u + L * (c * u + s * _EZ),
         "the z component has the wrong sign: positive theta swings the elbow down, "
         "so the elbow is at height -L sin(theta_i)"),
        (right.T,
         "rows and columns are swapped: row i must be the centre of arm i (use "
         "np.array([c0, c1, c2]) or np.vstack, not np.column_stack)"),
        (-r * u + L * (c * u - s * _EZ),
         "you forgot the base radius: the actuated joint sits at R u_i, so the centre "
         "is (R - r) u_i + L (...)"),
        (_centres(robot, np.radians(theta), -r),
         "theta is already in radians: do not convert it with np.radians"),
        (_centres(robot, theta[[1, 2, 0]], -r),
         "the arms are mixed up: row i belongs to arm i, with azimuth robot.azimuths[i]"),
        (_centres(robot, theta[[2, 0, 1]], -r),
         "the arms are mixed up: row i belongs to arm i, with azimuth robot.azimuths[i]"),
    ]
    if got is not None and got.shape == (3, 3) and np.allclose(got, 1e3 * right, atol=1e-6):
        return "your centres are in millimetres: deltalib works in metres"
    for candidate, hint in candidates:
        if close(got, candidate, atol=1e-9):
            return hint
    return None


def check_sphere_centres(func: Callable[[DeltaRobot, NDArray[np.float64]], Any],
                         robot: DeltaRobot | None = None, *, n_poses: int = 6) -> bool:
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

    Returns
    -------
    bool
        True if every centre agrees to 1e-9 m; otherwise False, after printing the
        first pose that differs and a hint naming the likely mistake.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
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
                            _CENTRE_STEPS)
            got = array_or_none(value)
            if got is None:
                return fail(f"the result {at} should be an array of numbers, got {value!r}",
                            _CENTRE_STEPS)
            if got.shape != (3, 3):
                return fail(f"the result {at} has shape {got.shape}, expected (3, 3): one "
                            "row (x, y, z) per arm", _CENTRE_STEPS)
            expected = _centres(rob, theta, -rob.platform_radius)
            if close(got, expected, atol=1e-9):
                continue
            if not np.all(np.isfinite(got)):
                return fail(f"the result {at} contains NaN or inf", _CENTRE_STEPS)
            if k_robot == 1:
                return fail(
                    f"{at} your centres are wrong for {rob.name}, though right on the "
                    "notebook's robot",
                    "did you hard-code a length? Use robot.base_radius, "
                    "robot.platform_radius and robot.upper_arm",
                )
            err = np.abs(got - expected)
            i = int(np.argmax(err.max(axis=1)))
            return fail(
                f"{at} your centre of arm i = {i} is {_fmt_mm(got[i])}, expected "
                f"{_fmt_mm(expected[i])}",
                _centre_diagnosis(rob, theta, got) or _CENTRE_STEPS,
            )
    return succeed(
        f"your sphere centres agree with the elbows shifted by -r u_i at {2 * n_poses} "
        "poses of two robots"
    )


# ------------------------------------------------------------------- full FK
_FK_STEPS = (
    "subtract sphere 0's equation from spheres 1 and 2 to get two linear equations "
    "2 (c_j - c_0) . p = |c_j|^2 - |c_0|^2; solve them for x and y as linear "
    "functions of z (a 2 x 2 system); substitute into sphere 0's equation, solve the "
    "quadratic in z and keep the lower root"
)


_HOME_HINT = (
    "at the home pose all three sphere centres are at the same height, so a "
    "denominator made of z differences is zero: solve the linear equations for x and "
    "y (their 2 x 2 determinant involves only x and y differences) and keep z as the "
    "unknown of the quadratic"
)


def _fk_diagnosis(robot: DeltaRobot, theta: NDArray[np.float64],
                  got: NDArray[np.float64] | None) -> str | None:
    r, ell = robot.platform_radius, robot.forearm
    low, high = fk_both(robot, theta)
    if close(got, high, atol=1e-7):
        return ("this is the other intersection, above the plane of the sphere centres: "
                "take the root with the smaller z (the platform hangs below the elbows)")
    if got is not None and got.shape == (3,) and np.allclose(got, 1e3 * low, atol=1e-4):
        return "your point is in millimetres: deltalib works in metres"
    for shift, hint in (
        (0.0, "you intersected spheres around the elbows themselves: shift each elbow by "
              "-r u_i first (the sphere of radius l around E_i - r u_i contains the "
              "platform centre)"),
        (+r, "the shift has the wrong sign: the sphere centres are E_i - r u_i"),
    ):
        sol = _sphere_intersections(_centres(robot, theta, shift), ell)
        if sol is not None and any(close(got, s, atol=1e-7) for s in sol):
            return hint
    sol = _sphere_intersections(_centres(robot, np.radians(theta), -r), ell)
    if sol is not None and any(close(got, s, atol=1e-7) for s in sol):
        return "theta is already in radians: do not convert it with np.radians"
    return None


def check_fk(func: Callable[[DeltaRobot, NDArray[np.float64]], Any],
             robot: DeltaRobot | None = None, *, n_poses: int = 8) -> bool:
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

    Returns
    -------
    bool
        True if every position agrees to 1e-7 m; otherwise False, after printing
        the first pose that differs and a hint naming the likely mistake.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    for k_robot, rob in enumerate((robot, _other_robot(robot))):
        for theta in _poses(rob, n_poses, seed=21 + k_robot):
            at = f"at theta = {_fmt_deg(theta)}"
            if callable(func) and not np.any(theta):
                try:
                    with np.errstate(all="ignore"):
                        value = func(rob, theta.copy())
                except Exception as exc:  # noqa: BLE001 - any student error becomes feedback
                    return fail(f"my_fk(robot, theta) raised {type(exc).__name__} {at} "
                                f"(the home pose): {exc}", _HOME_HINT)
            else:
                with np.errstate(all="ignore"):
                    ok, value = call_student(func, rob, theta.copy(),
                                             what="my_fk(robot, theta)")
                if not ok:
                    return False
            if value is None:
                return fail(f"the result {at} is None: did you forget to return p?",
                            _FK_STEPS)
            got = array_or_none(value)
            if got is None:
                return fail(f"the result {at} should be an array of numbers, got {value!r}",
                            _FK_STEPS)
            if got.shape in {(2, 3), (3, 2)}:
                return fail(f"the result {at} has shape {got.shape}: both solutions?",
                            "return only the lower one, shape (3,)")
            if got.shape != (3,):
                return fail(f"the result {at} has shape {got.shape}, expected (3,): the "
                            "point (x, y, z)", _FK_STEPS)
            expected = fk(rob, theta)
            if close(got, expected, atol=1e-7):
                continue
            if not np.all(np.isfinite(got)):
                home = not np.any(theta)
                return fail(
                    f"the result {at} is {got}",
                    _HOME_HINT if home else
                    "a square root of a negative number or a division by zero: "
                    + _FK_STEPS,
                )
            if k_robot == 1:
                return fail(
                    f"{at} your point is wrong for {rob.name}, though right on the "
                    "notebook's robot",
                    "did you hard-code a length? Use robot.base_radius, "
                    "robot.platform_radius, robot.upper_arm and robot.forearm",
                )
            return fail(
                f"{at} your platform centre is {_fmt_mm(got)}, fk gives {_fmt_mm(expected)}",
                _fk_diagnosis(rob, theta, got) or _FK_STEPS,
            )
    return succeed(
        f"your forward kinematics agrees with deltalib.fk at {2 * n_poses} poses of two "
        "robots, including the home pose"
    )
