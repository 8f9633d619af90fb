"""Inverse, forward and velocity kinematics of the delta robot.

Conventions are those of :mod:`deltalib.robot`. Each arm ``i`` closes the loop

.. math::

    \\lVert \\mathbf p + r\\,\\mathbf u_i - R\\,\\mathbf u_i
        - L(\\cos\\theta_i\\,\\mathbf u_i - \\sin\\theta_i\\,\\mathbf e_z) \\rVert = l,

with ``R = base_radius``, ``r = platform_radius``, ``L = upper_arm``, ``l = forearm``.
Every function accepts one point (shape (3,)) or many (shape (n, 3)) and returns the
same leading shape.

**One pose or many.** The functions are written for batches, with NumPy. For one pose
that code costs its fixed per-call overhead (some 60 NumPy calls of about 1 us each,
60-90 us for ``fk`` or ``jacobian``, against some 200 floating-point operations), and a
1 kHz simulation asks for single poses thousands of times per second. So :func:`fk` and
:func:`jacobian` give a pose of shape (3,) to a hand-written path on Python floats and
:mod:`math` (``_kinematics_one``: the same formulas, line for line; about 3 and 6 us).
Whatever that path doubts (a pose with no solution or near one, near a parallel
singularity, input that is not three finite numbers) goes to the batched code, which
answers or raises: the results agree to round-off (tested to 1e-12) and the errors are
the same by construction. Batches of poses keep the NumPy path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .robot import DeltaRobot

__all__ = [
    "UnreachableError",
    "arm_frame",
    "elbow_positions",
    "fk",
    "fk_both",
    "fk_unchecked",
    "ik",
    "ik_unchecked",
    "jacobian",
    "jacobian_parts",
    "platform_joints",
    "reachable",
    "sample_workspace",
    "singularity_measures",
    "sphere_centres",
]

_EZ = np.array([0.0, 0.0, 1.0])


class UnreachableError(ValueError):
    """A pose the robot cannot take.

    Raised by :func:`ik` when a platform position is out of reach of an arm (or
    needs a joint angle outside the limits), and by :func:`fk` when the forearms
    cannot be closed for the given joint angles. It is a :class:`ValueError`, and
    its message says which arm, why, and by how much.

    Attributes
    ----------
    arm : int or None
        The arm (1, 2 or 3, as in the text) that fails, if one can be named.
    index : int or None
        For a batch of points, the row that failed first.
    """

    def __init__(self, message: str, *, arm: int | None = None, index: int | None = None):
        super().__init__(message)
        self.arm = arm
        self.index = index


def _as_points(x: ArrayLike, what: str) -> tuple[NDArray[np.float64], bool]:
    """Validate an array of shape (3,) or (n, 3); return it as (n, 3) and a 'single' flag.

    Not numbers raise TypeError, a wrong shape or a NaN/inf ValueError (the policy of
    :mod:`deltalib.validation`).
    """
    if x is None:
        raise TypeError(f"{what} must be numbers of shape (3,) or (n, 3), got None")
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{what} must be numbers of shape (3,) or (n, 3), got {x!r}") from exc
    if arr.ndim == 1 and arr.shape[0] == 3:
        single = True
        arr = arr[None, :]
    elif arr.ndim == 2 and arr.shape[1] == 3:
        single = False
    else:
        raise ValueError(f"{what} must have shape (3,) or (n, 3), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ValueError(f"{what} must be finite (no NaN or inf); row {bad} is {arr[bad]}")
    return arr, single


def _as_point(x: ArrayLike, what: str, meaning: str = "one value per joint",
              ) -> NDArray[np.float64]:
    """Validate one triple (shape (3,)), e.g. joint angles; raise a clear error.

    Not numbers raise TypeError, a wrong shape or a NaN/inf ValueError (the policy of
    :mod:`deltalib.validation`).
    """
    if x is None:
        raise TypeError(f"{what} must be {meaning}: numbers of shape (3,), got None")
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{what} must be {meaning}: numbers of shape (3,), got {x!r}") from exc
    if arr.shape != (3,):
        raise ValueError(f"{what} must have shape (3,) ({meaning}), got shape {arr.shape}")
    # a finite sum means three finite numbers (an overflow falls through to np.isfinite);
    # per call in a 1 kHz loop this is 0.2 us against 2 us for np.all(np.isfinite(arr))
    a, b, c = arr.tolist()
    if not math.isfinite(a + b + c) and not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite (no NaN or inf), got {arr}")
    return arr


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise cross product of (n, 3) arrays (np.cross's generality costs 10x here)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _fmt(values: NDArray[np.float64], decimals: int) -> str:
    """Format numbers for a message: fixed point, no round-off noise, no -0."""
    return np.array2string(np.round(values, decimals) + 0.0, precision=decimals,
                           suppress_small=True, floatmode="fixed")


def _unbatch(arr: NDArray[Any], single: bool) -> NDArray[Any]:
    return arr[0] if single else arr


def _where(single: bool, index: int) -> str:
    return "" if single else f"point {index}: "


def elbow_positions(robot: DeltaRobot | str, theta: ArrayLike) -> NDArray[np.float64]:
    """Positions of the three elbows.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``E[..., i, :]`` is the elbow of arm ``i``:
        ``R u_i + L (cos theta_i u_i - sin theta_i e_z)``, in m.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    th, single = _as_points(theta, "theta")
    u = robot.arm_directions  # (3, 3)
    c = np.cos(th)[:, :, None]
    s = np.sin(th)[:, :, None]
    elbows = robot.base_joints[None] + robot.upper_arm * (c * u[None] - s * _EZ)
    return _unbatch(elbows, single)


def platform_joints(robot: DeltaRobot | str, p: ArrayLike) -> NDArray[np.float64]:
    """Positions of the three platform joints ``p + r u_i``.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    p : array_like, shape (3,) or (n, 3)
        Platform centre in m.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        One row per arm, in m.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    pts, single = _as_points(p, "p")
    joints = pts[:, None, :] + robot.platform_radius * robot.arm_directions[None]
    return _unbatch(joints, single)


def arm_frame(
    robot: DeltaRobot, pts: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Coordinates of each arm's closing point in that arm's plane.

    The building block of :func:`ik` (chapter 3 shows it): the point
    ``p + r u_i - R u_i`` is the platform joint of arm i seen from its actuated joint.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    pts : ndarray, shape (n, 3)
        Platform positions in m (a batch: use ``p[None]`` for one point). No checks.

    Returns
    -------
    x, y, z : ndarray, each of shape (n, 3)
        Radial, tangential and vertical coordinates (m) of that point in the frame
        ``(u_i, v_i, e_z)`` of arm i, one column per arm.
    """
    u = robot.arm_directions
    v = np.column_stack([-u[:, 1], u[:, 0], np.zeros(3)])
    q = pts[:, None, :] - (robot.base_radius - robot.platform_radius) * u[None]
    return np.einsum("nij,ij->ni", q, u), np.einsum("nij,ij->ni", q, v), q[:, :, 2]


def ik_unchecked(
    robot: DeltaRobot, pts: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Knee-out joint angles and the reachability margins, without any check.

    The closed form inside :func:`ik` (chapter 3 shows it); :func:`ik` adds the
    input checks, the reachability test and the joint limits.

    In arm i's plane, the elbow lies on a circle of radius L about the joint; the
    platform joint, seen from the joint, is at radial distance ``x``, height ``z``
    and out of plane ``y``. The elbow must be at distance ``l`` from it, i.e. at
    in-plane distance ``l_eff = sqrt(l^2 - y^2)`` from ``(x, z)``. The cosine rule in
    the triangle joint-elbow-(x, z) gives the angle ``alpha`` between the upper arm
    and the line to ``(x, z)``; knee-out is the solution on the outer side.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    pts : ndarray, shape (n, 3)
        Platform positions in m (a batch).

    Returns
    -------
    theta : ndarray, shape (n, 3)
        Knee-out joint angles in rad (meaningless where the point is out of reach).
    d_near, d_far : ndarray, shape (n, 3)
        The nearest and farthest distances (m) from each platform joint to its elbow
        circle: the point is reachable by arm i when ``d_near <= l <= d_far``.
    """
    L, l = robot.upper_arm, robot.forearm
    x, y, z = arm_frame(robot, pts)
    rho = np.hypot(x, z)
    leff2 = l**2 - y**2
    with np.errstate(all="ignore"):
        cos_alpha = (rho**2 + L**2 - leff2) / (2 * rho * L)
        alpha = np.arccos(np.clip(cos_alpha, -1.0, 1.0))
    beta = np.arctan2(-z, x)
    theta = beta - alpha
    theta = (theta + np.pi) % (2 * np.pi) - np.pi
    # distances from the platform joint to the elbow circle: nearest and farthest
    with np.errstate(all="ignore"):
        d_near = np.sqrt(y**2 + (rho - L) ** 2)
        d_far = np.sqrt(y**2 + (rho + L) ** 2)
    return theta, d_near, d_far


def ik(robot: DeltaRobot | str, p: ArrayLike, *, check_limits: bool = True) -> NDArray[np.float64]:
    """Inverse kinematics: joint angles that put the platform centre at ``p``.

    Solves each arm's closure equation in the arm's own vertical plane (the
    paper's equations (1)-(2), written for our frame) and takes the knee-out
    branch, the elbow on the outer side of the line from the joint to the
    platform joint.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    p : array_like, shape (3,) or (n, 3)
        Platform centre in m; must be below the base (``z < 0``).
    check_limits : bool, default True
        Also reject angles outside ``[robot.theta_min, robot.theta_max]``.

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        Joint angles in rad.

    Raises
    ------
    UnreachableError
        If an arm cannot reach (the message names the arm and the shortfall in mm)
        or, with ``check_limits``, a joint limit would be exceeded.
    ValueError
        If ``p`` has the wrong shape or holds NaN or inf.

    Examples
    --------
    >>> import numpy as np
    >>> from deltalib import DeltaRobot, ik, fk
    >>> robot = DeltaRobot()
    >>> theta = ik(robot, [0.0, 0.0, -0.45])
    >>> np.allclose(fk(robot, theta), [0.0, 0.0, -0.45])
    True
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    pts, single = _as_points(p, "p")
    above = np.nonzero(pts[:, 2] >= 0)[0]
    if above.size:
        k = int(above[0])
        raise UnreachableError(
            f"{_where(single, k)}the platform must be below the base plane (z < 0), got "
            f"z = {1e3 * pts[k, 2]:.1f} mm",
            index=k,
        )
    theta, d_near, d_far = ik_unchecked(robot, pts)
    l = robot.forearm
    too_far = d_near - l  # > 0: the platform joint is beyond the forearm's reach
    too_near = l - d_far  # > 0: the forearm is too long to fold back to the point
    bad = np.maximum(too_far, too_near) > 0
    if np.any(bad):
        k, i = (int(v) for v in np.argwhere(bad)[0])
        if too_far[k, i] > 0:
            why = (
                f"its platform joint is {1e3 * too_far[k, i]:.2f} mm beyond the forearm's "
                f"reach (nearest elbow position is {1e3 * d_near[k, i]:.1f} mm away, "
                f"forearm {1e3 * l:.1f} mm)"
            )
        else:
            why = (
                f"its platform joint is {1e3 * too_near[k, i]:.2f} mm too close to the joint "
                f"for the forearm to fold back (farthest elbow position is "
                f"{1e3 * d_far[k, i]:.1f} mm away, forearm {1e3 * l:.1f} mm)"
            )
        raise UnreachableError(
            f"{_where(single, k)}arm {i + 1} cannot reach p = "
            f"{_fmt(1e3 * pts[k], 1)} mm: {why}",
            arm=i + 1,
            index=k,
        )
    if check_limits:
        _check_limits(robot, theta, single)
    return _unbatch(theta, single)


#: The tolerance (rad) on the joint limits, the same for :func:`ik` and :func:`reachable`.
LIMIT_TOL = 1e-12
#: Below this normalised ``|det J_x| / l^3`` a pose counts as a parallel (type II)
#: singularity: J's entries would be of order 1 / PARALLEL_TOL and meaningless.
PARALLEL_TOL = 1e-10


def _check_limits(robot: DeltaRobot, theta: NDArray[np.float64], single: bool) -> None:
    lo, hi = robot.theta_min, robot.theta_max
    tol = LIMIT_TOL
    bad = (theta < lo - tol) | (theta > hi + tol)
    if np.any(bad):
        k, i = (int(v) for v in np.argwhere(bad)[0])
        t = theta[k, i]
        side, limit = ("below", lo) if t < lo else ("above", hi)
        raise UnreachableError(
            f"{_where(single, k)}arm {i + 1} would need theta = {math.degrees(t):.2f} deg, "
            f"{abs(math.degrees(t - limit)):.2f} deg {side} its limit of "
            f"{math.degrees(limit):.1f} deg (pass check_limits=False to ignore joint limits)",
            arm=i + 1,
            index=k,
        )


def sphere_centres(robot: DeltaRobot, th: NDArray[np.float64]) -> NDArray[np.float64]:
    """The three sphere centres of :func:`fk` (chapter 4 shows them).

    Each elbow shifted by ``-r u_i``: the platform centre is at distance ``l`` from each.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    th : ndarray, shape (n, 3)
        Joint angles in rad (a batch: use ``theta[None]`` for one pose). No checks.

    Returns
    -------
    ndarray, shape (n, 3, 3)
        The centres in m: ``[k, i]`` is the centre of arm i for pose k.
    """
    u = robot.arm_directions
    c = np.cos(th)[:, :, None]
    s = np.sin(th)[:, :, None]
    shift = (robot.base_radius - robot.platform_radius) * u
    return shift[None] + robot.upper_arm * (c * u[None] - s * _EZ)


def fk_unchecked(
    robot: DeltaRobot, th: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Both three-sphere intersections, computed through the circumcentre, unchecked.

    The closed form inside :func:`fk` and :func:`fk_both` (chapter 4 shows it); they
    add the input checks and the errors for poses with no solution.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    th : ndarray, shape (n, 3)
        Joint angles in rad (a batch).

    Returns
    -------
    p_low, p_high : ndarray, shape (n, 3)
        The two solutions in m (below and above the plane of the centres).
    excess : ndarray, shape (n,)
        Where no solution exists, the positive amount (m) by which the circumradius
        of the centres exceeds ``l`` (negative where solutions exist).
    sin2 : ndarray, shape (n,)
        The squared sine of the angle between two sides of the triangle of centres
        (zero when the three centres are in line).
    """
    c = sphere_centres(robot, th)  # (n, 3, 3)
    a = c[:, 0] - c[:, 2]
    b = c[:, 1] - c[:, 2]
    axb = _cross(a, b)
    n2 = np.einsum("ij,ij->i", axb, axb)
    aa = np.einsum("ij,ij->i", a, a)
    bb = np.einsum("ij,ij->i", b, b)
    # circumcentre of the triangle c0 c1 c2, relative to c2
    num = (
        aa[:, None] * _cross(b, axb)
        + bb[:, None] * _cross(axb, a)
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = num / (2 * n2[:, None])
        centre = c[:, 2] + rel
        rc2 = np.einsum("ij,ij->i", rel, rel)
        h2 = robot.forearm**2 - rc2
        normal = axb / np.sqrt(n2)[:, None]
    normal = np.where(normal[:, 2:3] < 0, -normal, normal)  # point up
    h = np.sqrt(np.clip(h2, 0.0, None))
    p_low = centre - h[:, None] * normal
    p_high = centre + h[:, None] * normal
    excess = np.sqrt(np.clip(rc2, 0, None)) - robot.forearm
    with np.errstate(all="ignore"):
        sin2 = n2 / (aa * bb)  # sin^2 of the angle at centre 2: 0 when the centres are in line
    return p_low, p_high, excess, np.nan_to_num(sin2)


def fk(
    robot: DeltaRobot | str, theta: ArrayLike, *, check_limits: bool = False
) -> NDArray[np.float64]:
    """Forward kinematics: the platform centre for given joint angles.

    The platform centre is at distance ``l`` from each elbow shifted inward by
    ``r u_i`` (the paper's equations (3)-(12)): the intersection of three spheres.
    We compute it through the circumcentre of the three sphere centres, which has
    no division by a coordinate difference (unlike the paper's equation (13)), and
    take the solution below the plane of the centres.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.
    check_limits : bool, default False
        Reject angles outside the joint limits.

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        Platform centre in m.

    Raises
    ------
    UnreachableError
        If the three forearms cannot meet (the spheres do not intersect), or the
        solution would be above the base plane.
    ValueError
        If ``theta`` has the wrong shape or holds NaN or inf.

    See Also
    --------
    fk_both : both intersections.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    p = _lean_fk(robot, theta, check_limits)  # one pose: by hand (see _one_pose)
    if p is not None:
        return p
    th, single = _as_points(theta, "theta")
    if check_limits:
        _check_limits(robot, th, single)
    p_low, _, excess, sin2 = fk_unchecked(robot, th)
    _raise_if_no_intersection(robot, th, excess, sin2, single)
    above = np.nonzero(p_low[:, 2] >= 0)[0]
    if above.size:
        k = int(above[0])
        raise UnreachableError(
            f"{_where(single, k)}at theta = {_fmt(np.degrees(th[k]), 2)} "
            f"deg the platform would be above the base plane (z = {1e3 * p_low[k, 2]:.1f} mm)",
            index=k,
        )
    return _unbatch(p_low, single)


def _raise_if_no_intersection(robot, th, excess, sin2, single) -> None:
    collinear = ~(sin2 > 1e-16)
    bad = (excess > 0) | collinear
    if not np.any(bad):
        return
    k = int(np.argwhere(bad)[0][0])
    if collinear[k]:
        c = sphere_centres(robot, th[k:k + 1])[0]
        gaps = [(float(np.linalg.norm(c[i] - c[j])), i, j) for i, j in ((0, 1), (0, 2), (1, 2))]
        gap, i, j = min(gaps)
        if gap < 1e-9 * max(robot.forearm, 1.0):  # two spheres are one: a circle of poses
            raise UnreachableError(
                f"{_where(single, k)}at theta = {_fmt(np.degrees(th[k]), 2)} deg the sphere "
                f"centres of arms {i + 1} and {j + 1} coincide, so the forearms leave the "
                "platform free on a circle (a singular pose): no unique platform position "
                "exists for these angles",
                index=k,
            )
        raise UnreachableError(
            f"{_where(single, k)}at theta = {_fmt(np.degrees(th[k]), 2)} deg the three "
            "elbows (shifted by the platform radius) lie on one line, so the forearms "
            "cannot hold the platform: no platform position exists for these angles",
            index=k,
        )
    far = _farthest_arm(robot, th[k])
    circumradius = excess[k] + robot.forearm
    shape = " (they are nearly in line)" if circumradius > 10 * robot.forearm else ""
    raise UnreachableError(
        f"{_where(single, k)}the forearms cannot meet at theta = "
        f"{_fmt(np.degrees(th[k]), 2)} deg: the circle through the three elbows (shifted "
        f"by the platform radius){shape} has radius {1e3 * circumradius:.1f} mm, more "
        f"than the forearm length {1e3 * robot.forearm:.1f} mm, so no platform position "
        f"is {1e3 * robot.forearm:.1f} mm from all three (arm {far} is farthest from the "
        "others)",
        arm=far,
        index=k,
    )


def _farthest_arm(robot: DeltaRobot, th: NDArray[np.float64]) -> int:
    c = sphere_centres(robot, th[None])[0]
    centroid = c.mean(axis=0)
    return int(np.argmax(np.linalg.norm(c - centroid, axis=1))) + 1


def fk_both(
    robot: DeltaRobot | str, theta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Both solutions of the three-sphere intersection.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    low, high : ndarray, shape (3,) or (n, 3)
        The solution below the plane of the sphere centres (the one :func:`fk`
        returns) and its mirror image above it, in m.

    Raises
    ------
    UnreachableError
        If the spheres do not intersect.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    th, single = _as_points(theta, "theta")
    p_low, p_high, excess, sin2 = fk_unchecked(robot, th)
    _raise_if_no_intersection(robot, th, excess, sin2, single)
    return _unbatch(p_low, single), _unbatch(p_high, single)


def jacobian_parts(
    robot: DeltaRobot, th: NDArray[np.float64], pts: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The two factors of :func:`jacobian`: ``J_x p_dot = J_theta theta_dot``.

    Chapter 5 shows this function.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    th : ndarray, shape (n, 3)
        Joint angles in rad (a batch).
    pts : ndarray, shape (n, 3)
        The platform positions (m) at those angles (from :func:`fk`). No checks.

    Returns
    -------
    jx : ndarray, shape (n, 3, 3)
        ``J_x``: row i is the forearm vector ``s_i`` (m).
    jq : ndarray, shape (n, 3)
        The diagonal of ``J_theta``: ``s_i . dE_i/dtheta_i`` (m^2/rad).
    """
    u = robot.arm_directions
    elbows = robot.base_joints[None] + robot.upper_arm * (
        np.cos(th)[:, :, None] * u[None] - np.sin(th)[:, :, None] * _EZ
    )
    s = pts[:, None, :] + robot.platform_radius * u[None] - elbows  # forearm vectors
    de = robot.upper_arm * (-np.sin(th)[:, :, None] * u[None] - np.cos(th)[:, :, None] * _EZ)
    jx = s  # rows s_i^T
    jq = np.einsum("nij,nij->ni", s, de)  # diagonal entries
    return jx, jq


def jacobian(robot: DeltaRobot | str, theta: ArrayLike) -> NDArray[np.float64]:
    """Velocity Jacobian ``J`` with ``p_dot = J @ theta_dot``.

    Differentiating each closure equation ``|s_i|^2 = l^2`` with ``s_i`` the forearm
    vector gives ``J_x p_dot = J_theta theta_dot`` with ``J_x`` rows ``s_i^T`` and
    ``J_theta = diag(s_i . dE_i/dtheta_i)``; so ``J = J_x^{-1} J_theta``.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``J`` in m/rad.

    Raises
    ------
    UnreachableError
        If ``fk`` has no solution at ``theta``, or at a parallel (type II)
        singularity, where ``J_x`` is singular.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    jac = _lean_jacobian(robot, theta)  # one pose: by hand (see _one_pose)
    if jac is not None:
        return jac
    th, single = _as_points(theta, "theta")
    return _unbatch(_jacobian_at(robot, th, np.atleast_2d(fk(robot, th)), single), single)


def _jacobian_at(robot: DeltaRobot, th: NDArray[np.float64], pts: NDArray[np.float64],
                 single: bool = False) -> NDArray[np.float64]:
    """``J`` (n, 3, 3) at joint angles ``th`` whose platform positions ``pts`` are known."""
    jx, jq = jacobian_parts(robot, th, pts)
    measure = np.abs(np.linalg.det(jx / robot.forearm))
    try:
        if np.any(measure < PARALLEL_TOL):
            raise np.linalg.LinAlgError
        jac = np.linalg.solve(jx, np.einsum("ij,ni->nij", np.eye(3), jq))
    except np.linalg.LinAlgError:
        k = int(np.argmin(measure))
        raise UnreachableError(
            f"{_where(single, k)}theta = {_fmt(np.degrees(th[k]), 2)} deg is a parallel "
            "(type II) singularity: the three forearms are parallel to one plane, so the "
            "platform velocity is not determined by the joint rates (J_x is singular). "
            "Keep away from the edge of the workspace",
            index=k,
        ) from None
    return jac


# ---------------------------------------------------------------- one pose, by hand
# Why by hand: see "One pose or many" in the module docstring. The functions below are
# the batched formulas above written out on Python floats for one pose; each returns None
# where it has any doubt, and the public function then runs the batched code.
# tests/test_kinematics.py and tests/test_dynamics.py check both paths agree to 1e-12.

#: Below this |det J_x| / l^3 (a normalised parallel-singularity measure; the joint-limited
#: workspaces of the presets stay above 0.03) the one-pose path leaves the pose to the
#: batched code, whose LAPACK solve decides what is singular.
_LEAN_PARALLEL_MIN = 1e-6


def _one_pose(x: Any) -> tuple[float, float, float] | None:
    """The three floats of one finite triple of shape (3,), or None for anything else."""
    if type(x) is np.ndarray and x.dtype == np.float64:
        if x.shape != (3,):
            return None
        a, b, c = x.tolist()
    else:
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            return None
        if arr.shape != (3,):
            return None
        a, b, c = arr.tolist()
    # finite sum => all three finite (an overflow only sends the pose to the batched path)
    return (a, b, c) if math.isfinite(a + b + c) else None


def _lean_constants(robot: DeltaRobot) -> tuple[float, ...]:
    """The robot's numbers as floats for the one-pose path, computed once per robot.

    Kept in the instance ``__dict__`` beside the robot's cached properties (the robot is
    immutable, and :meth:`DeltaRobot.replace` makes a new one).
    """
    try:
        return robot.__dict__["_lean_kinematics"]
    except KeyError:
        pass
    u = robot.arm_directions
    shift = (robot.base_radius - robot.platform_radius) * u  # as in sphere_centres
    ring = robot.platform_radius * u  # as in jacobian_parts
    base = robot.base_joints
    consts = (*u[:, 0].tolist(), *u[:, 1].tolist(), *shift[:, 0].tolist(),
              *shift[:, 1].tolist(), *base[:, 0].tolist(), *base[:, 1].tolist(),
              *ring[:, 0].tolist(), *ring[:, 1].tolist(), float(robot.upper_arm),
              float(robot.forearm))
    robot.__dict__["_lean_kinematics"] = consts
    return consts


def _fk_one(k: tuple[float, ...], c1: float, c2: float, c3: float, s1: float, s2: float,
            s3: float) -> tuple[float, float, float] | None:
    """:func:`fk_unchecked` and the checks of :func:`fk` for one pose, in floats.

    ``k`` from :func:`_lean_constants`, ``c_i, s_i`` the cosines and sines of the angles.
    None where fk raises, or nearly would (those poses go to the batched path).
    """
    ux0, ux1, ux2, uy0, uy1, uy2, hx0, hx1, hx2, hy0, hy1, hy2 = k[:12]
    L, l = k[24], k[25]
    # the sphere centres (R - r) u_i + L (cos theta_i u_i - sin theta_i e_z)
    x0, y0, z0 = hx0 + L * (c1 * ux0), hy0 + L * (c1 * uy0), -(L * s1)
    x1, y1, z1 = hx1 + L * (c2 * ux1), hy1 + L * (c2 * uy1), -(L * s2)
    x2, y2, z2 = hx2 + L * (c3 * ux2), hy2 + L * (c3 * uy2), -(L * s3)
    ax, ay, az = x0 - x2, y0 - y2, z0 - z2
    bx, by, bz = x1 - x2, y1 - y2, z1 - z2
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx  # a x b
    n2 = nx * nx + ny * ny + nz * nz
    aa = ax * ax + ay * ay + az * az
    bb = bx * bx + by * by + bz * bz
    if not n2 > 2e-16 * (aa * bb):  # centres (nearly) in line: fk raises
        return None
    # circumcentre, relative to centre 2: (|a|^2 b x (a x b) + |b|^2 (a x b) x a) / 2|a x b|^2
    f = 2 * n2
    rx = (aa * (by * nz - bz * ny) + bb * (ny * az - nz * ay)) / f
    ry = (aa * (bz * nx - bx * nz) + bb * (nz * ax - nx * az)) / f
    rz = (aa * (bx * ny - by * nx) + bb * (nx * ay - ny * ax)) / f
    h2 = l * l - (rx * rx + ry * ry + rz * rz)
    if not h2 > 1e-12 * (l * l):  # the forearms cannot meet (or barely): fk raises
        return None
    sn = math.sqrt(n2)
    if nz < 0:  # the normal points up
        sn = -sn
    h = math.sqrt(h2)
    pz = (z2 + rz) - h * (nz / sn)
    if not pz < -1e-12 * l:  # above the base plane: fk raises
        return None
    return (x2 + rx) - h * (nx / sn), (y2 + ry) - h * (ny / sn), pz


def _kinematics_one(robot: DeltaRobot, t1: float, t2: float, t3: float) -> tuple | None:
    """Everything the one-pose dynamics needs, in floats, or None (batched path).

    Returns ``(cos, sin, p, s, de, q, jq, J, sdd)``: ``cos`` and ``sin`` of the three
    angles, the platform position ``p``, the forearm vectors ``s_i`` (rows of ``J_x``),
    the elbow derivatives ``de_i = dE_i/dtheta_i``, the columns ``q_i`` of ``J_x^{-1}``,
    the diagonal ``jq`` of ``J_q``, the columns ``J[:, i] = q_i jq_i`` of the Jacobian and
    ``sdd_i = s_i . d2E_i/dtheta_i^2``: the quantities of :func:`fk`,
    :func:`jacobian_parts` and the dynamics' ``_kin``, each a tuple of floats (vectors as
    3-tuples).
    """
    k = _lean_constants(robot)
    c1, c2, c3 = math.cos(t1), math.cos(t2), math.cos(t3)
    s1, s2, s3 = math.sin(t1), math.sin(t2), math.sin(t3)
    p = _fk_one(k, c1, c2, c3, s1, s2, s3)
    if p is None:
        return None
    px, py, pz = p
    ux0, ux1, ux2, uy0, uy1, uy2 = k[:6]
    ex0, ex1, ex2, ey0, ey1, ey2, rx0, rx1, rx2, ry0, ry1, ry2, L, l = k[12:]
    # forearm vectors s_i = p + r u_i - E_i, E_i = R u_i + L (cos u_i - sin e_z)
    a = ((px + rx0) - (ex0 + L * (c1 * ux0)), (py + ry0) - (ey0 + L * (c1 * uy0)), pz + L * s1)
    b = ((px + rx1) - (ex1 + L * (c2 * ux1)), (py + ry1) - (ey1 + L * (c2 * uy1)), pz + L * s2)
    c = ((px + rx2) - (ex2 + L * (c3 * ux2)), (py + ry2) - (ey2 + L * (c3 * uy2)), pz + L * s3)
    # dE_i/dtheta_i = L (-sin u_i - cos e_z)
    d1 = (L * (-s1 * ux0), L * (-s1 * uy0), -(L * c1))
    d2 = (L * (-s2 * ux1), L * (-s2 * uy1), -(L * c2))
    d3 = (L * (-s3 * ux2), L * (-s3 * uy2), -(L * c3))
    jq1 = a[0] * d1[0] + a[1] * d1[1] + a[2] * d1[2]
    jq2 = b[0] * d2[0] + b[1] * d2[1] + b[2] * d2[2]
    jq3 = c[0] * d3[0] + c[1] * d3[1] + c[2] * d3[2]
    # J_x^{-1} = [b x c, c x a, a x b] / det (columns), det = a . (b x c)
    bc = (b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0])
    ca = (c[1] * a[2] - c[2] * a[1], c[2] * a[0] - c[0] * a[2], c[0] * a[1] - c[1] * a[0])
    ab = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    det = a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]
    if not abs(det) > _LEAN_PARALLEL_MIN * (l * l * l):  # at or near a parallel singularity
        return None
    q1 = (bc[0] / det, bc[1] / det, bc[2] / det)
    q2 = (ca[0] / det, ca[1] / det, ca[2] / det)
    q3 = (ab[0] / det, ab[1] / det, ab[2] / det)
    jac = ((q1[0] * jq1, q1[1] * jq1, q1[2] * jq1), (q2[0] * jq2, q2[1] * jq2, q2[2] * jq2),
           (q3[0] * jq3, q3[1] * jq3, q3[2] * jq3))
    # s_i . d2E_i/dtheta_i^2, with d2E_i/dtheta_i^2 = L (-cos u_i + sin e_z)
    sdd = (a[0] * (L * (-c1 * ux0)) + a[1] * (L * (-c1 * uy0)) + a[2] * (L * s1),
           b[0] * (L * (-c2 * ux1)) + b[1] * (L * (-c2 * uy1)) + b[2] * (L * s2),
           c[0] * (L * (-c3 * ux2)) + c[1] * (L * (-c3 * uy2)) + c[2] * (L * s3))
    return ((c1, c2, c3), (s1, s2, s3), p, (a, b, c), (d1, d2, d3), (q1, q2, q3),
            (jq1, jq2, jq3), jac, sdd)


def _lean_fk(robot: DeltaRobot, theta: Any, check_limits: bool) -> NDArray[np.float64] | None:
    """:func:`fk` of one pose of shape (3,) by hand, or None (the batched path decides)."""
    t = _one_pose(theta)
    if t is None:
        return None
    t1, t2, t3 = t
    if check_limits:
        lo, hi = robot.theta_min, robot.theta_max
        if not (lo < t1 < hi and lo < t2 < hi and lo < t3 < hi):
            return None
    p = _fk_one(_lean_constants(robot), math.cos(t1), math.cos(t2), math.cos(t3),
                math.sin(t1), math.sin(t2), math.sin(t3))
    return None if p is None else np.array(p)


def _lean_jacobian(robot: DeltaRobot, theta: Any) -> NDArray[np.float64] | None:
    """:func:`jacobian` of one pose of shape (3,) by hand, or None (the batched path)."""
    t = _one_pose(theta)
    kin = None if t is None else _kinematics_one(robot, *t)
    if kin is None:
        return None
    j1, j2, j3 = kin[7]  # columns
    return np.array([[j1[0], j2[0], j3[0]], [j1[1], j2[1], j3[1]], [j1[2], j2[2], j3[2]]])


def singularity_measures(
    robot: DeltaRobot | str, theta: ArrayLike
) -> dict[str, NDArray[np.float64]]:
    """How close a pose is to a singularity.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    dict
        ``"serial"``: ``min_i |s_i . dE_i/dtheta_i| / (l L)`` (0 at a serial, type I,
        singularity, where an upper arm and its forearm are aligned);
        ``"parallel"``: ``|det J_x| / l^3`` with normalised rows (0 at a parallel, type
        II, singularity); ``"condition"``: the condition number of ``J`` (inf at
        either). Each a float or an array of shape (n,).
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    th, single = _as_points(theta, "theta")
    pts = np.atleast_2d(fk(robot, th))
    jx, jq = jacobian_parts(robot, th, pts)
    serial = np.min(np.abs(jq), axis=1) / (robot.forearm * robot.upper_arm)
    parallel = np.abs(np.linalg.det(jx / robot.forearm))
    with np.errstate(all="ignore"):
        cond = np.full(len(th), np.inf)
        # at a serial or parallel singularity J is singular: the condition is infinite
        regular = (parallel >= PARALLEL_TOL) & (serial >= PARALLEL_TOL)
        if np.any(regular):
            jac = np.linalg.solve(jx[regular],
                                  np.einsum("ij,ni->nij", np.eye(3), jq[regular]))
            cond[regular] = np.linalg.cond(jac)
    out = {"serial": serial, "parallel": parallel, "condition": cond}
    if single:
        return {k: v[0] for k, v in out.items()}
    return out


def reachable(
    robot: DeltaRobot | str, p: ArrayLike, *, check_limits: bool = True
) -> NDArray[np.bool_]:
    """Which platform positions the robot can reach (never raises for reach).

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    p : array_like, shape (3,) or (n, 3)
        Platform centres in m.
    check_limits : bool, default True
        Count positions needing angles outside the joint limits as unreachable.

    Returns
    -------
    bool or ndarray of bool, shape (n,)
        True where :func:`ik` would succeed (the same tolerance on the joint limits,
        :data:`LIMIT_TOL`).
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    pts, single = _as_points(p, "p")
    theta, d_near, d_far = ik_unchecked(robot, pts)
    ok = np.all((d_near <= robot.forearm) & (d_far >= robot.forearm), axis=1)
    ok &= pts[:, 2] < 0
    if check_limits:
        ok &= np.all((theta >= robot.theta_min - LIMIT_TOL)
                     & (theta <= robot.theta_max + LIMIT_TOL), axis=1)
    return ok[0] if single else ok


def sample_workspace(
    robot: DeltaRobot | str, n: int = 2000, *, seed: int | None = 0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Random reachable poses, sampled uniformly in joint space.

    Draws joint angles uniformly within the joint limits, keeps those for which
    :func:`fk` has a solution below the base on the knee-out branch (so that
    ``ik`` gives the angles back), and returns ``n`` of them with their platform
    positions. Sampling in joint space (not Cartesian space) never wastes work on
    unreachable points, but it is denser where the Jacobian is small.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    n : int, default 2000
        Number of poses to return.
    seed : int or None, default 0
        Seed of the random generator (None for a fresh one).

    Returns
    -------
    p : ndarray, shape (n, 3)
        Platform positions in m.
    theta : ndarray, shape (n, 3)
        Joint angles in rad (``ik(robot, p)`` gives them back).
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    n = int(n)
    rng = np.random.default_rng(seed)
    ps, ths = [], []
    count = 0
    for _ in range(100):
        th = rng.uniform(robot.theta_min, robot.theta_max, size=(2 * n, 3))
        p_low, _, excess, sin2 = fk_unchecked(robot, th)
        ok = (excess < 0) & (sin2 > 1e-16) & (p_low[:, 2] < 0)
        # keep the working assembly: the knee-out branch that ik returns
        th_back, _, _ = ik_unchecked(robot, np.where(ok[:, None], p_low, [0.0, 0.0, -1.0]))
        ok &= np.all(np.abs(th_back - th) < 1e-6, axis=1)
        ps.append(p_low[ok])
        ths.append(th[ok])
        count += int(ok.sum())
        if count >= n:
            break
    else:  # pragma: no cover - only for absurd geometry
        raise RuntimeError("could not find enough reachable poses; check the robot geometry")
    return np.concatenate(ps)[:n], np.concatenate(ths)[:n]
