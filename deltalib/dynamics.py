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

    T &= \\tfrac12 \\dot\\theta^\\top I_a \\dot\\theta
        + \\tfrac12 m_p \\lVert J \\dot\\theta \\rVert^2, \\\\
    V &= -g \\sum_i (m_u c L + m_e L) \\sin\\theta_i + m_p g\\, p_z(\\theta),

with ``I_a = (I_arm + m_e L^2) I_3`` and ``z`` up. Lagrange's equations then give
``M = I_a + m_p J^T J``, ``Gamma = dV/dtheta`` and ``P theta_dot = m_p J^T Jdot
theta_dot`` (the platform's inertial force ``m_p p_ddot`` mapped to the joints by
``J^T``, the principle of virtual work).

``Jdot`` is computed exactly, not by finite differences, from the second time
derivative of each closure constraint ``|s_i|^2 = l^2`` (``s_i = p + r u_i - E_i``,
the forearm vector, ``E_i`` the elbow). See :func:`jacobian_derivative`.

**One pose or many, and why one pose is written by hand.** Every function takes one
pose (shape (3,)) or a batch (n, 3). The batched code is NumPy, and for a single pose
its cost is the fixed overhead of its hundred-odd small NumPy calls: 110-180 us for
:func:`forward_dynamics`, :func:`mass_matrix` or :func:`gravity_torque`, for a few
hundred floating-point operations. A 1 kHz closed loop integrated with RK4 evaluates the
dynamics of one pose 4000 times per simulated second (and the gravity compensation 1000
times more), so that overhead alone made the loop slower than real time. A pose of shape
(3,) therefore takes a hand-written path on Python floats and :mod:`math`
(``_forward_one``, ``_mass_one`` and friends, on the kinematics of
``deltalib.kinematics._kinematics_one``): the same formulas, 5-13 us, within 1.5x of
the bare float arithmetic. It is plain Python, so it needs no compiler and reads like
the formulas. Whatever it doubts (a pose with no solution or near one, near a parallel
singularity, a mass matrix not safely positive definite, input that is not three finite
numbers) goes to the batched code, which answers or raises: results agree to round-off
(tested to 1e-12 with hypothesis) and the errors are the batched path's by
construction. :func:`forward_dynamics`, :func:`mass_matrix`, :func:`gravity_torque`,
:func:`coriolis`, :func:`inverse_dynamics` and :func:`nonlinear_plant` have it; the
energies, :func:`platform_hessian`, :func:`jacobian_derivative` and
:func:`gravity_stiffness` take the batched path for one pose too.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import (
    _as_points,
    _jacobian_at,
    _kinematics_one,
    _one_pose,
    elbow_positions,
    fk,
    jacobian,
    platform_joints,
)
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).

    Returns
    -------
    float
        The elbow mass of one arm, in kg.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    return float(robot.elbow_mass + robot.forearm_mass_split * robot.forearm_mass)


def platform_mass(robot: DeltaRobot) -> float:
    """Point mass of the travelling platform in the lumped model, in kg.

    ``m_p = platform_mass + payload + 3 (1 - forearm_mass_split) forearm_mass``.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).

    Returns
    -------
    float
        Platform, payload and the platform's share of the three forearms, in kg.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    return float(robot.moving_platform_mass
                 + 3.0 * (1.0 - robot.forearm_mass_split) * robot.forearm_mass)


def arm_inertia(robot: DeltaRobot) -> float:
    """Inertia of one actuated arm about its joint axis, in kg m^2.

    ``I_arm + m_e L^2``: the upper arm, the motor and gearbox reflected to the joint,
    and the elbow point mass at distance ``L``. It is each diagonal entry of
    ``I_a`` in ``M = I_a + m_p J^T J``.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).

    Returns
    -------
    float
        The inertia in kg m^2.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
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
    # g[n, i, :, j] = J[:, j] - delta_ij E_i'  (the forearm velocity per unit thd_j)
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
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
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``Jdot`` in m/(rad s).
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    th, thd, single = _pair(theta, theta_dot, "theta_dot")
    _, jac, s, de, dde = _kin(robot, th)
    h = platform_hessian_parts(jac, s, de, dde)
    return _out(np.einsum("najk,nk->naj", h, thd), single)


# ---------------------------------------------------------------- one pose, by hand
# Why by hand: see the module docstring. Each function below returns None where it has
# any doubt, and the public function then runs the batched code.

def _dynamics_constants(robot: DeltaRobot) -> tuple[float, float, float, float]:
    """``(I_a, m_p, g m_1, m_p g)`` as floats (``m_1 = m_u c L + m_e L``), once per robot.

    Kept in the instance ``__dict__`` like the robot's cached properties (the robot is
    immutable).
    """
    try:
        return robot.__dict__["_lean_dynamics"]
    except KeyError:
        pass
    mp, g = platform_mass(robot), float(robot.gravity)
    consts = (arm_inertia(robot), mp, g * _arm_gravity_moment(robot), mp * g)
    robot.__dict__["_lean_dynamics"] = consts
    return consts


def _lean_kin(robot: DeltaRobot, theta: Any) -> tuple | None:
    """The one-pose kinematics of ``theta`` (see ``kinematics._kinematics_one``), or None."""
    t = _one_pose(theta)
    return None if t is None else _kinematics_one(robot, *t)


def _jdot_thd_one(kin: tuple, w1: float, w2: float, w3: float) -> tuple[float, float, float]:
    """``Jdot theta_dot = J_x^{-1} c`` for one pose, ``c_i = s_i . E_i'' thd_i^2 - |p_dot -
    E_i' thd_i|^2`` (see :func:`jacobian_derivative`)."""
    _, _, _, _, (d1, d2, d3), (q1, q2, q3), _, (j1, j2, j3), (e1, e2, e3) = kin
    px = j1[0] * w1 + j2[0] * w2 + j3[0] * w3  # p_dot = J theta_dot
    py = j1[1] * w1 + j2[1] * w2 + j3[1] * w3
    pz = j1[2] * w1 + j2[2] * w2 + j3[2] * w3
    x, y, z = px - d1[0] * w1, py - d1[1] * w1, pz - d1[2] * w1  # the forearm's velocity
    k1 = e1 * (w1 * w1) - (x * x + y * y + z * z)
    x, y, z = px - d2[0] * w2, py - d2[1] * w2, pz - d2[2] * w2
    k2 = e2 * (w2 * w2) - (x * x + y * y + z * z)
    x, y, z = px - d3[0] * w3, py - d3[1] * w3, pz - d3[2] * w3
    k3 = e3 * (w3 * w3) - (x * x + y * y + z * z)
    return (q1[0] * k1 + q2[0] * k2 + q3[0] * k3, q1[1] * k1 + q2[1] * k2 + q3[1] * k3,
            q1[2] * k1 + q2[2] * k2 + q3[2] * k3)


def _mass_one(ia: float, mp: float, jac: tuple) -> tuple[float, ...]:
    """The six distinct entries ``(M11, M12, M13, M22, M23, M33)`` of ``I_a + m_p J^T J``."""
    j1, j2, j3 = jac
    return (ia + mp * (j1[0] * j1[0] + j1[1] * j1[1] + j1[2] * j1[2]),
            mp * (j1[0] * j2[0] + j1[1] * j2[1] + j1[2] * j2[2]),
            mp * (j1[0] * j3[0] + j1[1] * j3[1] + j1[2] * j3[2]),
            ia + mp * (j2[0] * j2[0] + j2[1] * j2[1] + j2[2] * j2[2]),
            mp * (j2[0] * j3[0] + j2[1] * j3[1] + j2[2] * j3[2]),
            ia + mp * (j3[0] * j3[0] + j3[1] * j3[1] + j3[2] * j3[2]))


def _jt(jac: tuple, x: float, y: float, z: float) -> tuple[float, float, float]:
    """``J^T v`` for the Jacobian given by its columns."""
    j1, j2, j3 = jac
    return (j1[0] * x + j1[1] * y + j1[2] * z, j2[0] * x + j2[1] * y + j2[2] * z,
            j3[0] * x + j3[1] * y + j3[2] * z)


def _solve_spd(m: tuple[float, ...], r1: float, r2: float,
               r3: float) -> tuple[float, float, float] | None:
    """``M^{-1} r`` by Cholesky for ``M`` given as in :func:`_mass_one`; None unless ``M``
    is safely positive definite (then the batched path decides)."""
    m11, m12, m13, m22, m23, m33 = m
    if not m11 > 0.0:
        return None
    l11 = math.sqrt(m11)
    l21, l31 = m12 / l11, m13 / l11
    d2 = m22 - l21 * l21
    if not d2 > 1e-12 * m22:
        return None
    l22 = math.sqrt(d2)
    l32 = (m23 - l31 * l21) / l22
    d3 = m33 - l31 * l31 - l32 * l32
    if not d3 > 1e-12 * m33:
        return None
    l33 = math.sqrt(d3)
    y1 = r1 / l11
    y2 = (r2 - l21 * y1) / l22
    x3 = (r3 - l31 * y1 - l32 * y2) / l33 / l33
    x2 = (y2 - l32 * x3) / l22
    return (y1 - l21 * x2 - l31 * x3) / l11, x2, x3


def _forward_one(robot: DeltaRobot, kin: tuple, w1: float, w2: float, w3: float, u1: float,
                 u2: float, u3: float) -> tuple[float, float, float] | None:
    """:func:`forward_dynamics` of one pose in floats (None: the batched path decides)."""
    ia, mp, gk, mpg = _dynamics_constants(robot)
    (c1, c2, c3), jac = kin[0], kin[7]
    f1, f2, f3 = _jt(jac, *_jdot_thd_one(kin, w1, w2, w3))  # J^T Jdot thd
    g1, g2, g3 = jac[0][2], jac[1][2], jac[2][2]  # the row J[2, :]
    return _solve_spd(_mass_one(ia, mp, jac), u1 - mp * f1 + gk * c1 - mpg * g1,
                      u2 - mp * f2 + gk * c2 - mpg * g2, u3 - mp * f3 + gk * c3 - mpg * g3)


def _inverse_one(robot: DeltaRobot, kin: tuple, w1: float, w2: float, w3: float, a1: float,
                 a2: float, a3: float) -> tuple[float, float, float]:
    """:func:`inverse_dynamics` of one pose in floats."""
    ia, mp, gk, mpg = _dynamics_constants(robot)
    (c1, c2, c3), jac = kin[0], kin[7]
    j1, j2, j3 = jac
    x, y, z = _jdot_thd_one(kin, w1, w2, w3)
    x += j1[0] * a1 + j2[0] * a2 + j3[0] * a3  # p_ddot = J thdd + Jdot thd
    y += j1[1] * a1 + j2[1] * a2 + j3[1] * a3
    z += j1[2] * a1 + j2[2] * a2 + j3[2] * a3
    f1, f2, f3 = _jt(jac, x, y, z)
    return (ia * a1 + mp * f1 - gk * c1 + mpg * j1[2], ia * a2 + mp * f2 - gk * c2 + mpg * j2[2],
            ia * a3 + mp * f3 - gk * c3 + mpg * j3[2])


def _gravity_one(robot: DeltaRobot, kin: tuple) -> tuple[float, float, float]:
    """:func:`gravity_torque` of one pose in floats: ``m_p g J[2, i] - g m_1 cos theta_i``."""
    _, _, gk, mpg = _dynamics_constants(robot)
    (c1, c2, c3), (j1, j2, j3) = kin[0], kin[7]
    return mpg * j1[2] - gk * c1, mpg * j2[2] - gk * c2, mpg * j3[2] - gk * c3


def _coriolis_one(robot: DeltaRobot, kin: tuple, w1: float, w2: float,
                  w3: float) -> tuple[tuple[float, float, float], ...]:
    """:func:`coriolis` of one pose in floats, the rows of ``P = m_p J^T Jdot``.

    ``Jdot = J_x^{-1} D`` with ``D[i, j] = d_ij (s_i . E_i'' thd_i + E_i' . v_i) - J[:, j]
    . v_i`` and ``v_i = p_dot - E_i' thd_i``: :func:`platform_hessian_parts` contracted
    with ``thd``.
    """
    mp = _dynamics_constants(robot)[1]
    de, (q1, q2, q3), jac, sdd = kin[4], kin[5], kin[7], kin[8]
    j1, j2, j3 = jac
    px = j1[0] * w1 + j2[0] * w2 + j3[0] * w3  # p_dot = J theta_dot
    py = j1[1] * w1 + j2[1] * w2 + j3[1] * w3
    pz = j1[2] * w1 + j2[2] * w2 + j3[2] * w3
    rows = []  # D, row by row
    for i, wi in enumerate((w1, w2, w3)):
        d = de[i]
        vx, vy, vz = px - d[0] * wi, py - d[1] * wi, pz - d[2] * wi
        row = [-(j1[0] * vx + j1[1] * vy + j1[2] * vz), -(j2[0] * vx + j2[1] * vy + j2[2] * vz),
               -(j3[0] * vx + j3[1] * vy + j3[2] * vz)]
        row[i] += sdd[i] * wi + (d[0] * vx + d[1] * vy + d[2] * vz)
        rows.append(row)
    (d11, d12, d13), (d21, d22, d23), (d31, d32, d33) = rows
    jdot = ((q1[0] * d11 + q2[0] * d21 + q3[0] * d31, q1[1] * d11 + q2[1] * d21 + q3[1] * d31,
             q1[2] * d11 + q2[2] * d21 + q3[2] * d31),
            (q1[0] * d12 + q2[0] * d22 + q3[0] * d32, q1[1] * d12 + q2[1] * d22 + q3[1] * d32,
             q1[2] * d12 + q2[2] * d22 + q3[2] * d32),
            (q1[0] * d13 + q2[0] * d23 + q3[0] * d33, q1[1] * d13 + q2[1] * d23 + q3[1] * d33,
             q1[2] * d13 + q2[2] * d23 + q3[2] * d33))  # columns of Jdot
    return tuple(tuple(mp * (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) for b in jdot)
                 for a in jac)


def _lean_forward(robot: DeltaRobot, theta: Any, theta_dot: Any, tau: Any) -> NDArray | None:
    w, u = _one_pose(theta_dot), _one_pose(tau)
    kin = None if w is None or u is None else _lean_kin(robot, theta)
    acc = None if kin is None else _forward_one(robot, kin, *w, *u)
    return None if acc is None else np.array(acc)


def _lean_inverse(robot: DeltaRobot, theta: Any, theta_dot: Any,
                  theta_ddot: Any) -> NDArray | None:
    w, a = _one_pose(theta_dot), _one_pose(theta_ddot)
    kin = None if w is None or a is None else _lean_kin(robot, theta)
    return None if kin is None else np.array(_inverse_one(robot, kin, *w, *a))


def _lean_mass(robot: DeltaRobot, theta: Any) -> NDArray | None:
    kin = _lean_kin(robot, theta)
    if kin is None:
        return None
    ia, mp, _, _ = _dynamics_constants(robot)
    m11, m12, m13, m22, m23, m33 = _mass_one(ia, mp, kin[7])
    return np.array([[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]])


def _lean_gravity(robot: DeltaRobot, theta: Any) -> NDArray | None:
    kin = _lean_kin(robot, theta)
    return None if kin is None else np.array(_gravity_one(robot, kin))


def _lean_coriolis(robot: DeltaRobot, theta: Any, theta_dot: Any) -> NDArray | None:
    w = _one_pose(theta_dot)
    kin = None if w is None else _lean_kin(robot, theta)
    return None if kin is None else np.array(_coriolis_one(robot, kin, *w))


# ---------------------------------------------------------------- equation (14)
def mass_matrix(robot: DeltaRobot, theta: ArrayLike) -> NDArray[np.float64]:
    """Joint-space mass matrix ``M(theta) = I_a + m_p J^T J``.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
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
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    m = _lean_mass(robot, theta)  # one pose: by hand (see _dynamics_constants)
    if m is not None:
        return m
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        ``P`` in kg m^2/s (``P @ theta_dot`` in N m).
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    p = _lean_coriolis(robot, theta, theta_dot)  # one pose: by hand
    if p is not None:
        return p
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        ``Gamma`` in N m.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    gam = _lean_gravity(robot, theta)  # one pose: by hand
    if gam is not None:
        return gam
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    ndarray, shape (3, 3) or (n, 3, 3)
        Symmetric, in N m/rad. A negative eigenvalue means gravity pushes the robot
        away from rest along that direction.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta : array_like, shape (3,) or (n, 3)
        Joint angles in rad.

    Returns
    -------
    float or ndarray, shape (n,)
        ``V`` in J.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    float or ndarray, shape (n,)
        ``T`` in J.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta, theta_dot : array_like, shape (3,) or (n, 3)
        Joint angles in rad and joint rates in rad/s.

    Returns
    -------
    float or ndarray, shape (n,)
        ``T + V`` in J.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    return kinetic_energy(robot, theta, theta_dot) + potential_energy(robot, theta)


def inverse_dynamics(robot: DeltaRobot, theta: ArrayLike, theta_dot: ArrayLike,
                     theta_ddot: ArrayLike) -> NDArray[np.float64]:
    """Joint torques for a motion: ``tau = M theta_ddot + P theta_dot + Gamma``.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    theta, theta_dot, theta_ddot : array_like, shape (3,) or (n, 3)
        Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).

    Returns
    -------
    ndarray, shape (3,) or (n, 3)
        ``tau`` in N m.
    """
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    tau = _lean_inverse(robot, theta, theta_dot, theta_ddot)  # one pose: by hand
    if tau is not None:
        return tau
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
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
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot
    thdd = _lean_forward(robot, theta, theta_dot, tau)  # one pose: by hand
    if thdd is not None:
        return thdd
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
    robot : DeltaRobot or str
        The robot, or the name of a preset (:meth:`DeltaRobot.preset`).
    name : str, default "delta_robot"
        The system's name (used by ``control.interconnect``).

    Returns
    -------
    control.NonlinearIOSystem
        States ``theta1, theta2, theta3`` (rad) and ``dtheta1, dtheta2, dtheta3``
        (rad/s); inputs ``tau1, tau2, tau3`` (N m); outputs ``theta1, theta2,
        theta3`` (rad). Usable with ``control.input_output_response`` and
        ``control.linearize``. Its right-hand side takes the one-pose path (see the
        module docstring). It also carries ``fixed_step(method, t, x, u, h, n)``: ``n``
        steps of RK4 (``"rk4"``) or of the midpoint method (``"rk2"``) with ``u`` held,
        the arithmetic of :func:`deltalib.simulation.simulate`'s fixed-step
        integrators done on Python floats (the same numbers, about 1.6x cheaper than
        four calls of ``dynamics`` and the NumPy arithmetic between them); it returns
        None where it has any doubt, and the caller then integrates with ``dynamics``.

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
    robot = DeltaRobot.preset(robot)  # a preset name stands for its robot

    def updfcn(t: float, x: NDArray[np.float64], u: NDArray[np.float64],
               params: dict | None) -> NDArray[np.float64]:
        # the integrators call this with float arrays of shapes (6,) and (3,): straight to
        # the one-pose path (what forward_dynamics does for one pose, minus its checks)
        if (type(x) is np.ndarray and type(u) is np.ndarray and x.dtype == np.float64
                and u.dtype == np.float64 and x.shape == (6,) and u.shape == (3,)):
            t1, t2, t3, w1, w2, w3 = x.tolist()
            u1, u2, u3 = u.tolist()
            if math.isfinite(t1 + t2 + t3 + w1 + w2 + w3 + u1 + u2 + u3):
                kin = _kinematics_one(robot, t1, t2, t3)
                acc = None if kin is None else _forward_one(robot, kin, w1, w2, w3, u1, u2, u3)
                if acc is not None:
                    return np.array((w1, w2, w3, *acc))
        x = np.asarray(x, dtype=float)
        return np.concatenate([x[3:], forward_dynamics(robot, x[:3], x[3:], u)])

    def outfcn(t: float, x: NDArray[np.float64], u: NDArray[np.float64],
               params: dict | None) -> NDArray[np.float64]:
        return np.asarray(x, dtype=float)[:3]

    plant = ct.nlsys(updfcn, outfcn, states=list(STATE_NAMES), inputs=list(INPUT_NAMES),
                     outputs=list(OUTPUT_NAMES), name=name)
    plant.fixed_step = functools.partial(_fixed_step_one, robot)
    return plant


def _fixed_step_one(robot: DeltaRobot, method: str, t: float, x: NDArray[np.float64],
                    u: NDArray[np.float64], h: float, n: int) -> NDArray[np.float64] | None:
    """``n`` explicit Runge-Kutta steps of length ``h`` of the robot, on Python floats.

    The arithmetic of ``deltalib.simulation``'s fixed-step integrators (the classical
    fourth-order method, ``"rk4"``, or the midpoint method, ``"rk2"``, with ``u`` held),
    operation for operation, on the one-pose dynamics: the same numbers (to the last
    bit, tests/test_dynamics.py) without the NumPy calls on arrays of six numbers that
    cost more than the dynamics themselves. ``t`` is unused (the robot is
    time-invariant). Returns None where any stage is doubtful (the caller then
    integrates with ``plant.dynamics``), or for anything but float arrays (6,) and (3,)
    and a method it does not know.
    """
    if not (type(x) is np.ndarray and type(u) is np.ndarray and x.dtype == np.float64
            and u.dtype == np.float64 and x.shape == (6,) and u.shape == (3,)
            and method in ("rk4", "rk2")):
        return None
    q1, q2, q3, w1, w2, w3 = x.tolist()
    u1, u2, u3 = u.tolist()
    if not math.isfinite(q1 + q2 + q3 + w1 + w2 + w3 + u1 + u2 + u3):
        return None
    one, fwd = _kinematics_one, _forward_one
    hh, h6 = 0.5 * h, h / 6.0
    for _ in range(n):
        kin = one(robot, q1, q2, q3)
        a = None if kin is None else fwd(robot, kin, w1, w2, w3, u1, u2, u3)
        if a is None:
            return None
        v1, v2, v3 = w1 + hh * a[0], w2 + hh * a[1], w3 + hh * a[2]  # k1 = (w, a)
        kin = one(robot, q1 + hh * w1, q2 + hh * w2, q3 + hh * w3)
        b = None if kin is None else fwd(robot, kin, v1, v2, v3, u1, u2, u3)
        if b is None:
            return None
        if method == "rk2":  # x + h k2, k2 = f(x + h/2 k1) = (v, b)
            q1, q2, q3 = q1 + h * v1, q2 + h * v2, q3 + h * v3
            w1, w2, w3 = w1 + h * b[0], w2 + h * b[1], w3 + h * b[2]
            continue
        z1, z2, z3 = w1 + hh * b[0], w2 + hh * b[1], w3 + hh * b[2]
        kin = one(robot, q1 + hh * v1, q2 + hh * v2, q3 + hh * v3)
        c = None if kin is None else fwd(robot, kin, z1, z2, z3, u1, u2, u3)
        if c is None:
            return None
        y1, y2, y3 = w1 + h * c[0], w2 + h * c[1], w3 + h * c[2]
        kin = one(robot, q1 + h * z1, q2 + h * z2, q3 + h * z3)
        d = None if kin is None else fwd(robot, kin, y1, y2, y3, u1, u2, u3)
        if d is None:
            return None
        # x + h/6 (k1 + 2 k2 + 2 k3 + k4), k2 = (v, b), k3 = (z, c), k4 = (y, d)
        q1 = q1 + h6 * (w1 + 2.0 * v1 + 2.0 * z1 + y1)
        q2 = q2 + h6 * (w2 + 2.0 * v2 + 2.0 * z2 + y2)
        q3 = q3 + h6 * (w3 + 2.0 * v3 + 2.0 * z3 + y3)
        w1 = w1 + h6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
        w2 = w2 + h6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
        w3 = w3 + h6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
    return np.array((q1, q2, q3, w1, w2, w3))
