"""Cartesian paths for the platform, and the joint references they imply.

A path is a function of time giving the platform position, velocity and
acceleration. :func:`pick_and_place` builds the standard test cycle of delta robots
(up, across, down, and back); :func:`circle` a horizontal circle. The joint
references that a joint-space controller tracks come from :func:`~deltalib.kinematics.ik`
(:func:`joint_reference`), and their derivatives from the Jacobian.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import ik, jacobian
from .robot import DeltaRobot
from .validation import as_finite_array, positive_float

__all__ = [
    "CartesianPath",
    "circle",
    "joint_reference",
    "joint_reference_function",
    "pick_and_place",
    "quintic",
]


def quintic(tau: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The quintic timing law ``s = 10 tau^3 - 15 tau^4 + 6 tau^5`` and its derivatives.

    It goes from 0 to 1 as ``tau`` goes from 0 to 1, with zero velocity and zero
    acceleration at both ends, so segments joined with it start and stop smoothly
    (no jump in acceleration, hence no infinite jerk at the joints).

    Parameters
    ----------
    tau : array_like
        Normalised time; values outside [0, 1] are clipped.

    Returns
    -------
    s, ds, dds : ndarray
        Position, first and second derivative with respect to ``tau``.
    """
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    s = t**3 * (10 - 15 * t + 6 * t**2)
    ds = 30 * t**2 * (1 - t) ** 2
    dds = 60 * t * (1 - t) * (1 - 2 * t)
    return s, ds, dds


@dataclass(frozen=True)
class CartesianPath:
    """A platform path: a sequence of straight segments, each timed by :func:`quintic`.

    Parameters
    ----------
    waypoints : ndarray, shape (k + 1, 3)
        Corner points in m; the platform stops at each one.
    durations : ndarray, shape (k,)
        Time of each segment in s.
    name : str
        A label for plots.

    Notes
    -----
    For a closed curve such as a circle use :func:`circle`, which returns a
    :class:`CartesianPath` with ``curve`` set instead of straight segments.
    """

    waypoints: NDArray[np.float64]
    durations: NDArray[np.float64]
    name: str = "path"
    curve: Callable[[NDArray[np.float64]], tuple[NDArray, NDArray, NDArray]] | None = field(
        default=None, compare=False, repr=False)
    total: float | None = None

    @property
    def duration(self) -> float:
        """Total duration of the path in s."""
        if self.total is not None:
            return float(self.total)
        return float(np.sum(self.durations))

    def evaluate(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                              NDArray[np.float64]]:
        """Position, velocity and acceleration at times ``t``.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Times in s; before 0 the path waits at its start, after its end at its end.

        Returns
        -------
        p, v, a : ndarray, shape (3,) or (n, 3)
            In m, m/s and m/s^2.
        """
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        if not np.all(np.isfinite(ts)):
            raise ValueError("times must be finite")
        if self.curve is not None:
            p, v, a = self.curve(ts)
        else:
            starts = np.concatenate([[0.0], np.cumsum(self.durations)])
            k = np.clip(np.searchsorted(starts, ts, side="right") - 1, 0, len(self.durations) - 1)
            d = self.durations[k]
            s, ds, dds = quintic((ts - starts[k]) / d)
            delta = self.waypoints[k + 1] - self.waypoints[k]
            p = self.waypoints[k] + s[:, None] * delta
            v = (ds / d)[:, None] * delta
            a = (dds / d**2)[:, None] * delta
        if np.ndim(t) == 0:
            return p[0], v[0], a[0]
        return p, v, a

    def position(self, t: ArrayLike) -> NDArray[np.float64]:
        """Platform position at times ``t`` in m (see :meth:`evaluate`)."""
        return self.evaluate(t)[0]


def pick_and_place(
    start: ArrayLike,
    *,
    up: float = 0.025,
    across: float = 0.305,
    down: float = 0.025,
    direction: ArrayLike = (1.0, 0.0, 0.0),
    move_time: float = 0.5,
    return_trip: bool = True,
) -> CartesianPath:
    """The standard pick-and-place test cycle of delta robots.

    Up by ``up``, across by ``across`` along ``direction``, down by ``down`` (the
    "25 mm up, 305 mm across, 25 mm down" cycle for the defaults), then the same way
    back if ``return_trip``. Each segment is timed by :func:`quintic`; the vertical
    segments take a share of ``move_time`` proportional to the square root of their
    length (a bang-bang move of length d at fixed peak acceleration takes a time
    proportional to sqrt(d)).

    Parameters
    ----------
    start : array_like, shape (3,)
        The pick position in m.
    up, across, down : float
        Segment lengths in m (positive).
    direction : array_like, shape (3,)
        Horizontal direction of the across move (normalised; its z part is ignored).
    move_time : float, default 0.5
        Time of one way (up, across, down) in s.
    return_trip : bool, default True
        Append the way back to the start.

    Returns
    -------
    CartesianPath
        The timed path.

    Raises
    ------
    TypeError
        If a length, the time or a point is not numbers.
    ValueError
        For non-positive lengths or time, a NaN, or a vertical ``direction``.
    """
    p0 = as_finite_array(start, (3,), "start", "pick_and_place", "a point in m")
    up, across, down = (positive_float(v, name, "pick_and_place", unit="m")
                        for v, name in ((up, "up"), (across, "across"), (down, "down")))
    move_time = positive_float(move_time, "move_time", "pick_and_place", unit="s")
    d = as_finite_array(direction, (3,), "direction", "pick_and_place").copy()
    d[2] = 0.0
    if np.linalg.norm(d) < 1e-12:
        raise ValueError("direction must have a horizontal component")
    d /= np.linalg.norm(d)
    ez = np.array([0.0, 0.0, 1.0])
    p1 = p0 + up * ez
    p2 = p1 + across * d
    p3 = p2 - down * ez
    weights = np.sqrt([up, across, down])
    times = move_time * weights / weights.sum()
    points = [p0, p1, p2, p3]
    if return_trip:
        points += [p2, p1, p0]
        times = np.concatenate([times, times[::-1]])
    return CartesianPath(np.array(points), np.asarray(times, dtype=float),
                         name=f"pick and place ({1e3 * up:.0f} mm up, {1e3 * across:.0f} mm "
                              f"across, {1e3 * down:.0f} mm down)")


def circle(center: ArrayLike, radius: float, period: float, *, turns: float = 1.0,
           ramp: float | None = None) -> CartesianPath:
    """A horizontal circle, started and stopped smoothly.

    The angle follows ``phi(t) = omega * (t - ramp/2)`` in the middle and a quintic
    blend over ``ramp`` seconds at each end, so the platform starts and ends at rest.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre of the circle in m.
    radius : float
        Radius in m.
    period : float
        Time of one turn at full speed in s.
    turns : float, default 1
        Number of turns at full speed.
    ramp : float, optional
        Duration of the speed-up and of the slow-down in s (default ``period / 4``).

    Returns
    -------
    CartesianPath
        The path; the platform starts at ``center + (radius, 0, 0)``.

    Raises
    ------
    TypeError
        If ``center``, ``radius``, ``period`` or ``turns`` is not numbers.
    ValueError
        If they are not finite and positive, or ``ramp`` is out of range.
    """
    c = as_finite_array(center, (3,), "center", "circle", "a point in m")
    radius = positive_float(radius, "radius", "circle", unit="m")
    period = positive_float(period, "period", "circle", unit="s")
    turns = positive_float(turns, "turns", "circle")
    ramp = period / 4 if ramp is None else float(ramp)
    if not 0 < ramp <= turns * period:
        raise ValueError("ramp must be positive and at most turns * period")
    omega = 2 * np.pi / period
    cruise = turns * period
    total = cruise + ramp

    def angle(ts: NDArray[np.float64]):
        # speed profile: omega * s(t/ramp) up, omega, omega * (1 - s((t-cruise)/ramp)) down;
        # its integral gives the angle, exactly, from the quintic's antiderivative
        def s_int(x):  # integral of s over [0, x], x in [0, 1]
            x = np.clip(x, 0.0, 1.0)
            return x**4 * (2.5 - 3 * x + x**2)

        s_up, ds_up, _ = quintic(ts / ramp)
        s_dn, ds_dn, _ = quintic((ts - cruise) / ramp)
        rate = omega * (s_up - s_dn)
        phi = omega * ramp * s_int(ts / ramp) + omega * np.clip(ts - ramp, 0, None) \
            - omega * ramp * s_int((ts - cruise) / ramp) \
            - omega * np.clip(ts - cruise - ramp, 0, None)
        accel = omega * (ds_up / ramp - ds_dn / ramp)
        return phi, rate, accel

    def curve(ts):
        ts = np.clip(ts, 0.0, total)
        phi, w, alpha = angle(ts)
        cos, sin = np.cos(phi), np.sin(phi)
        p = c + radius * np.column_stack([cos, sin, np.zeros_like(cos)])
        v = radius * w[:, None] * np.column_stack([-sin, cos, np.zeros_like(cos)])
        a = radius * (alpha[:, None] * np.column_stack([-sin, cos, np.zeros_like(cos)])
                      - (w**2)[:, None] * np.column_stack([cos, sin, np.zeros_like(cos)]))
        return p, v, a

    return CartesianPath(np.array([c]), np.array([total]),
                         name=f"circle (radius {1e3 * radius:.0f} mm, period {period:g} s)",
                         curve=curve, total=total)


def joint_reference(robot: DeltaRobot, path: CartesianPath, t: ArrayLike, *,
                    derivatives: bool = False):
    """Joint angles (and rates) that put the platform on ``path`` at times ``t``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    path : CartesianPath
        The platform path.
    t : array_like, shape (n,)
        Times in s.
    derivatives : bool, default False
        Also return the joint rates ``J^-1 p_dot`` in rad/s.

    Returns
    -------
    theta : ndarray, shape (n, 3)
        Joint angles in rad.
    theta_dot : ndarray, shape (n, 3)
        Only with ``derivatives``.

    Raises
    ------
    UnreachableError
        If the path leaves the workspace; the message gives the first time.
    """
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    p, v, _ = path.evaluate(ts)
    try:
        theta = ik(robot, p)
    except ValueError as exc:
        index = getattr(exc, "index", None)
        when = f" at t = {ts[index]:.3f} s" if index is not None else ""
        raise type(exc)(f"the path {path.name!r} leaves the workspace{when}: {exc}") from exc
    if not derivatives:
        return theta
    jac = jacobian(robot, theta)
    theta_dot = np.linalg.solve(jac, v[:, :, None])[:, :, 0]
    return theta, theta_dot


def joint_reference_function(robot: DeltaRobot, path: CartesianPath,
                             ) -> Callable[[float], NDArray[np.float64]]:
    """The joint reference as a function of time, for :func:`deltalib.simulation.simulate`.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    path : CartesianPath
        The platform path.

    Returns
    -------
    callable
        ``r(t) -> theta`` of shape (3,), in rad.
    """
    def reference(t: float) -> NDArray[np.float64]:
        return joint_reference(robot, path, [t])[0]

    return reference
