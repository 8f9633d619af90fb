"""Joint-space dynamics of the delta robot: the paper's equation (14).

.. math::

    \\tau = M(\\theta)\\,\\ddot\\theta + P(\\theta, \\dot\\theta)\\,\\dot\\theta + \\Gamma(\\theta)

The model is a **lumped-mass** model, the usual simplification for delta robots
(Codourey 1998):

* each upper arm is a rigid body turning about its joint axis, with inertia
  ``I_arm = robot.upper_arm_joint_inertia + robot.motor_inertia`` (the motor's rotor
  and gearbox reflected to the joint) and its centre of mass at the fraction
  ``robot.upper_arm_com`` of its length ``L``;
* each forearm's mass is split between its two ends: the fraction
  ``robot.forearm_mass_split`` goes to the elbow, together with the elbow hardware,
  ``m_e = elbow_mass + forearm_mass_split * forearm_mass``; the rest goes to the
  platform, a point mass ``m_p = platform_mass + payload + 3 (1 - forearm_mass_split)
  forearm_mass``;
* the forearms' own rotational inertia is neglected (they are light rods whose ends
  move almost together).

With ``J`` the velocity Jacobian of :func:`deltalib.kinematics.jacobian`
(``p_dot = J theta_dot``) the energies are

.. math::

    T = \\tfrac12 \\dot\\theta^\\top I_a \\dot\\theta
        + \\tfrac12 m_p \\lVert J \\dot\\theta \\rVert^2, \\qquad
    V = -g \\sum_i (m_u c L + m_e L) \\sin\\theta_i + m_p g\\, p_z(\\theta),

with ``I_a = (I_arm + m_e L^2) I_3`` and ``z`` up. Lagrange's equations then give
``M = I_a + m_p J^T J``, ``Gamma = dV/dtheta`` and ``P theta_dot = m_p J^T Jdot
theta_dot`` (the platform's inertial force ``m_p p_ddot`` mapped to the joints by
``J^T``, the principle of virtual work).

``Jdot`` is computed exactly, not by finite differences, from the second time
derivative of each closure constraint ``|s_i|^2 = l^2`` (``s_i = p + r u_i - E_i``,
the forearm vector, ``E_i`` the elbow). See :func:`jacobian_derivative`.
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import _as_points, _jacobian_at, elbow_positions, fk, jacobian, platform_joints
from .robot import DeltaRobot

__all__ = [
    "arm_inertia",
    "coriolis",
    "elbow_mass",
    "forward_dynamics",
    "gravity_stiffness",
    "gravity_torque",
    "inverse_dynamics",
    "jacobian_derivative",
    "kinetic_energy",
    "mass_matrix",
    "nonlinear_plant",
    "platform_hessian",
    "platform_hessian_parts",
    "platform_mass",
    "potential_energy",
    "total_energy",
]

_EZ = np.array([0.0, 0.0, 1.0])

#: Names of the states, inputs and outputs of :func:`nonlinear_plant` and of
#: :func:`deltalib.linear.linearize`.
STATE_NAMES = ["theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3"]
INPUT_NAMES = ["tau1", "tau2", "tau3"]
OUTPUT_NAMES = ["theta1", "theta2", "theta3"]


# ---------------------------------------------------------------- lumped masses
def elbow_mass(robot: DeltaRobot) -> float:
    """Point mass lumped at each elbow, in kg.

    ``m_e = elbow_mass + forearm_mass_split * forearm_mass``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.

    Returns
    -------
    float
        The elbow mass of one arm, in kg.
    """
    return float(robot.elbow_mass + robot.forearm_mass_split * robot.forearm_mass)


def platform_mass(robot: DeltaRobot) -> float:
    """Point mass of the travelling platform in the lumped model, in kg.

    ``m_p = platform_mass + payload + 3 (1 - forearm_mass_split) forearm_mass``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.

    Returns
    -------
    float
        Platform, payload and the platform's share of the three forearms, in kg.
    """
    return float(robot.moving_platform_mass
                 + 3.0 * (1.0 - robot.forearm_mass_split) * robot.forearm_mass)


def arm_inertia(robot: DeltaRobot) -> float:
    """Inertia of one actuated arm about its joint axis, in kg m^2.

    ``I_arm + m_e L^2``: the upper arm, the motor and gearbox reflected to the joint,
    and the elbow point mass at distance ``L``. It is each diagonal entry of
    ``I_a`` in ``M = I_a + m_p J^T J``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.

    Returns
    -------
    float
        The inertia in kg m^2.
    """
    return float(robot.upper_arm_joint_inertia + robot.motor_inertia
                 + elbow_mass(robot) * robot.upper_arm**2)


def _arm_gravity_moment(robot: DeltaRobot) -> float:
    """``m_u c L + m_e L`` in kg m: first moment of one arm's masses about its axis."""
    return float(robot.upper_arm_mass * robot.upper_arm_com * robot.upper_arm
                 + elbow_mass(robot) * robot.upper_arm)


# ---------------------------------------------------------------- validation
def _as_joint(x: ArrayLike, what: str) -> tuple[NDArray[np.float64], bool]:
    """Validate joint values of shape (3,) or (n, 3); return (n, 3) and a 'single' flag."""
    return _as_points(x, what)


def _pair(theta: ArrayLike, other: ArrayLike, what: str):
    th, single = _as_joint(theta, "theta")
    ot, single2 = _as_joint(other, what)
    if ot.shape != th.shape:
        raise ValueError(
            f"{what} must have the same shape as theta, got {np.shape(other)} and "
            f"{np.shape(theta)}"
        )
    return th, ot, single and single2


def _out(arr: NDArray[Any], single: bool) -> NDArray[Any]:
    return arr[0] if single else arr


# ---------------------------------------------------------------- kinematic terms
def _singular(th: NDArray[np.float64], k: int) -> ValueError:
    where = "" if th.shape[0] == 1 else f"row {k}: "
    return ValueError(
        f"{where}theta = {np.array2string(np.degrees(th[k]), precision=2)} deg is at (or "
        "numerically at) a parallel (type II) singularity: the forearms are nearly coplanar "
        "and the platform's inertia seen from the joints is unbounded. Keep the robot away "
        "from the edge of its workspace (a simulation that stops here has left the useful "
        "workspace: add joint limits, a controller, or a shorter time)"
    )


def _jac(robot: DeltaRobot, th: NDArray[np.float64],
         p: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Batched Jacobian (n, 3, 3); a parallel singularity becomes a clear ValueError.

    ``p``, the platform positions at ``th`` if already known, saves a second ``fk``.
    """
    try:
        with np.errstate(all="ignore"):
            jac = jacobian(robot, th) if p is None else _jacobian_at(robot, th, p)
    except np.linalg.LinAlgError:
        for k in range(th.shape[0]):  # find the singular row, for the message
            try:
                jacobian(robot, th[k])
            except np.linalg.LinAlgError:
                raise _singular(th, k) from None
        raise  # pragma: no cover - a batch failing without a failing row
    jac = jac[None] if jac.ndim == 2 else jac
    bad = ~np.all(np.isfinite(jac), axis=(1, 2))
    if np.any(bad):
        raise _singular(th, int(np.argmax(bad)))
    return jac


def _kin(robot: DeltaRobot, th: NDArray[np.float64]):
    """Platform position, J, forearm vectors s (rows of J_x), E', E'' (all batched)."""
    p = np.atleast_2d(fk(robot, th))
    jac = _jac(robot, th, p)
    s = platform_joints(robot, p) - elbow_positions(robot, th)
    if s.ndim == 2:
        s = s[None]
    u = robot.arm_directions
    L = robot.upper_arm
    c = np.cos(th)[:, :, None]
    sn = np.sin(th)[:, :, None]
    de = L * (-sn * u[None] - c * _EZ)  # dE_i/dtheta_i, (n, 3, 3)
    dde = L * (-c * u[None] + sn * _EZ)  # d2E_i/dtheta_i2
    return p, jac, s, de, dde


def platform_hessian_parts(
    jac: NDArray[np.float64], s: NDArray[np.float64], de: NDArray[np.float64],
    dde: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Second derivatives d2p/dtheta_j dtheta_k, shape (n, 3(xyz), 3(j), 3(k)).

    The computation inside :func:`platform_hessian` (chapter 6 shows it), from the
    first-order quantities: ``jac`` the Jacobians (n, 3, 3), ``s`` the forearm vectors
    (n, 3, 3, row i for arm i), ``de`` and ``dde`` the first and second derivatives of
    the elbow positions with respect to their joint angles (n, 3, 3). Returns the
    array ``H`` with ``H[n, :, j, k] = d2p/dtheta_j dtheta_k``.

    Along a path theta(t) with theta_ddot = 0, the second derivative of the
    constraint gives ``s_i . p_ddot = s_i . E_i'' thd_i^2 - |p_dot - E_i' thd_i|^2``:
    a quadratic form in ``thd``. Its polarisation (the symmetric bilinear form whose
    diagonal it is) is, for the unit directions ``e_j`` and ``e_k``,
    ``c_i(j, k) = d_ij d_ik s_i . E_i'' - (J e_j - d_ij E_i') . (J e_k - d_ik E_i')``;
    then ``J_x H[:, j, k] = c(j, k)``.
    """
    n = jac.shape[0]
    eye = np.eye(3)
    # G[n, i, :, j] = J[:, j] - delta_ij E_i'  (the forearm velocity per unit thd_j)
    g = jac[:, None, :, :] - eye[None, :, None, :] * de[:, :, :, None]
    c = -np.einsum("nixj,nixk->nijk", g, g)
    diag = np.einsum("nix,nix->ni", s, dde)
    idx = np.arange(3)
    c[:, idx, idx, idx] += diag
    h = np.linalg.solve(s, c.reshape(n, 3, 9)).reshape(n, 3, 3, 3)
    return h


def platform_hessian(robot: DeltaRobot, theta: ArrayLike) -> NDArray[np.float64]:
    """Second derivatives of the platform position with respect to the joint angles.

    Computed exactly from the second derivative of the closure constraints (see the
    module docstring); no finite differences.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3, 3, 3) or (n, 3, 3, 3)
        ``H[a, j, k] = d2 p_a / (d theta_j d theta_k)`` in m/rad^2, symmetric in
        ``j, k``.

    Raises
    ------
    ValueError
        Wrong shape, NaN or inf, or an unreachable pose
        (:class:`~deltalib.kinematics.UnreachableError`).
    """
    th, single = _as_joint(theta, "theta")
    _, jac, s, de, dde = _kin(robot, th)
    return _out(platform_hessian_parts(jac, s, de, dde), single)


def jacobian_derivative(robot: DeltaRobot, theta: ArrayLike,
                        theta_dot: ArrayLike) -> NDArray[np.float64]:
    """Time derivative of the velocity Jacobian, ``Jdot``, exactly.

    ``Jdot = sum_k dJ/dtheta_k thd_k`` with ``dJ/dtheta_k`` from
    :func:`platform_hessian`; so ``p_ddot = J theta_ddot + Jdot theta_dot``, and
    ``Jdot theta_dot = J_x^{-1} c`` with
    ``c_i = s_i . E_i'' thd_i^2 - |p_dot - E_i' thd_i|^2``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``Jdot`` in m/(rad s).
    """
    th, thd, single = _pair(theta, theta_dot, "theta_dot")
    _, jac, s, de, dde = _kin(robot, th)
    h = platform_hessian_parts(jac, s, de, dde)
    return _out(np.einsum("najk,nk->naj", h, thd), single)


# ---------------------------------------------------------------- equation (14)
def mass_matrix(robot: DeltaRobot, theta: ArrayLike) -> NDArray[np.float64]:
    """Joint-space mass matrix ``M(theta) = I_a + m_p J^T J``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``M`` in kg m^2, symmetric positive definite.

    Raises
    ------
    ValueError
        Wrong shape, NaN or inf, or an unreachable pose
        (:class:`~deltalib.kinematics.UnreachableError`).

    Examples
    --------
    >>> import numpy as np
    >>> from deltalib import DeltaRobot
    >>> from deltalib.dynamics import mass_matrix
    >>> M = mass_matrix(DeltaRobot(), np.radians([30.0, 30.0, 30.0]))
    >>> bool(np.allclose(M, M.T))
    True
    """
    th, single = _as_joint(theta, "theta")
    jac = _jac(robot, th)
    m = arm_inertia(robot) * np.eye(3) + platform_mass(robot) * np.einsum(
        "naj,nak->njk", jac, jac)
    return _out(m, single)


def coriolis(robot: DeltaRobot, theta: ArrayLike, theta_dot: ArrayLike) -> NDArray[np.float64]:
    """Centrifugal and Coriolis matrix ``P(theta, theta_dot) = m_p J^T Jdot``.

    ``P theta_dot = m_p J^T (Jdot theta_dot)`` is the platform's velocity-dependent
    inertial force mapped to the joints. Of the many matrices with this product we
    choose ``m_p J^T Jdot``: it is linear in ``theta_dot``, and with it
    ``Mdot - 2 P = m_p (Jdot^T J - J^T Jdot)`` is skew-symmetric (the property
    passivity-based controllers use). The arms contribute nothing: they turn about
    fixed axes, so their inertia ``I_a`` is constant.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``P`` in kg m^2/s (``P @ theta_dot`` in N m).
    """
    th, thd, single = _pair(theta, theta_dot, "theta_dot")
    _, jac, s, de, dde = _kin(robot, th)
    jdot = np.einsum("najk,nk->naj", platform_hessian_parts(jac, s, de, dde), thd)
    return _out(platform_mass(robot) * np.einsum("naj,nak->njk", jac, jdot), single)


def gravity_torque(robot: DeltaRobot, theta: ArrayLike) -> NDArray[np.float64]:
    """Gravity vector ``Gamma(theta) = dV/dtheta``, the torque that holds a pose.

    ``Gamma_i = -g (m_u c L + m_e L) cos theta_i + m_p g J[2, i]``: the arm's own
    weight (negative: the motor must push the arm up) plus the platform's weight
    ``m_p g e_z`` mapped to the joints by ``J^T`` (virtual work).

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        ``Gamma`` in N m.
    """
    th, single = _as_joint(theta, "theta")
    jac = _jac(robot, th)
    g = robot.gravity
    gam = -g * _arm_gravity_moment(robot) * np.cos(th) + platform_mass(robot) * g * jac[:, 2, :]
    return _out(gam, single)


def gravity_stiffness(robot: DeltaRobot, theta: ArrayLike) -> NDArray[np.float64]:
    """``dGamma/dtheta``, the Hessian of the potential energy, exactly.

    ``d2V/dtheta2 = diag(g (m_u c L + m_e L) sin theta_i) + m_p g H_z`` with
    ``H_z = d2 p_z/dtheta2`` from :func:`platform_hessian`.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        Symmetric, in N m/rad. A negative eigenvalue means gravity pushes the robot
        away from rest along that direction.
    """
    th, single = _as_joint(theta, "theta")
    _, jac, s, de, dde = _kin(robot, th)
    hz = platform_hessian_parts(jac, s, de, dde)[:, 2]
    g = robot.gravity
    k = g * _arm_gravity_moment(robot) * np.sin(th)[:, :, None] * np.eye(3)[None]
    return _out(k + platform_mass(robot) * g * hz, single)


def potential_energy(robot: DeltaRobot, theta: ArrayLike) -> NDArray[np.float64] | float:
    """Gravitational potential energy ``V(theta)``, zero with the arms horizontal at z = 0.

    ``V = -g sum_i (m_u c L + m_e L) sin theta_i + m_p g p_z(theta)`` (z up).

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    float or ndarray, shape (n,)
        ``V`` in J.
    """
    th, single = _as_joint(theta, "theta")
    pz = np.atleast_2d(fk(robot, th))[:, 2]
    g = robot.gravity
    v = -g * _arm_gravity_moment(robot) * np.sin(th).sum(axis=1) + platform_mass(robot) * g * pz
    return float(v[0]) if single else v


def kinetic_energy(robot: DeltaRobot, theta: ArrayLike,
                   theta_dot: ArrayLike) -> NDArray[np.float64] | float:
    """Kinetic energy ``T = 1/2 thd^T I_a thd + 1/2 m_p |J thd|^2``.

    Computed from the arm and platform velocities (not from :func:`mass_matrix`), so
    that ``T = 1/2 thd^T M thd`` is a real check.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    float or ndarray, shape (n,)
        ``T`` in J.
    """
    th, thd, single = _pair(theta, theta_dot, "theta_dot")
    jac = _jac(robot, th)
    pdot = np.einsum("naj,nj->na", jac, thd)
    t = 0.5 * arm_inertia(robot) * np.sum(thd**2, axis=1) + 0.5 * platform_mass(
        robot) * np.sum(pdot**2, axis=1)
    return float(t[0]) if single else t


def total_energy(robot: DeltaRobot, theta: ArrayLike,
                 theta_dot: ArrayLike) -> NDArray[np.float64] | float:
    """Total mechanical energy ``T + V`` in J (constant in free motion).

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    float or ndarray, shape (n,)
        ``T + V`` in J.
    """
    return kinetic_energy(robot, theta, theta_dot) + potential_energy(robot, theta)


def inverse_dynamics(robot: DeltaRobot, theta: ArrayLike, theta_dot: ArrayLike,
                     theta_ddot: ArrayLike) -> NDArray[np.float64]:
    """Joint torques for a motion: ``tau = M theta_ddot + P theta_dot + Gamma``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta, theta_dot, theta_ddot : array_like, shape (3,) or (n, 3)
        Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        ``tau`` in N m.
    """
    th, thd, single = _pair(theta, theta_dot, "theta_dot")
    _, thdd, _ = _pair(theta, theta_ddot, "theta_ddot")
    _, jac, s, de, dde = _kin(robot, th)
    mp, g = platform_mass(robot), robot.gravity
    jdot_thd = np.einsum("najk,nj,nk->na", platform_hessian_parts(jac, s, de, dde), thd, thd)
    pddot = np.einsum("naj,nj->na", jac, thdd) + jdot_thd
    tau = (arm_inertia(robot) * thdd + mp * np.einsum("naj,na->nj", jac, pddot)
           - g * _arm_gravity_moment(robot) * np.cos(th) + mp * g * jac[:, 2, :])
    return _out(tau, single)


def forward_dynamics(robot: DeltaRobot, theta: ArrayLike, theta_dot: ArrayLike,
                     tau: ArrayLike) -> NDArray[np.float64]:
    """Joint accelerations under given torques: ``M^{-1} (tau - P theta_dot - Gamma)``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.
    tau : array_like, shape (3,) or (n, 3)
        Joint torques in N m.

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        ``theta_ddot`` in rad/s^2.

    Raises
    ------
    ValueError
        Wrong shapes, NaN or inf, or an unreachable pose
        (:class:`~deltalib.kinematics.UnreachableError`: the simulated robot has left the
        region where its forearms can be closed).
    """
    th, thd, single = _pair(theta, theta_dot, "theta_dot")
    _, tq, _ = _pair(theta, tau, "tau")
    _, jac, s, de, dde = _kin(robot, th)
    mp, g = platform_mass(robot), robot.gravity
    jdot_thd = np.einsum("najk,nj,nk->na", platform_hessian_parts(jac, s, de, dde), thd, thd)
    m = arm_inertia(robot) * np.eye(3) + mp * np.einsum("naj,nak->njk", jac, jac)
    rhs = (tq - mp * np.einsum("naj,na->nj", jac, jdot_thd)
           + g * _arm_gravity_moment(robot) * np.cos(th) - mp * g * jac[:, 2, :])
    try:
        thdd = np.linalg.solve(m, rhs[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        bad = np.linalg.cond(m) > 1e14
        raise _singular(th, int(np.argmax(bad))) from None
    if not np.all(np.isfinite(thdd)):
        raise _singular(th, int(np.argmax(~np.all(np.isfinite(thdd), axis=1))))
    return _out(thdd, single)


# ---------------------------------------------------------------- python-control
def nonlinear_plant(robot: DeltaRobot, name: str = "delta_robot") -> ct.NonlinearIOSystem:
    """The robot as a python-control nonlinear input/output system.

    ``d/dt [theta, theta_dot] = [theta_dot, forward_dynamics(robot, theta, theta_dot,
    tau)]`` with output ``theta``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    name : str, default "delta_robot"
        The system's name (used by ``control.interconnect``).

    Returns
    -------
    control.NonlinearIOSystem
        States ``theta1, theta2, theta3`` (rad) and ``dtheta1, dtheta2, dtheta3``
        (rad/s); inputs ``tau1, tau2, tau3`` (N m); outputs ``theta1, theta2,
        theta3`` (rad). Usable with ``control.input_output_response`` and
        ``control.linearize``.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from deltalib import DeltaRobot
    >>> from deltalib.dynamics import nonlinear_plant, gravity_torque
    >>> robot = DeltaRobot()
    >>> theta0 = np.radians([30.0, 30.0, 30.0])
    >>> sys = nonlinear_plant(robot)
    >>> x0 = np.concatenate([theta0, np.zeros(3)])
    >>> float(np.abs(sys.dynamics(0, x0, gravity_torque(robot, theta0))).max()) < 1e-12
    True
    """
    if not isinstance(robot, DeltaRobot):
        raise ValueError(f"robot must be a DeltaRobot, got {type(robot).__name__}")

    def updfcn(t: float, x: NDArray[np.float64], u: NDArray[np.float64],
               params: dict | None) -> NDArray[np.float64]:
        x = np.asarray(x, dtype=float)
        return np.concatenate([x[3:], forward_dynamics(robot, x[:3], x[3:], u)])

    def outfcn(t: float, x: NDArray[np.float64], u: NDArray[np.float64],
               params: dict | None) -> NDArray[np.float64]:
        return np.asarray(x, dtype=float)[:3]

    return ct.nlsys(updfcn, outfcn, states=list(STATE_NAMES), inputs=list(INPUT_NAMES),
                    outputs=list(OUTPUT_NAMES), name=name)
