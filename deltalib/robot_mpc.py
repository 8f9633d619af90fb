"""MPC for the nonlinear robot: four ways of putting a linear MPC in front of it.

A :class:`~deltalib.mpc.LinearMPC` predicts with a linear model; the robot is not
linear. This module builds controllers for the nonlinear robot
(:func:`deltalib.dynamics.nonlinear_plant`) that differ in how much of the
nonlinearity they take off the MPC's hands. All of them measure the joint angles only
(an estimator reconstructs the rates), work in SI units (rad, N m), respect the torque
limits ``|tau_i| <= robot.torque_limit`` at every step, and have the interface that
:func:`deltalib.simulation.simulate` expects (``dt``, ``horizon``, ``step(y, r)``,
``reset()``, ``u_min``, ``u_max``, ``du_max``).

``kind="linear"`` (the baseline)
    The robot linearised at rest at one pose ``theta0``
    (:func:`deltalib.linear.linearize`, the paper's equation (15)); the MPC works in
    deviations about ``(theta0, tau0 = Gamma(theta0))`` (LinearMPC's ``u_nominal``,
    ``y_nominal``). Good near ``theta0``; away from it the gravity torque, the gravity
    stiffness and the inertia differ from the model's.
``kind="gravity"`` (gravity compensation)
    ``tau = Gamma(y) + v``: the measured pose's gravity torque is added outside the
    MPC, which then sees ``M(theta) theta_ddot + P theta_dot = v``, close to the
    double integrator ``M0 theta_ddot = v`` it predicts with (``M0 = M(theta0)``).
``kind="feedforward"`` (inverse-dynamics feedforward along a known trajectory)
    ``tau = tau_ff + Gamma(y) - Gamma(theta_r) + v`` with
    ``tau_ff = inverse_dynamics(theta_r, theta_dot_r, theta_ddot_r)`` (the paper's
    equation (14) run backwards) and an MPC that regulates the tracking error
    ``e = theta - theta_r`` to zero with the double integrator ``M0 e_ddot = v``.
    The feedforward supplies the torque the motion needs; the MPC only corrects.
``kind="ltv"`` (re-linearisation, a linear time-varying MPC)
    Every ``relinearize_every`` steps the robot is linearised again at rest at the
    current estimated pose (or the reference), and the prediction matrices, the QP
    Hessian and the Kalman filter's model are rebuilt. This one is composed here from
    the MPC's parts (see :class:`RobotMPC`, Notes), because LinearMPC fixes its model
    at construction.

Every kind adds the input-disturbance model of LinearMPC (one integrator per joint
torque) so that a constant unmodelled torque, such as the weight of an unknown
payload, is estimated and rejected offset-free.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import control as ct
import daqp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .dynamics import gravity_torque, inverse_dynamics, jacobian_derivative
from .kinematics import ik, jacobian, sample_workspace
from .linear import linearize
from .mpc import (
    KalmanFilter,
    LinearMPC,
    MPCSolverError,
    augmented_model,
    covariance_predict,
    covariance_update,
    prediction_matrices,
)
from .robot import DeltaRobot
from .simulation import StepLog
from .trajectory import CartesianPath, joint_reference
from .validation import as_finite_array, plainly_finite, positive_float, positive_int

__all__ = [
    "KINDS",
    "MPC_DEFAULTS",
    "JointTrajectory",
    "RobotMPC",
    "design_pose",
    "gravity_budget",
    "mpc_defaults",
    "joint_trajectory",
    "robot_controller",
    "zoh",
]

#: The controller kinds of :class:`RobotMPC`.
KINDS: tuple[str, ...] = ("linear", "gravity", "feedforward", "ltv")

#: Default LinearMPC settings for a robot with a torque limit of 10 N m (outputs in rad,
#: inputs in N m). The output weight 180/pi per rad is 1 per degree, the Toolbox default
#: in the paper's units. The rate weight (0.3 per N m) and the noise variances in
#: (N m)^2 are given for 10 N m and scaled with the robot's torque limit (the rate
#: weight by ``10 / torque_limit``, the variances by ``(torque_limit / 10)^2``), so that
#: the same tuning works for a robot ten times stronger: see :func:`mpc_defaults`. The
#: Kalman filter assumes a joint encoder with a noise of 1e-3 rad (variance 1e-6
#: rad^2), unit-variance noise on the torques and 10 (N m)^2 per sample on each
#: disturbance integrator, which makes the disturbance estimate settle within about
#: 0.2 s.
MPC_DEFAULTS: dict[str, Any] = {
    "control_horizon": 3,
    "output_weight": 180.0 / math.pi,
    "rate_weight": 0.3,
    "input_weight": 0.0,
    "disturbance_model": "input",
    "measurement_variance": 1e-6,
    "input_noise_variance": 1.0,
    "disturbance_variance": 10.0,
    "backend": "qp",
}
_REFERENCE_TORQUE = 10.0  # N m: the torque limit MPC_DEFAULTS are written for


def mpc_defaults(torque_limit: float) -> dict[str, Any]:
    """:data:`MPC_DEFAULTS` scaled to a robot's torque limit.

    Parameters
    ----------
    torque_limit : float
        The limit on each joint torque in N m.

    Returns
    -------
    dict
        LinearMPC keyword arguments: ``rate_weight`` times ``10 / torque_limit``,
        ``input_noise_variance`` and ``disturbance_variance`` times
        ``(torque_limit / 10)^2``, the rest as in :data:`MPC_DEFAULTS`.
    """
    scale = float(torque_limit) / _REFERENCE_TORQUE
    options = dict(MPC_DEFAULTS)
    options["rate_weight"] = MPC_DEFAULTS["rate_weight"] / scale
    options["input_noise_variance"] = MPC_DEFAULTS["input_noise_variance"] * scale**2
    options["disturbance_variance"] = MPC_DEFAULTS["disturbance_variance"] * scale**2
    return options


_LTV_OPTIONS = ("control_horizon", "output_weight", "rate_weight", "measurement_variance",
                "input_noise_variance", "disturbance_variance")


# ------------------------------------------------------------------ helpers
def _check_robot(robot: Any, where: str = "RobotMPC") -> DeltaRobot:
    """A DeltaRobot, or the preset a name stands for (e.g. ``"book_default"``)."""
    if isinstance(robot, DeltaRobot):
        return robot
    if isinstance(robot, str):
        try:
            return DeltaRobot.preset(robot)
        except ValueError as exc:
            raise ValueError(
                f"{where}: robot must be a DeltaRobot or a preset name "
                f"({', '.join(DeltaRobot.PRESETS)}), got {robot!r}"
            ) from exc
    raise TypeError(
        f"{where}: robot must be a DeltaRobot (e.g. DeltaRobot.preset('book_default')) or a"
        f" preset name, got {type(robot).__name__}"
    )


def _joint_vector(value: Any, name: str, where: str) -> NDArray[np.float64]:
    return as_finite_array(value, (3,), name, where, "3 joint angles in rad")


def design_pose(robot: DeltaRobot) -> NDArray[np.float64]:
    """The default design pose: the platform on the axis, at mid-depth of the workspace.

    The depth is the median ``z`` of 500 poses of
    :func:`deltalib.kinematics.sample_workspace` (seed 0), the same "workspace centre"
    as the linearisation chapter.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.

    Returns
    -------
    ndarray, shape (3,)
        Joint angles in rad (equal by symmetry).
    """
    robot = _check_robot(robot, "design_pose")
    p, _ = sample_workspace(robot, 500, seed=0)
    return np.asarray(ik(robot, np.array([0.0, 0.0, float(np.median(p[:, 2]))])), dtype=float)


def gravity_budget(robot: DeltaRobot, n: int = 500) -> float:
    """The largest gravity torque over the workspace, ``max |Gamma_i(theta)|``, in N m.

    Estimated on ``n`` poses of :func:`deltalib.kinematics.sample_workspace` (seed 0)
    plus 5 % margin. A gravity-compensated MPC may use ``torque_limit - budget`` for
    itself without the total torque ever exceeding the limit.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    n : int, default 500
        Number of sampled poses.

    Returns
    -------
    float
        The budget in N m.
    """
    robot = _check_robot(robot, "gravity_budget")
    _, th = sample_workspace(robot, positive_int(n, "n", "gravity_budget"), seed=0)
    return 1.05 * float(np.abs(gravity_torque(robot, th)).max())


class JointTrajectory:
    """A joint reference with its rates and accelerations: ``traj(t) -> (theta, thd, thdd)``.

    Build it with :func:`joint_trajectory`. Before ``t = 0`` it waits at its start;
    after its ``duration`` (if known) at its end.

    Attributes
    ----------
    duration : float or None
        Length in s (None for a function of time without a known end).
    source : str
        How the derivatives are obtained (``"exact"``, ``"central differences"``,
        ``"sampled"``).
    """

    def __init__(self, func: Callable[[float], tuple[NDArray, NDArray, NDArray]],
                 duration: float | None, source: str):
        self._func = func
        self.duration = duration
        self.source = source

    def __call__(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                          NDArray[np.float64]]:
        """Joint angles (rad), rates (rad/s) and accelerations (rad/s^2) at time ``t`` (s)."""
        th, thd, thdd = self._func(float(t))
        return (np.asarray(th, dtype=float).reshape(3), np.asarray(thd, dtype=float).reshape(3),
                np.asarray(thdd, dtype=float).reshape(3))

    def samples(self, dt: float, duration: float | None = None) -> tuple[NDArray, NDArray,
                                                                          NDArray, NDArray]:
        """The trajectory sampled every ``dt`` s: ``t, theta, theta_dot, theta_ddot``.

        Parameters
        ----------
        dt : float
            Sample time in s.
        duration : float, optional
            Length in s (default: :attr:`duration`; required if that is None).

        Returns
        -------
        t : ndarray, shape (n,)
        theta, theta_dot, theta_ddot : ndarray, shape (n, 3)
        """
        T = self.duration if duration is None else float(duration)
        if T is None:
            raise ValueError("this trajectory has no known duration: pass duration=... (s)")
        dt = positive_float(dt, "dt", "JointTrajectory.samples", unit="s")
        t = np.arange(int(round(T / dt)) + 1) * dt
        rows = [self(tk) for tk in t]
        return (t, np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                np.array([r[2] for r in rows]))


def joint_trajectory(robot: DeltaRobot, reference: Any, dt: float | None = None,
                     ) -> JointTrajectory:
    """A joint reference with derivatives, for inverse-dynamics feedforward.

    Parameters
    ----------
    robot : DeltaRobot or str
        The robot (used for a Cartesian path), or a preset name.
    reference : CartesianPath, callable, JointTrajectory or array_like
        * a :class:`~deltalib.trajectory.CartesianPath`: ``theta = ik(p)``, exact
          rates ``J^-1 v`` and accelerations ``J^-1 (a - Jdot theta_dot)``
          (:func:`~deltalib.dynamics.jacobian_derivative`);
        * a function ``t -> (theta, theta_dot, theta_ddot)``: used as it is;
        * a function ``t -> theta`` (shape (3,), e.g.
          :func:`~deltalib.trajectory.joint_reference_function`): rates and
          accelerations by central differences with a step of 1 ms (it should wait
          at its start before ``t = 0``, as
          :func:`~deltalib.trajectory.joint_reference_function` does);
        * an array of shape (n, 3): samples ``theta(k dt)`` (a preview of the whole
          run), linearly interpolated; derivatives by second-order differences
          (:func:`numpy.gradient`), zero after the last sample. Needs ``dt``.
    dt : float, optional
        Sample time of an array reference, in s.

    Returns
    -------
    JointTrajectory

    Raises
    ------
    ValueError
        For an unknown kind of reference, a wrong shape, NaN, or an array without ``dt``.
    """
    robot = _check_robot(robot, "joint_trajectory")
    if isinstance(reference, JointTrajectory):
        return reference
    if isinstance(reference, CartesianPath):
        path = reference

        def exact(t: float):
            th, thd = (q[0] for q in joint_reference(robot, path, [t], derivatives=True))
            _, _, a = path.evaluate(t)
            thdd = np.linalg.solve(jacobian(robot, th),
                                   a - jacobian_derivative(robot, th, thd) @ thd)
            return th, thd, thdd

        return JointTrajectory(exact, path.duration, "exact")
    if callable(reference):
        out = reference(0.0)
        if isinstance(out, tuple) and len(out) == 3:
            for name, val in zip(("theta", "theta_dot", "theta_ddot"), out, strict=True):
                _joint_vector(val, f"reference(0.0) {name}", "joint_trajectory")
            return JointTrajectory(reference, None, "given")
        _joint_vector(out, "reference(0.0)", "joint_trajectory")
        h = 1e-3

        def differences(t: float):
            a, b, c = (np.asarray(reference(s), dtype=float) for s in (t - h, t, t + h))
            return b, (c - a) / (2 * h), (c - 2 * b + a) / h**2

        return JointTrajectory(differences, None, "central differences")
    try:
        arr = np.asarray(reference, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            "reference must be a CartesianPath, a function of time or an array (n, 3) of "
            f"joint angles in rad, got {type(reference).__name__}"
        ) from exc
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 3:
        raise ValueError(f"an array reference must have shape (n, 3) with n >= 3 (joint angles "
                         f"in rad sampled every dt), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("an array reference must be finite (no NaN or inf)")
    if dt is None:
        raise ValueError("joint_trajectory: an array reference needs its sample time: dt=... (s)")
    dt = positive_float(dt, "dt", "joint_trajectory", unit="s")
    ts = np.arange(arr.shape[0]) * dt
    vel = np.gradient(arr, float(dt), axis=0, edge_order=2)
    acc = np.gradient(vel, float(dt), axis=0, edge_order=2)

    def sampled(t: float):
        th = np.array([np.interp(t, ts, arr[:, j]) for j in range(3)])
        if t > ts[-1]:
            return th, np.zeros(3), np.zeros(3)
        return (th, np.array([np.interp(t, ts, vel[:, j]) for j in range(3)]),
                np.array([np.interp(t, ts, acc[:, j]) for j in range(3)]))

    return JointTrajectory(sampled, float(ts[-1]), "sampled")


def zoh(A: ArrayLike, B: ArrayLike, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Zero-order-hold discretisation ``Ad = e^{A dt}``, ``Bd = int_0^dt e^{A s} ds B``.

    The exponential of the block matrix ``[[A, B], [0, 0]] dt`` by a Taylor series with
    scaling and squaring (terms up to order 12 after scaling the norm below 0.5, error
    below 1e-15 relative). Written by hand because the LTV controller discretises a
    6-state model at every step, where :func:`scipy.linalg.expm`'s Pade setup costs
    more than the series (the tests compare the two).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    dt : float
        Sample time in s.

    Returns
    -------
    Ad : ndarray, shape (n, n)
    Bd : ndarray, shape (n, m)
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * dt, B * dt
    norm = float(np.abs(M).sum(axis=1).max())
    s = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0.5 else 0
    M /= 2.0**s
    E = np.eye(n + m)
    term = np.eye(n + m)
    for k in range(1, 13):
        term = term @ M / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E[:n, :n], E[:n, n:]


def _seed_estimator(mpc: LinearMPC, plant_state: NDArray, u_prev: NDArray) -> None:
    """Start LinearMPC's estimator at a known plant state and last input (deviations).

    LinearMPC.reset() starts the estimate at the nominal point; a robot that starts at
    rest elsewhere would make the filter "see" a jump and estimate a spurious velocity.
    """
    mpc.reset(x_pred=plant_state, u_prev=np.asarray(u_prev, dtype=float) + mpc.u_nominal)


# ------------------------------------------------------------------ the LTV MPC core
class _LTVCore:
    """A linear time-varying MPC re-linearised at rest along the way.

    The same cost, limits and input-disturbance model as LinearMPC, but the model
    ``(A_k, B_k)`` changes: at every re-linearisation the robot is linearised at rest at
    ``theta_l`` (:func:`deltalib.linear.linearize`), discretised with zero-order hold
    (:func:`zoh`), augmented with one disturbance
    integrator per torque, and the condensed prediction
    (:func:`deltalib.mpc.prediction_matrices`), Hessian and constraint matrix are
    rebuilt; the QP is then solved by DAQP from scratch (a new Hessian cannot reuse the
    old factorisation). The augmented model is :func:`deltalib.mpc.augmented_model`'s.
    The estimator is a time-varying Kalman filter on the same model (the covariance is
    propagated every step, because the model changes, with
    :func:`deltalib.mpc.covariance_update` and :func:`deltalib.mpc.covariance_predict`),
    started from the covariance of
    the steady-state :class:`deltalib.mpc.KalmanFilter` at the design pose (the same
    filter, with the same noise model, that LinearMPC uses).
    """

    def __init__(self, robot: DeltaRobot, dt: float, horizon: int, theta0: NDArray,
                 u_min: NDArray, u_max: NDArray, du_max: NDArray, relinearize_every: int,
                 linearize_at: str, options: dict[str, Any]):
        self.robot, self.dt, self.p = robot, dt, horizon
        self.m = positive_int(options["control_horizon"], "control_horizon", 'RobotMPC(kind="ltv")')
        if self.m > horizon:
            raise ValueError(f"control_horizon must be between 1 and horizon ({horizon}), got "
                             f"{self.m}")
        self.wy = float(options["output_weight"])
        self.wdu = float(options["rate_weight"])
        if not (self.wy > 0 and self.wdu > 0):
            raise ValueError("the ltv controller needs positive output_weight and rate_weight")
        self.u_min, self.u_max, self.du_max = u_min, u_max, du_max
        self.every, self.at = relinearize_every, linearize_at
        self.theta0 = theta0
        self.Rn = float(options["measurement_variance"]) * np.eye(3)
        self.qn = (float(options["input_noise_variance"]), float(options["disturbance_variance"]))
        self._build(theta0)
        # the steady-state filter at the design pose: its covariance starts the
        # time-varying filter after every reset
        self.design_filter = KalmanFilter(self.A, self.C, self._noise_covariance(), self.Rn,
                                          B=self.B, noise_input=self._noise_input())
        self.P0 = self.design_filter.covariance
        self.linearizations = 0
        self.reset()

    def _noise_input(self) -> NDArray:
        """``B_w``: noise added to the torques enters like them, then the integrators'."""
        G = np.zeros((9, 6))
        G[:6, :3] = self.A[:6, 6:]
        G[6:, 3:] = np.eye(3)
        return G

    def _noise_covariance(self) -> NDArray:
        return np.diag([self.qn[0]] * 3 + [self.qn[1]] * 3)

    def _process_noise(self) -> NDArray:
        """``B_w Sigma_w B_w^T`` of the current model (the filter's process noise in the state)."""
        G = self._noise_input()
        Q = G @ self._noise_covariance() @ G.T
        return 0.5 * (Q + Q.T)

    def _build(self, theta_l: NDArray) -> None:
        lin = linearize(self.robot, theta_l)
        Ad, Bd = zoh(np.asarray(lin.A), np.asarray(lin.B), self.dt)
        # one integrator per torque, entering like it (equation (17), input disturbance)
        model = augmented_model(Ad, Bd, np.asarray(lin.C), disturbance_model="input")
        self.A, self.B, self.C = model.A, model.B, model.C
        self.theta_l = np.array(theta_l, dtype=float)
        self.tau_l = gravity_torque(self.robot, theta_l)
        pm = prediction_matrices(self.A, self.B, self.C, self.p, self.m)
        self.pm = pm
        Th = pm.Theta
        self.H = 2 * (self.wy**2 * Th.T @ Th + self.wdu**2 * np.eye(3 * self.m))
        self.Acon = pm.T[: 3 * self.m]

    def reset(self) -> None:
        self.x = np.zeros(9)  # absolute estimate [theta, theta_dot, d]; set at first step
        self.x[:3] = self.theta0
        self.P = self.P0.copy()
        self.u_prev = gravity_torque(self.robot, self.theta0)
        self.k = 0
        self.started = False

    def step(self, y: NDArray, R: NDArray) -> NDArray:
        if not self.started:  # start at rest at the first measurement, holding it
            self.x[:3], self.x[3:] = y, 0.0
            self.u_prev = np.clip(gravity_torque(self.robot, y), self.u_min, self.u_max)
            self.started = True
        # measurement update
        self.P, gain = covariance_update(self.P, self.C, self.Rn)
        self.x = self.x + gain @ (y - self.x[:3])
        # re-linearise
        if self.k % self.every == 0:
            theta_l = self.x[:3].copy() if self.at == "measurement" else R[0].copy()
            self._build(theta_l)
            self.linearizations += 1
        xd = self.x.copy()
        xd[:3] -= self.theta_l
        ud = self.u_prev - self.tau_l
        pm = self.pm
        free = pm.Sx @ xd + pm.Su @ ud
        f = 2 * self.wy**2 * pm.Theta.T @ (free - (R - self.theta_l).ravel())
        u_now = np.tile(ud, self.m)
        lo = np.concatenate([np.tile(-self.du_max, self.m),
                             np.tile(self.u_min - self.tau_l, self.m) - u_now])
        hi = np.concatenate([np.tile(self.du_max, self.m),
                             np.tile(self.u_max - self.tau_l, self.m) - u_now])
        z, _, flag, _ = daqp.solve(self.H, f, self.Acon, hi, lo)
        if flag < 1:
            raise MPCSolverError(f"robot_mpc (ltv): DAQP returned exit flag {flag}",
                                 solver="DAQP", status=f"exit flag {flag}")
        u = self.u_prev + np.asarray(z, dtype=float)[:3]
        # time update with the current model
        xd_next = self.A @ xd + self.B @ (u - self.tau_l)
        self.x = xd_next
        self.x[:3] += self.theta_l
        self.P = covariance_predict(self.P, self.A, self._process_noise())
        self.u_prev = u
        self.k += 1
        return u

    @property
    def disturbance_estimate(self) -> NDArray:
        return self.x[6:].copy()


# ------------------------------------------------------------------ the controller
class RobotMPC:
    """An MPC for the nonlinear robot, in one of four kinds (see the module docstring).

    Parameters
    ----------
    robot : DeltaRobot
        The robot the controller is designed for (the nominal model; a plant with an
        unknown payload is ``nonlinear_plant(robot.with_payload(m))``).
    kind : {"linear", "gravity", "feedforward", "ltv"}, default "gravity"
        How the nonlinearity is handled (module docstring).
    dt : float, default 0.01
        Sample time in s.
    horizon : int, default 20
        Prediction horizon (samples).
    theta0 : array_like, shape (3,), optional
        Design pose in rad: the linearisation point of ``"linear"``, the pose of the
        inertia ``M0`` of ``"gravity"`` and ``"feedforward"``, the first model of
        ``"ltv"``. Default :func:`design_pose`.
    trajectory : CartesianPath, callable or array_like, optional
        The reference trajectory, required for ``"feedforward"`` (see
        :func:`joint_trajectory`). The controller follows it on its own clock
        ``t = k dt`` since the last :meth:`reset`; the ``r`` given to :meth:`step` is
        checked but not used (it must be the same trajectory, e.g. from
        :func:`~deltalib.trajectory.joint_reference_function`).
    torque_limit : float, optional
        Limit on each joint torque in N m (default ``robot.torque_limit``).
    du_max : float, optional
        Limit on the torque change per sample in N m (default none).
    relinearize_every : int, default 1
        ``"ltv"`` only: re-linearise every this many steps.
    linearize_at : {"measurement", "reference"}, default "measurement"
        ``"ltv"`` only: linearise at the estimated pose or at the next reference.
    **mpc_options
        Passed to :class:`~deltalib.mpc.LinearMPC` over :func:`mpc_defaults` (e.g.
        ``control_horizon=5``, ``rate_weight=0.01``, ``disturbance_model="output"``).
        ``"ltv"`` understands ``control_horizon``, ``output_weight``, ``rate_weight``
        and the three noise variances (scalars).

    Attributes
    ----------
    kind, robot, dt, horizon, control_horizon, theta0 : as given
    nu, ny : int
        3 and 3.
    u_min, u_max, du_max : ndarray, shape (3,)
        Limits on the total torque (N m) that every :meth:`step` respects.
    mpc : LinearMPC or None
        The inner MPC (None for ``"ltv"``). For ``"gravity"`` and ``"feedforward"`` its
        input is the MPC's share ``v`` of the torque, limited to
        ``|v| <= torque_limit - budget`` (:attr:`mpc_limit`), so that the total never
        needs clipping inside the workspace.
    mpc_limit : float
        Limit on the MPC's share of the torque in N m.
    trajectory : JointTrajectory or None
        The feedforward's trajectory.
    last_feedforward : ndarray, shape (3,)
        The part of the last torque computed outside the MPC (N m): ``0`` for
        ``"linear"`` and ``"ltv"``, ``Gamma(y)`` for ``"gravity"``,
        ``tau_ff + Gamma(y) - Gamma(theta_r)`` for ``"feedforward"``.
    step_times : list of float
        Wall-clock time of each :meth:`step` since the last reset, in s (for the book's
        cost comparison; never asserted in tests).
    disturbance_history : list of ndarray
        :attr:`disturbance_estimate` after each :meth:`step` since the last reset (N m),
        for plotting how the estimator absorbs an unknown load.
    saturated_steps : int
        Steps at which the total torque had to be clipped to the limits.

    Raises
    ------
    ValueError
        On an unknown kind, a robot that is not a DeltaRobot, a missing or bad trajectory,
        bad horizons or limits, or a trajectory whose feedforward exceeds the torque limit.

    Notes
    -----
    *Estimator start.* LinearMPC's estimate starts at its nominal point; a robot at rest
    elsewhere would look like a jump. On the first step after :meth:`reset` the
    estimator is started at rest at the measured pose, with the last input set to the
    torque that holds it (see ``_seed_estimator``, which writes LinearMPC's state
    because it offers no public setter).

    *Composed from the MPC's parts.* ``"ltv"`` (class ``_LTVCore``) rebuilds, at every
    re-linearisation, the augmented model (:func:`deltalib.mpc.augmented_model`), the
    condensed prediction (:func:`deltalib.mpc.prediction_matrices`) and a small QP
    solved by DAQP; its estimator starts from the covariance of the steady-state
    :class:`deltalib.mpc.KalmanFilter` at the design pose and then propagates the
    covariance with the changing model (a time-varying filter:
    :func:`deltalib.mpc.covariance_update` and :func:`deltalib.mpc.covariance_predict`).
    Rebuilding a whole LinearMPC every step would also redo its steady-state Kalman
    design (a Riccati equation, about 25 ms) and lose the estimator state. What it
    costs per step is the re-linearisation (mass matrix and gravity stiffness), a
    9 x 9 matrix exponential, the condensed matrices, and a QP solved without reusing
    the Hessian's factorisation.

    *Records.* Each step's wall-clock time and disturbance estimate go to a
    :class:`~deltalib.simulation.StepLog` (:attr:`log`), the same recorder that
    :class:`~deltalib.simulation.Recorder` keeps around any controller.
    """

    def __init__(
        self,
        robot: DeltaRobot,
        kind: str = "gravity",
        dt: float = 0.01,
        horizon: int = 20,
        *,
        theta0: ArrayLike | None = None,
        trajectory: Any = None,
        torque_limit: float | None = None,
        du_max: float | None = None,
        relinearize_every: int = 1,
        linearize_at: str = "measurement",
        **mpc_options: Any,
    ):
        self.robot = _check_robot(robot)
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(repr(k) for k in KINDS)}, got "
                             f"{kind!r}")
        self.kind = kind
        self.dt = positive_float(dt, "dt", "RobotMPC", unit="s")
        self.horizon = positive_int(horizon, "horizon", "RobotMPC")
        self.theta0 = (design_pose(self.robot) if theta0 is None
                       else _joint_vector(theta0, "theta0", "RobotMPC"))
        self._set_limits(torque_limit, du_max)
        self.relinearize_every = positive_int(relinearize_every, "relinearize_every", "RobotMPC")
        if linearize_at not in ("measurement", "reference"):
            raise ValueError(f'RobotMPC: linearize_at must be "measurement" or "reference", got '
                             f"{linearize_at!r}")
        self.linearize_at = linearize_at
        self.options = self._mpc_options(mpc_options)
        self.control_horizon = positive_int(self.options["control_horizon"], "control_horizon",
                                            "RobotMPC")
        self.trajectory: JointTrajectory | None = None
        if trajectory is not None:
            self.trajectory = joint_trajectory(self.robot, trajectory, dt=self.dt)
        elif kind == "feedforward":
            raise ValueError('kind="feedforward" needs the reference trajectory: '
                             "trajectory=path (a CartesianPath), a function of time or an "
                             "array (n, 3) of joint angles in rad sampled every dt")
        self.mpc: LinearMPC | None = None
        self._ltv: _LTVCore | None = None
        self._build_inner(mpc_options)
        self.nu = self.ny = 3
        self._log = StepLog()
        self.reset()

    def _set_limits(self, torque_limit: Any, du_max: Any) -> None:
        """``torque_limit``, ``u_min``, ``u_max`` and ``du_max`` from the arguments."""
        tl = self.robot.torque_limit if torque_limit is None else torque_limit
        self.torque_limit = positive_float(tl, "torque_limit", "RobotMPC", unit="N m")
        self.u_min, self.u_max = np.full(3, -self.torque_limit), np.full(3, self.torque_limit)
        rate = np.inf if du_max is None else positive_float(du_max, "du_max", "RobotMPC",
                                                            unit="N m per sample")
        self.du_max = np.full(3, rate)

    def _mpc_options(self, mpc_options: dict[str, Any]) -> dict[str, Any]:
        """:func:`mpc_defaults` updated with the user's LinearMPC options (checked)."""
        options = mpc_defaults(self.torque_limit)
        options.update(mpc_options)
        for bad in ("u_min", "u_max", "u_nominal", "y_nominal", "dt", "horizon", "model"):
            if bad in options:
                raise ValueError(f"{bad} is set by RobotMPC; do not pass it (use torque_limit, "
                                 "theta0, dt and horizon)")
        return options

    def _build_inner(self, mpc_options: dict[str, Any]) -> None:
        """The inner LinearMPC (or the LTV core) of the kind, and :attr:`mpc_limit`."""
        robot, kind, dt, options = self.robot, self.kind, self.dt, self.options
        lin = linearize(robot, self.theta0)
        if kind == "linear":
            self.mpc_limit = self.torque_limit
            tau0 = gravity_torque(robot, self.theta0)
            self.mpc = LinearMPC(lin, dt, self.horizon, u_min=self.u_min, u_max=self.u_max,
                                 du_max=self.du_max, u_nominal=tau0, y_nominal=self.theta0,
                                 **options)
        elif kind in ("gravity", "feedforward"):
            budget = gravity_budget(robot)
            if kind == "feedforward":
                budget = self._feedforward_budget(budget)
            self.mpc_limit = self.torque_limit - budget
            if self.mpc_limit < 0.05 * self.torque_limit:
                raise ValueError(
                    f"the {'feedforward' if kind == 'feedforward' else 'gravity torque'} needs "
                    f"up to {budget:.3g} N m of the {self.torque_limit:.3g} N m limit, leaving "
                    "the MPC almost nothing; slow the trajectory down or raise torque_limit"
                )
            double_integrator = ct.ss(
                np.block([[np.zeros((3, 3)), np.eye(3)], [np.zeros((3, 6))]]), lin.B, lin.C,
                lin.D, states=lin.state_labels, inputs=lin.input_labels,
                outputs=lin.output_labels, name="gravity_compensated")
            self.mpc = LinearMPC(double_integrator, dt, self.horizon, u_min=-self.mpc_limit,
                                 u_max=self.mpc_limit, du_max=self.du_max, **options)
        else:
            self.mpc_limit = self.torque_limit
            unknown = set(mpc_options) - set(_LTV_OPTIONS)
            if unknown:
                raise ValueError(f'kind="ltv" does not take {sorted(unknown)}; it understands '
                                 f"{', '.join(_LTV_OPTIONS)}")
            for name in _LTV_OPTIONS:
                if np.ndim(options[name]) != 0:
                    raise ValueError(f'kind="ltv" needs a scalar {name}, got {options[name]!r}')
            self._ltv = _LTVCore(robot, dt, self.horizon, self.theta0, self.u_min, self.u_max,
                                 self.du_max, self.relinearize_every, self.linearize_at,
                                 options)

    def _feedforward_budget(self, gravity: float) -> float:
        """Largest feedforward torque along the trajectory (sampled every dt), plus 5 %."""
        traj = self.trajectory
        if traj is None or traj.duration is None:
            return gravity
        t, th, thd, thdd = traj.samples(self.dt)
        tau = inverse_dynamics(self.robot, th, thd, thdd)
        return max(gravity, 1.05 * float(np.abs(tau).max()))

    # ------------------------------------------------------------------ loop
    def reset(self) -> None:
        """Forget the past: clock to 0, estimator restarted at the next measurement."""
        if self.mpc is not None:
            self.mpc.reset()
        if self._ltv is not None:
            self._ltv.reset()
        self._k = 0
        self._started = False
        self.last_feedforward = np.zeros(3)
        self._log.clear()
        self.saturated_steps = 0

    @property
    def log(self) -> StepLog:
        """The per-step records since the last reset (:class:`~deltalib.simulation.StepLog`)."""
        return self._log

    @property
    def step_times(self) -> list[float]:
        """Wall-clock time of each :meth:`step` since the last reset, in s."""
        return self._log.step_times

    @property
    def disturbance_history(self) -> list[NDArray[np.float64]]:
        """:attr:`disturbance_estimate` after each :meth:`step` since the last reset (N m)."""
        return self._log.disturbances

    @property
    def time(self) -> float:
        """The controller's clock ``k dt`` in s (the time of the next step)."""
        return self._k * self.dt

    @property
    def disturbance_estimate(self) -> NDArray[np.float64]:
        """The estimated unmodelled joint torque ``d`` (N m), one per joint.

        It is added to the controller's torque in the prediction model (``u + d`` drives
        the robot), so an unknown payload of mass ``m`` appears as minus its holding
        torque, ``d = -m g J[2, :]`` at rest (``J`` the velocity Jacobian).
        """
        if self._ltv is not None:
            return self._ltv.disturbance_estimate
        return self.mpc.disturbance_estimate

    @property
    def linearizations(self) -> int:
        """How many models the controller has used since the last reset (1 unless ltv)."""
        return self._ltv.linearizations if self._ltv is not None else 1

    def _preview(self, r: ArrayLike) -> NDArray[np.float64]:
        if plainly_finite(r, (self.horizon, 3)):  # a full preview, checked fast
            return r
        try:
            arr = np.asarray(r, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"RobotMPC.step: r must be joint angles in rad of shape (3,) or "
                             f"(k, 3), got {r!r}") from exc
        if arr.ndim == 1 and arr.shape == (3,):
            arr = np.broadcast_to(arr, (self.horizon, 3))
        elif arr.ndim == 2 and arr.shape[1] == 3 and arr.shape[0] >= 1:
            if arr.shape[0] < self.horizon:
                arr = np.vstack([arr, np.repeat(arr[-1:], self.horizon - arr.shape[0], axis=0)])
            arr = arr[: self.horizon]
        else:
            raise ValueError(f"RobotMPC.step: r must have shape (3,) or (k, 3) (joint angles in "
                             f"rad), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("RobotMPC.step: r must be finite (no NaN or inf)")
        return np.array(arr)

    def step(self, y: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """One control step: measured joint angles in, joint torques out.

        Parameters
        ----------
        y : array_like, shape (3,)
            Measured joint angles in rad.
        r : array_like, shape (3,) or (k, 3)
            Reference angles in rad, or a preview of the next ``k`` samples (as
            :func:`~deltalib.simulation.simulate` gives). Not used by
            ``"feedforward"``, which follows its trajectory.

        Returns
        -------
        ndarray, shape (3,)
            Joint torques in N m, within ``[u_min, u_max]``.

        Raises
        ------
        ValueError
            On a wrong shape or NaN, or a measured pose outside the workspace.
        MPCSolverError
            If the QP solver fails.
        """
        start = time.perf_counter()
        yv = _joint_vector(y, "y", "RobotMPC.step")
        if self.kind != "ltv" and type(r) is np.ndarray and r.shape == (3,):
            R = _joint_vector(r, "r", "RobotMPC.step")  # held: LinearMPC's fastest case
        else:
            R = self._preview(r)
        if self.kind == "ltv":
            u = self._ltv.step(yv, R)
            ff = np.zeros(3)
        elif self.kind == "linear":
            if not self._started:
                tau_hold = np.clip(gravity_torque(self.robot, yv), self.u_min, self.u_max)
                _seed_estimator(self.mpc, np.r_[yv - self.theta0, np.zeros(3)],
                                tau_hold - self.mpc.u_nominal)
            u = self.mpc.step(yv, R)
            ff = np.zeros(3)
        elif self.kind == "gravity":
            if not self._started:
                _seed_estimator(self.mpc, np.r_[yv - self.theta0, np.zeros(3)], np.zeros(3))
            ff = gravity_torque(self.robot, yv)
            u = ff + self.mpc.step(yv - self.theta0, R - self.theta0)
        else:
            t = self._k * self.dt
            th_r, _, _ = self.trajectory(t)
            # the torque is held over [t, t + dt]: evaluate the motion at the midpoint
            th_m, thd_m, thdd_m = self.trajectory(t + 0.5 * self.dt)
            e = yv - th_r
            if not self._started:
                _seed_estimator(self.mpc, np.r_[e, np.zeros(3)], np.zeros(3))
            ff = (inverse_dynamics(self.robot, th_m, thd_m, thdd_m)
                  + gravity_torque(self.robot, yv) - gravity_torque(self.robot, th_r))
            u = ff + self.mpc.step(e, np.zeros(3))
        self._started = True
        clipped = np.minimum(np.maximum(u, self.u_min), self.u_max)  # np.clip: 3x slower
        d1, d2, d3 = (clipped - u).tolist()
        if max(abs(d1), abs(d2), abs(d3)) > 1e-9 * self.torque_limit:
            self.saturated_steps += 1
        self.last_feedforward = ff
        self._k += 1
        self._log.record(self, time.perf_counter() - start)
        return clipped

    def __repr__(self) -> str:
        return (f"RobotMPC(kind={self.kind!r}, dt={self.dt}, horizon={self.horizon}, "
                f"control_horizon={self.control_horizon}, torque_limit={self.torque_limit})")


def robot_controller(robot: DeltaRobot, kind: str = "gravity", dt: float = 0.01,
                     horizon: int = 20, **options: Any) -> RobotMPC:
    """Build an MPC for the nonlinear robot (a shortcut for :class:`RobotMPC`).

    Parameters
    ----------
    robot : DeltaRobot
        The nominal robot.
    kind : {"linear", "gravity", "feedforward", "ltv"}, default "gravity"
        See the module docstring.
    dt : float, default 0.01
        Sample time in s.
    horizon : int, default 20
        Prediction horizon in samples.
    **options
        Keyword arguments of :class:`RobotMPC` (``theta0``, ``trajectory``,
        ``torque_limit``, ``relinearize_every``, ...) and of
        :class:`~deltalib.mpc.LinearMPC`.

    Returns
    -------
    RobotMPC

    Examples
    --------
    >>> import numpy as np
    >>> from deltalib import DeltaRobot, simulate
    >>> from deltalib.dynamics import nonlinear_plant
    >>> from deltalib.robot_mpc import robot_controller
    >>> robot = DeltaRobot()
    >>> ctrl = robot_controller(robot, "gravity", dt=0.01)
    >>> x0 = np.r_[ctrl.theta0, np.zeros(3)]
    >>> res = simulate(nonlinear_plant(robot), ctrl, ctrl.theta0 + np.radians(2.0), 0.3, x0=x0)
    >>> bool(np.abs(res.u).max() <= robot.torque_limit)
    True
    """
    return RobotMPC(robot, kind, dt, horizon, **options)
