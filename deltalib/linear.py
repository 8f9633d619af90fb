"""Operating points and the linearised robot: the paper's equation (15).

About a pose ``theta0`` held at rest by the constant torque ``tau0 = Gamma(theta0)``
the deviations ``dtheta = theta - theta0`` and ``dtau = tau - tau0`` obey, to first
order,

.. math::

    \\frac{d}{dt}\\begin{bmatrix}\\delta\\theta \\\\ \\delta\\dot\\theta\\end{bmatrix}
    &= \\begin{bmatrix} 0 & I \\\\ A_{21} & 0 \\end{bmatrix}
      \\begin{bmatrix}\\delta\\theta \\\\ \\delta\\dot\\theta\\end{bmatrix} \\\\
    &\\quad + \\begin{bmatrix} 0 \\\\ M_0^{-1} \\end{bmatrix} \\delta\\tau, \\\\
    A_{21} &= -M_0^{-1} \\Gamma_\\theta, \\qquad
    \\Gamma_\\theta = \\frac{\\partial \\Gamma}{\\partial \\theta}(\\theta_0),

with ``M_0 = M(theta0)`` and the gravity stiffness ``Gamma_theta``. The velocity terms
``P theta_dot`` are quadratic in ``theta_dot`` and vanish to first order at rest; the
term ``dM^{-1}/dtheta (tau0 - Gamma)`` vanishes because ``tau0 = Gamma(theta0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .dynamics import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    STATE_NAMES,
    gravity_stiffness,
    gravity_torque,
    mass_matrix,
)
from .kinematics import _as_point, fk, ik
from .robot import DeltaRobot

__all__ = ["OperatingPoint", "holding_torque", "linearize", "operating_point"]


@dataclass(frozen=True)
class OperatingPoint:
    """A pose held at rest, and the torque that holds it.

    Attributes
    ----------
    theta : ndarray, shape (3,)
        Joint angles in rad.
    tau : ndarray, shape (3,)
        Holding torque ``Gamma(theta)`` in N m.
    p : ndarray, shape (3,)
        Platform position in m.
    """

    theta: NDArray[np.float64]
    tau: NDArray[np.float64]
    p: NDArray[np.float64]

    @property
    def x(self) -> NDArray[np.float64]:
        """The state at rest ``[theta, 0, 0, 0]``, shape (6,), for ``ct.linearize``."""
        return np.concatenate([self.theta, np.zeros(3)])

    @property
    def u(self) -> NDArray[np.float64]:
        """The input ``tau``, shape (3,), in N m."""
        return self.tau.copy()


def _theta(theta0: ArrayLike | OperatingPoint) -> NDArray[np.float64]:
    if isinstance(theta0, OperatingPoint):
        return np.asarray(theta0.theta, dtype=float)
    th = _as_point(theta0, "theta0", "3 joint angles in rad")
    if np.any(np.abs(th) > np.pi):
        raise ValueError(
            f"theta0 = {np.asarray(theta0).tolist()} lies beyond +-180 deg as radians, far"
            " outside the joint limits: joint angles are in rad; if these are degrees,"
            " pass np.radians(...)"
        )
    return th


def holding_torque(robot: DeltaRobot, theta0: ArrayLike) -> NDArray[np.float64]:
    """The constant joint torque that holds the robot still at ``theta0``.

    At rest ``theta_dot = theta_ddot = 0``, so equation (14) leaves ``tau0 =
    Gamma(theta0)`` (:func:`deltalib.dynamics.gravity_torque`).

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta0 : array_like, shape (3,)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3,)
        ``tau0`` in N m.
    """
    return gravity_torque(DeltaRobot.preset(robot), _theta(theta0))


def operating_point(robot: DeltaRobot, *, theta: ArrayLike | None = None,
                    p: ArrayLike | None = None) -> OperatingPoint:
    """The operating point at a pose given by joint angles or by a platform position.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,), optional
        Joint angles in rad.
    p : array_like, shape (3,), optional
        Platform position in m (converted with :func:`deltalib.kinematics.ik`).

    Returns
    -------
    OperatingPoint
        ``theta``, the holding torque ``tau`` and the platform position ``p``.

    Raises
    ------
    ValueError
        If neither or both of ``theta`` and ``p`` are given, or the pose is
        unreachable (:class:`~deltalib.kinematics.UnreachableError`).

    Examples
    --------
    >>> from deltalib import DeltaRobot
    >>> from deltalib.linear import operating_point
    >>> op = operating_point(DeltaRobot(), p=[0.0, 0.0, -0.45])
    >>> op.tau.shape
    (3,)
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    if (theta is None) == (p is None):
        raise ValueError("give the pose as joint angles theta=... (rad) or as a platform "
                         "position p=... (m), exactly one of them")
    if p is not None:
        pp = np.asarray(p, dtype=float)
        if pp.shape != (3,):
            raise ValueError(f"p must have shape (3,) (x, y, z in m), got shape {pp.shape}")
        th = np.asarray(ik(robot, pp), dtype=float)
    else:
        th = _theta(theta)
    pos = np.asarray(fk(robot, th), dtype=float)
    return OperatingPoint(theta=th, tau=gravity_torque(robot, th), p=pos)


def linearize(robot: DeltaRobot, theta0: ArrayLike | OperatingPoint,
              *, name: str = "delta_robot_lin") -> ct.StateSpace:
    """The robot linearised about rest at ``theta0`` (the paper's equation (15)).

    ``A = [[0, I], [A_21, 0]]`` with ``A_21 = -M0^{-1} Gamma_theta``,
    ``B = [[0], [M0^{-1}]]``, ``C = [I, 0]``, ``D = 0``.

    The gravity stiffness ``Gamma_theta = dGamma/dtheta`` is the Hessian of the
    potential energy, computed exactly (:func:`deltalib.dynamics.gravity_stiffness`):
    the arm terms are explicit,
    ``g (m_u c L + m_e L) sin theta_i`` on the diagonal, and the platform term is
    ``m_p g d2p_z/dtheta2``, whose second derivatives come from differentiating the
    closure constraints ``|s_i|^2 = l^2`` twice (the same formula as ``Jdot
    theta_dot`` with ``theta_ddot = 0``) and polarising that quadratic form. No
    finite differences are involved.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta0 : array_like, shape (3,), or OperatingPoint
        The pose in rad (held at rest by ``holding_torque(robot, theta0)``).
    name : str, default "delta_robot_lin"
        The system's name.

    Returns
    -------
    control.StateSpace
        Continuous-time system in **deviation variables**: states ``theta1..3``
        (``theta - theta0``, rad) and ``dtheta1..3`` (rad/s), inputs ``tau1..3``
        (``tau - tau0``, N m), outputs ``theta1..3`` (``theta - theta0``, rad). The
        names are those of :func:`deltalib.dynamics.nonlinear_plant`, as
        ``control.linearize`` would give.

    Raises
    ------
    ValueError
        Wrong shape, NaN, or an unreachable pose.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    th = _theta(theta0)
    m0 = mass_matrix(robot, th)
    minv = np.linalg.inv(m0)
    k = -minv @ gravity_stiffness(robot, th)
    z, eye = np.zeros((3, 3)), np.eye(3)
    a = np.block([[z, eye], [k, z]])
    b = np.vstack([z, minv])
    c = np.hstack([eye, z])
    return ct.ss(a, b, c, np.zeros((3, 3)), states=list(STATE_NAMES),
                 inputs=list(INPUT_NAMES), outputs=list(OUTPUT_NAMES), name=name)
