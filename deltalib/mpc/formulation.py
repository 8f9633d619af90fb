"""The MPC's formulation: prediction, the augmented model (16)-(17), and the condensed QP.

Chapter 10 derives these pieces in this order:

1. :func:`prediction_matrices`: the condensed prediction ``Y = S_x x + S_u u(k-1) +
   Theta dU`` of a linear model over the horizon, with the inputs held after ``m``
   moves (the textbook form, in the moves ``dU``);
2. :func:`augmented_model`: the plant with the disturbance integrators of equations
   (16)-(17), the model the controller predicts and estimates with;
3. :func:`terminal_cost`: the infinite-horizon cost-to-go beyond the horizon, from the
   discrete Riccati equation;
4. :func:`condense`: the whole QP ``min 0.5 z^T H z + f^T z`` subject to limits, with
   ``f`` and the bounds affine in the current estimate, last input and reference, as a
   :class:`CondensedQP` with named fields. Both backends solve this one QP.

**Pre-stabilised condensing.** In the moves ``dU`` the prediction contains the powers
``A^i`` of the model. For the robot, which is open-loop unstable, they grow like
``|lambda_max|^i``, and the condensed Hessian loses its conditioning with the horizon
(about 1e9 at p = 20 and 1e12 at p = 40 for the paper's model): the solver's answer
drifts from the optimum and, at long horizons, the QP cannot be solved at all. Writing
each move as ``du(k+i) = -K xi(k+i) + chi(k+i)``, with ``K`` the LQR gain of the same
cost (so that ``A - B K`` is stable) and the new variables ``chi``, predicts with the
powers of the *stable* closed-loop matrix instead. The map between ``dU`` and the
stacked ``chi`` is invertible
(triangular with unit diagonal), so the optimum is the same QP's; only its numbers are
better conditioned (Rossiter, Kouvaritakis & Rice, 1998). ``condensing="plain"`` gives
the textbook form (``K = 0``, ``chi = du``).
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "AugmentedModel",
    "CondensedQP",
    "LiftedPrediction",
    "Limits",
    "Plan",
    "PredictionMatrices",
    "QPWeights",
    "TerminalCost",
    "augmented_model",
    "condense",
    "lifted_prediction",
    "lqr_move_gain",
    "prediction_matrices",
    "steady_state_maps",
    "terminal_cost",
]


# ------------------------------------------------------------------ 1. prediction
@dataclass(frozen=True)
class PredictionMatrices:
    """The condensed prediction of :func:`prediction_matrices` (chapter 10).

    Attributes
    ----------
    Sx : ndarray, shape (p ny, nx)
        ``Y`` per unit of the state ``x(k)``.
    Su : ndarray, shape (p ny, nu)
        ``Y`` per unit of the last input ``u(k-1)``.
    Theta : ndarray, shape (p ny, m nu)
        ``Y`` per unit of the moves ``dU``: each column a sampled step response.
    T : ndarray, shape (p nu, m nu)
        The blocking matrix ``Lambda``, the planned inputs per unit of the moves:
        ``U = I_bar u(k-1) + Lambda dU``.
    Iu : ndarray, shape (p nu, nu)
        ``I_bar``, ``U`` per unit of ``u(k-1)`` (stacked identities).
    G : ndarray, shape (p ny, p nu)
        ``Y = Sx x + G U``: the lower block-triangular matrix of the Markov parameters
        ``C A^j B`` (the model's sampled impulse response over the horizon).
    Ap : ndarray, shape (nx, nx)
        The terminal state ``x(k+p|k) = Ap x + Bp U``.
    Bp : ndarray, shape (nx, p nu)
    """

    Sx: NDArray[np.float64]
    Su: NDArray[np.float64]
    Theta: NDArray[np.float64]
    T: NDArray[np.float64]
    Iu: NDArray[np.float64]
    G: NDArray[np.float64]
    Ap: NDArray[np.float64]
    Bp: NDArray[np.float64]


def prediction_matrices(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, horizon: int, control_horizon: int
) -> PredictionMatrices:
    """Condensed prediction matrices of ``x(k+1) = A x(k) + B u(k)``, ``y = C x``.

    With the moves ``dU = [du(k); ...; du(k+m-1)]`` stacked (``u`` held after ``m``
    moves), the predicted outputs ``Y = [y(k+1|k); ...; y(k+p|k)]`` are

    .. math:: Y = S_x\\,x(k) + S_u\\,u(k-1) + \\Theta\\,\\Delta U,

    and the planned inputs ``U = [u(k|k); ...; u(k+p-1|k)] = I_bar u(k-1) + Lambda dU``
    (the fields ``Iu`` and ``T``).

    Parameters
    ----------
    A, B, C : array_like
        Discrete-time model (no direct feedthrough).
    horizon : int
        Prediction horizon ``p``.
    control_horizon : int
        Control horizon ``m <= p``.

    Returns
    -------
    PredictionMatrices
        ``Sx``, ``Su``, ``Theta``, ``T``, ``Iu``, ``G`` and the terminal maps ``Ap``,
        ``Bp`` (see :class:`PredictionMatrices`).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    p, m = int(horizon), int(control_horizon)
    nx, nu = B.shape
    ny = C.shape[0]
    powers = [np.eye(nx)]
    for _ in range(p):
        powers.append(A @ powers[-1])
    Sx = np.vstack([C @ powers[i] for i in range(1, p + 1)])
    # G[i-1, j] = C A^(i-1-j) B for j < i: y(k+i) depends on u(k), ..., u(k+i-1).
    G = np.zeros((p * ny, p * nu))
    for i in range(1, p + 1):
        for j in range(i):
            G[(i - 1) * ny:i * ny, j * nu:(j + 1) * nu] = C @ powers[i - 1 - j] @ B
    # u(k+j) = u(k-1) + du(k) + ... + du(k + min(j, m-1)).
    T = np.zeros((p * nu, m * nu))
    for j in range(p):
        for ell in range(min(j, m - 1) + 1):
            T[j * nu:(j + 1) * nu, ell * nu:(ell + 1) * nu] = np.eye(nu)
    Iu = np.tile(np.eye(nu), (p, 1))
    Bp = np.hstack([powers[p - 1 - j] @ B for j in range(p)])
    return PredictionMatrices(Sx=Sx, Su=G @ Iu, Theta=G @ T, T=T, Iu=Iu, G=G,
                              Ap=powers[p], Bp=Bp)


# ------------------------------------------------------------------ 2. augmented model
@dataclass(frozen=True)
class AugmentedModel:
    """The prediction model of equations (16)-(17): plant and disturbance integrators.

    ``x = [x_plant; x_d]``, ``x(k+1) = A x(k) + B u(k)``, ``y = C x``, with
    ``x_d(k+1) = x_d(k)`` (+ white noise) entering the plant through ``Bd`` (input
    disturbances) or the outputs through ``Dd`` (output disturbances).

    Attributes
    ----------
    A, B, C : ndarray
        The augmented model.
    plant : tuple of ndarray
        The discrete plant ``(Ap, Bp, Cp)``.
    Bd, Dd : ndarray
        How the disturbance states enter the plant states and the outputs.
    disturbance_model : {"output", "input", None}
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    plant: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    Bd: NDArray[np.float64]
    Dd: NDArray[np.float64]
    disturbance_model: str | None

    @property
    def nx(self) -> int:
        """Number of augmented states."""
        return self.A.shape[0]

    @property
    def nx_plant(self) -> int:
        """Number of plant states."""
        return self.plant[0].shape[0]

    @property
    def nd(self) -> int:
        """Number of disturbance states."""
        return self.Bd.shape[1]


def augmented_model(Ap: ArrayLike, Bp: ArrayLike, Cp: ArrayLike,
                    disturbance_model: str | None = "output") -> AugmentedModel:
    """Add the disturbance integrators of equation (17) to a discrete plant.

    Parameters
    ----------
    Ap, Bp, Cp : array_like
        The discrete plant (no feedthrough).
    disturbance_model : {"output", "input", None}, default "output"
        ``"output"``: one integrator per output added to it (``Dd = I``, the Toolbox
        default); ``"input"``: one integrator per input added to it (``Bd = Bp``);
        ``None``: no disturbance states.

    Returns
    -------
    AugmentedModel

    Raises
    ------
    ValueError
        For an unknown ``disturbance_model``.
    """
    Ap, Bp, Cp = (np.asarray(M, dtype=float) for M in (Ap, Bp, Cp))
    nxp, nu = Bp.shape
    ny = Cp.shape[0]
    if disturbance_model == "output":
        Bd, Dd = np.zeros((nxp, ny)), np.eye(ny)
    elif disturbance_model == "input":
        Bd, Dd = Bp.copy(), np.zeros((ny, nu))
    elif disturbance_model is None:
        Bd, Dd = np.zeros((nxp, 0)), np.zeros((ny, 0))
    else:
        raise ValueError(
            'augmented_model: disturbance_model must be "output", "input" or None, got'
            f" {disturbance_model!r}"
        )
    nd = Bd.shape[1]
    A = np.zeros((nxp + nd, nxp + nd))
    A[:nxp, :nxp] = Ap
    A[:nxp, nxp:] = Bd
    A[nxp:, nxp:] = np.eye(nd)  # (17) with A_bar = I: integrators
    B = np.vstack([Bp, np.zeros((nd, nu))])
    C = np.hstack([Cp, Dd])
    return AugmentedModel(A=A, B=B, C=C, plant=(Ap, Bp, Cp), Bd=Bd, Dd=Dd,
                          disturbance_model=disturbance_model)


# ------------------------------------------------------------------ 3. weights, LQR
@dataclass(frozen=True)
class QPWeights:
    """The cost's diagonal weights (multiplying the errors before squaring).

    Attributes
    ----------
    output, rate, input : ndarray
        ``W_y`` (ny,), ``W_du`` (nu,), ``W_u`` (nu,).
    u_target : ndarray, shape (nu,)
        The input target of the ``W_u`` term, as a deviation from the nominal input.
    slack : float or None
        ``rho_epsilon`` of the output-limit slack (None: no soft limit).
    """

    output: NDArray[np.float64]
    rate: NDArray[np.float64]
    input: NDArray[np.float64]
    u_target: NDArray[np.float64]
    slack: float | None = None


def _xi_model(model: AugmentedModel):
    """The plant with the last input as a state: ``xi = [x_plant; u(k-1)]``, input du."""
    Ap, Bp, _ = model.plant
    nxp, nu = Bp.shape
    Axi = np.block([[Ap, Bp], [np.zeros((nu, nxp)), np.eye(nu)]])
    Bxi = np.vstack([Bp, np.eye(nu)])
    return Axi, Bxi


def _xi_weights(model: AugmentedModel, w: QPWeights):
    _, _, Cp = model.plant
    nxp, nu = model.nx_plant, model.B.shape[1]
    Q = np.zeros((nxp + nu, nxp + nu))
    Q[:nxp, :nxp] = Cp.T @ np.diag(w.output**2) @ Cp
    Q[nxp:, nxp:] = np.diag(w.input**2)
    return Q, np.diag(w.rate**2)


def lqr_move_gain(model: AugmentedModel, w: QPWeights) -> tuple[NDArray, NDArray]:
    """The LQR of the MPC's own stage cost, on ``xi = [x_plant; u(k-1)]`` with input du.

    Stage cost ``xi^T Q_xi xi + du^T Q_du du`` with ``Q_xi = diag(C^T W_y^2 C, W_u^2)``
    and ``Q_du = W_du^2``; solved with :func:`control.dare` (``Q_xi`` and ``Q_du`` are
    its ``Q`` and ``R``).

    Parameters
    ----------
    model : AugmentedModel
        The prediction model (only its plant part is used).
    w : QPWeights
        The cost's weights; every rate weight must be > 0.

    Returns
    -------
    K : ndarray, shape (nu, nx_plant + nu)
        The gain of ``du = -K xi``.
    Q_f : ndarray, shape (nx_plant + nu, nx_plant + nu)
        The Riccati solution: ``xi^T Q_f xi`` is the infinite-horizon cost.

    Raises
    ------
    ValueError
        If a rate weight is zero, or the Riccati equation has no stabilising solution.
    """
    if np.any(w.rate <= 0):
        raise ValueError(
            "the infinite-horizon LQR of the MPC cost needs rate_weight > 0 on every input"
            f" (got {w.rate}); raise the zero rate weights"
        )
    Axi, Bxi = _xi_model(model)
    Q, R = _xi_weights(model, w)
    try:
        P, _, K = ct.dare(Axi, Bxi, Q, R)
    except Exception as exc:  # python-control raises several types here
        raise ValueError(
            "the Riccati equation of the MPC cost has no stabilising solution for this"
            " model and these weights (is the plant stabilisable and every unstable mode"
            " seen by a weighted output?): " + str(exc)
        ) from exc
    return np.asarray(K, dtype=float), np.asarray(P, dtype=float)


@dataclass(frozen=True)
class TerminalCost:
    """The terminal weight and the steady-state target it is measured from.

    The cost beyond the horizon is ``|factor (xi(k+p) - xi_s)|^2`` with
    ``factor^T factor = Q_f - Q_xi`` (``Q_f`` the Riccati solution, ``Q_xi`` the stage
    weight of :func:`lqr_move_gain`; the MPC cost already counts the stage at ``p``) and
    ``xi_s = target_r r(k+p) - target_d d``, the steady state that holds the outputs
    at the last reference row given the disturbance estimate ``d``.

    Attributes
    ----------
    factor : ndarray, shape (nxi, nxi)
    P : ndarray, shape (nxi, nxi)
        ``Q_f``, the Riccati solution.
    gain : ndarray, shape (nu, nxi)
        The LQR gain that ``Q_f`` belongs to.
    target_r : ndarray, shape (nxi, ny)
    target_d : ndarray, shape (nxi, nd)
    """

    factor: NDArray[np.float64]
    P: NDArray[np.float64]
    gain: NDArray[np.float64]
    target_r: NDArray[np.float64]
    target_d: NDArray[np.float64]


def _psd_sqrt(P: NDArray) -> NDArray:
    """A factor ``W`` with ``W.T @ W = P`` for a symmetric positive semidefinite ``P``."""
    w, V = np.linalg.eigh(0.5 * (P + P.T))
    w = np.clip(w, 0.0, None)
    return (V * np.sqrt(w)).T


def steady_state_maps(model: AugmentedModel) -> tuple[NDArray, NDArray]:
    """The maps of the steady state ``xi_s = N_r r - N_d d`` (a square plant).

    ``(A - I) x_s + B u_s + B_d d = 0`` and ``C x_s + D_d d = r``.

    Raises
    ------
    ValueError
        If the steady state is not unique (a non-square plant or a zero at z = 1).
    """
    Ap, Bp, Cp = model.plant
    nxp, nu = Bp.shape
    ny = Cp.shape[0]
    Kss = np.block([[Ap - np.eye(nxp), Bp], [Cp, np.zeros((ny, nu))]])
    if Kss.shape[0] != Kss.shape[1] or np.linalg.matrix_rank(Kss) < nxp + nu:
        raise ValueError(
            "a terminal cost needs a unique steady state for each reference (a square"
            " plant with no zero at z = 1); drop terminal_cost for this model"
        )
    Kinv = np.linalg.inv(Kss)
    Nr = Kinv @ np.vstack([np.zeros((nxp, ny)), np.eye(ny)])
    Nd = Kinv @ np.vstack([model.Bd, model.Dd])
    return Nr, Nd


def terminal_cost(model: AugmentedModel, w: QPWeights) -> TerminalCost:
    """The DARE terminal cost of the MPC (see :class:`TerminalCost`).

    Parameters
    ----------
    model : AugmentedModel
    w : QPWeights

    Returns
    -------
    TerminalCost

    Raises
    ------
    ValueError
        As :func:`lqr_move_gain` and :func:`steady_state_maps`.
    """
    K, P = lqr_move_gain(model, w)
    Q, _ = _xi_weights(model, w)
    Nr, Nd = steady_state_maps(model)
    return TerminalCost(factor=_psd_sqrt(P - Q), P=P, gain=K, target_r=Nr, target_d=Nd)


# ------------------------------------------------------------------ 4. condensing
@dataclass(frozen=True)
class LiftedPrediction:
    """Everything predicted over the horizon as affine maps of ``X0`` and ``z``.

    ``X0 = [x(k|k); u(k-1)]`` (augmented estimate and last input, deviations from the
    nominal point) and ``z`` the free variables (the moves ``dU`` when ``K = 0``, the
    corrections ``chi`` of ``du = -K xi + chi`` otherwise). Each pair ``(*_x, *_z)`` gives
    ``quantity = *_x @ X0 + *_z @ z``.

    Attributes
    ----------
    Y_x, Y_z : ndarray
        The outputs ``y(k+1..k+p|k)`` (p ny rows).
    U_x, U_z : ndarray
        The inputs ``u(k..k+p-1|k)`` (p nu rows).
    D_x, D_z : ndarray
        The moves ``du(k..k+m-1|k)`` (m nu rows).
    X_x, X_z : ndarray
        The terminal ``X(k+p|k) = [x(k+p|k); u(k+p-1|k)]``.
    gain : ndarray, shape (nu, nx + nu)
        The pre-stabilising gain on ``X`` (zero for plain condensing).
    """

    Y_x: NDArray[np.float64]
    Y_z: NDArray[np.float64]
    U_x: NDArray[np.float64]
    U_z: NDArray[np.float64]
    D_x: NDArray[np.float64]
    D_z: NDArray[np.float64]
    X_x: NDArray[np.float64]
    X_z: NDArray[np.float64]
    gain: NDArray[np.float64]


def lifted_prediction(model: AugmentedModel, horizon: int, control_horizon: int,
                      gain: NDArray | None = None) -> LiftedPrediction:
    """Condense the prediction, optionally in pre-stabilised coordinates.

    With ``X = [x; u(k-1)]`` the model is ``X+ = Abar X + Bbar du``. The first ``m``
    moves are ``du = -Kbar X + v`` (``Kbar`` is ``gain`` on the plant states and the
    last input, zero on the disturbance states), so that ``X+ = (Abar - Bbar Kbar) X +
    Bbar v``; after them the input is held (``du = 0``).

    Parameters
    ----------
    model : AugmentedModel
    horizon, control_horizon : int
        ``p`` and ``m``.
    gain : ndarray, shape (nu, nx_plant + nu), optional
        The pre-stabilising gain on ``xi = [x_plant; u(k-1)]``; None for plain
        condensing (``v = du``).

    Returns
    -------
    LiftedPrediction
    """
    A, B, C = model.A, model.B, model.C
    nx, nu, ny = A.shape[0], B.shape[1], C.shape[0]
    nxp, p, m = model.nx_plant, int(horizon), int(control_horizon)
    n = nx + nu
    Abar = np.block([[A, B], [np.zeros((nu, nx)), np.eye(nu)]])
    Bbar = np.vstack([B, np.eye(nu)])
    Kbar = np.zeros((nu, n))
    if gain is not None:
        Kbar[:, :nxp] = gain[:, :nxp]
        Kbar[:, nx:] = gain[:, nxp:]
    Phi = Abar - Bbar @ Kbar
    PX, PZ = np.eye(n), np.zeros((n, m * nu))
    Y_x, Y_z = np.zeros((p * ny, n)), np.zeros((p * ny, m * nu))
    U_x, U_z = np.zeros((p * nu, n)), np.zeros((p * nu, m * nu))
    D_x, D_z = np.zeros((m * nu, n)), np.zeros((m * nu, m * nu))
    for i in range(p):
        if i < m:
            rows = slice(i * nu, (i + 1) * nu)
            D_x[rows] = -Kbar @ PX
            D_z[rows] = -Kbar @ PZ
            D_z[rows, rows] += np.eye(nu)
            PX, PZ = Phi @ PX, Phi @ PZ
            PZ[:, rows] += Bbar
        else:
            PX, PZ = Abar @ PX, Abar @ PZ
        Y_x[i * ny:(i + 1) * ny] = C @ PX[:nx]
        Y_z[i * ny:(i + 1) * ny] = C @ PZ[:nx]
        U_x[i * nu:(i + 1) * nu] = PX[nx:]
        U_z[i * nu:(i + 1) * nu] = PZ[nx:]
    return LiftedPrediction(Y_x=Y_x, Y_z=Y_z, U_x=U_x, U_z=U_z, D_x=D_x, D_z=D_z,
                            X_x=PX, X_z=PZ, gain=Kbar)


@dataclass(frozen=True)
class CondensedQP:
    """The MPC's QP ``min 0.5 z^T H z + f^T z`` s.t. ``lower <= A_con z <= upper``.

    ``z = [chi; eps]`` (the free variables of :class:`LiftedPrediction`, then the slack
    when there are soft output limits). The linear term and the bounds are affine in
    ``s = [X0; Y_r; 1]`` (``X0 = [x(k|k); u(k-1)]``, ``Y_r`` the reference rows, all
    deviations from the nominal point): ``f = F @ s`` and ``lower = L @ s``,
    ``upper = U @ s`` on the rows where they are finite, and constant ``-inf``/``inf``
    elsewhere. Rows are ordered: two-sided, then lower-only, then upper-only.

    Attributes
    ----------
    H : ndarray, shape (nz, nz)
    F : ndarray, shape (nz, ns)
    A_con : ndarray, shape (ncon, nz)
    L : ndarray, shape (n_two + n_lower, ns)
        The finite lower bounds (the two-sided and lower-only rows).
    U : ndarray, shape (n_two + n_upper, ns)
        The finite upper bounds (the two-sided and upper-only rows).
    n_two, n_lower, n_upper : int
        Numbers of rows of each kind.
    z_lower, z_upper : ndarray, shape (nz,)
        Simple bounds on ``z`` (the moves' limits in plain condensing, the slack's
        ``eps >= 0``; infinite elsewhere).
    prediction : LiftedPrediction
    weights : QPWeights
    terminal : TerminalCost or None
    soft : bool
        Whether ``z`` ends with the slack.
    condensing : {"plain", "prestabilised"}
    terminal_set : tuple (G, g) or None
        The terminal constraint ``Psi (xi(k+p) - xi_s) <= psi``, given as
        ``(G, g) = (Psi, psi)`` (upper-only rows, last).
    """

    H: NDArray[np.float64]
    F: NDArray[np.float64]
    A_con: NDArray[np.float64]
    L: NDArray[np.float64]
    U: NDArray[np.float64]
    n_two: int
    n_lower: int
    n_upper: int
    z_lower: NDArray[np.float64]
    z_upper: NDArray[np.float64]
    prediction: LiftedPrediction
    weights: QPWeights
    terminal: TerminalCost | None
    soft: bool
    condensing: str
    terminal_set: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    @property
    def nz(self) -> int:
        """Number of QP variables."""
        return self.H.shape[0]

    def linear_term(self, s: NDArray) -> NDArray[np.float64]:
        """``f`` at ``s = [X0; Y_r; 1]``."""
        return self.F @ s

    def bounds(self, s: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The row bounds ``(lower, upper)`` of ``A_con z`` at ``s``."""
        ncon = self.A_con.shape[0]
        lo, hi = np.full(ncon, -np.inf), np.full(ncon, np.inf)
        lo[: self.n_two + self.n_lower] = self.L @ s
        hi[: self.n_two] = (self.U @ s)[: self.n_two]
        hi[self.n_two + self.n_lower:] = (self.U @ s)[self.n_two:]
        return lo, hi

    def plan(self, z: NDArray, X0: NDArray, rvec: NDArray) -> Plan:
        """The moves, inputs, outputs, slack and cost that the solution ``z`` means.

        Parameters
        ----------
        z : ndarray, shape (nz,)
            A solution of the QP.
        X0 : ndarray, shape (nx + nu,)
            ``[x(k|k); u(k-1)]`` (deviations from the nominal point).
        rvec : ndarray, shape (p ny,)
            The reference rows, stacked (deviations).

        Returns
        -------
        Plan
        """
        pr = self.prediction
        nv = pr.Y_z.shape[1]
        v = np.asarray(z[:nv], dtype=float)
        eps = max(float(z[nv]), 0.0) if self.soft else 0.0
        Y = pr.Y_x @ X0 + pr.Y_z @ v
        U = pr.U_x @ X0 + pr.U_z @ v
        dU = pr.D_x @ X0 + pr.D_z @ v
        return Plan(du=dU, u=U, y=Y, slack=eps, cost=_cost(self, Y, U, dU, eps, X0, v, rvec))


@dataclass(frozen=True)
class Plan:
    """What a QP solution means, stacked (deviations from the nominal point).

    Attributes
    ----------
    du, u, y : ndarray
        The moves (m nu), inputs (p nu) and outputs (p ny) over the horizon.
    slack : float
    cost : float
        The whole cost (terminal cost and slack penalty included).
    """

    du: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    slack: float
    cost: float


def _cost(qp: CondensedQP, Y, U, dU, eps, X0, v, rvec) -> float:
    w = qp.weights
    p = U.size // w.rate.size
    m = dU.size // w.rate.size
    J = (np.sum((np.tile(w.output, p) * (Y - rvec)) ** 2)
         + np.sum((np.tile(w.rate, m) * dU) ** 2)
         + np.sum((np.tile(w.input, p) * (U - np.tile(w.u_target, p))) ** 2))
    if qp.soft:
        J += w.slack * (eps**2 + eps)
    if qp.terminal is not None:
        E_x, E_z, E_r = _terminal_maps(qp.prediction, qp.terminal, X0.size - w.rate.size,
                                       w.rate.size)
        xi = E_x @ X0 + E_z @ v - E_r @ rvec[-w.output.size:]
        J += float(np.sum((qp.terminal.factor @ xi) ** 2))
    return float(J)


def _terminal_maps(pr: LiftedPrediction, term: TerminalCost, nx: int, nu: int):
    """``xi(k+p) - xi_s = E_x X0 + E_z z - E_r r(k+p)``."""
    nd = term.target_d.shape[1]
    nxp = nx - nd
    sel = np.zeros((nxp + nu, nx + nu))
    sel[:nxp, :nxp] = np.eye(nxp)
    sel[nxp:, nx:] = np.eye(nu)
    E_x = sel @ pr.X_x
    E_x[:, nxp:nx] += term.target_d  # - xi_s contains + N_d d
    return E_x, sel @ pr.X_z, term.target_r


@dataclass(frozen=True)
class Limits:
    """The limits in deviation coordinates (``-inf``/``inf`` where there is none).

    Attributes
    ----------
    u_min, u_max, du_max : ndarray, shape (nu,)
    y_min, y_max : ndarray, shape (ny,)
    """

    u_min: NDArray[np.float64]
    u_max: NDArray[np.float64]
    du_max: NDArray[np.float64]
    y_min: NDArray[np.float64]
    y_max: NDArray[np.float64]

    @property
    def soft(self) -> bool:
        """Whether there is a soft output limit."""
        return bool(np.any(np.isfinite(self.y_min)) or np.any(np.isfinite(self.y_max)))


@dataclass(frozen=True)
class _Dims:
    """Sizes of the QP: states, inputs, outputs, horizons, and whether there is a slack."""

    nx: int
    nu: int
    ny: int
    p: int
    m: int
    soft: bool

    @property
    def nv(self) -> int:
        return self.m * self.nu

    @property
    def nz(self) -> int:
        return self.nv + (1 if self.soft else 0)

    @property
    def ns(self) -> int:  # s = [X0; rvec; 1]
        return self.nx + self.nu + self.p * self.ny + 1

    def on_s(self, Mx=None, Mr=None, const=None, rows: int = 1) -> NDArray:
        """Rows of a map on ``s = [X0; rvec; 1]`` from its three parts."""
        n = self.nx + self.nu
        out = np.zeros((rows, self.ns))
        if Mx is not None:
            out[:, :n] = Mx
        if Mr is not None:
            out[:, n:n + self.p * self.ny] = Mr
        if const is not None:
            out[:, -1] = const
        return out


def _quadratic_cost(pr: LiftedPrediction, weights: QPWeights, terminal: TerminalCost | None,
                    d: _Dims) -> tuple[NDArray, NDArray]:
    """The Hessian ``H`` and the map ``F`` of the linear term ``f = F s``."""
    p, m, nx, nu, ny, nv, nz, ns, soft = d.p, d.m, d.nx, d.nu, d.ny, d.nv, d.nz, d.ns, d.soft
    on_s = d.on_s
    # cost: 0.5 z^T H z + f^T z, with f = F s (the dU part; the slack's is constant)
    Qy = np.tile(weights.output, p) ** 2
    Qd = np.tile(weights.rate, m) ** 2
    Qu = np.tile(weights.input, p) ** 2
    ut = np.tile(weights.u_target, p)
    Hv = (pr.Y_z.T @ (Qy[:, None] * pr.Y_z) + pr.D_z.T @ (Qd[:, None] * pr.D_z)
          + pr.U_z.T @ (Qu[:, None] * pr.U_z))
    Fx = (pr.Y_z.T @ (Qy[:, None] * pr.Y_x) + pr.D_z.T @ (Qd[:, None] * pr.D_x)
          + pr.U_z.T @ (Qu[:, None] * pr.U_x))
    Fr = -pr.Y_z.T * Qy[None, :]
    f0 = -pr.U_z.T @ (Qu * ut)
    if terminal is not None:
        E_x, E_z, E_r = _terminal_maps(pr, terminal, nx, nu)
        LE = terminal.factor @ E_z
        Hv = Hv + LE.T @ LE
        Fx = Fx + LE.T @ (terminal.factor @ E_x)
        Fr = Fr.copy()
        Fr[:, (p - 1) * ny:] -= LE.T @ (terminal.factor @ E_r)
    H = np.zeros((nz, nz))
    H[:nv, :nv] = 2 * Hv
    F = np.zeros((nz, ns))
    F[:nv] = on_s(2 * Fx, 2 * Fr, 2 * f0, rows=nv)
    if soft:
        H[nv, nv] = 2 * weights.slack
        F[nv, -1] = weights.slack
    H = 0.5 * (H + H.T)

    return H, F


def _constraint_rows(pr: LiftedPrediction, limits: Limits, terminal: TerminalCost | None,
                     terminal_set, d: _Dims, *, plain: bool):
    """The rows ``A_con`` and their bound maps: two-sided, lower-only, upper-only."""
    p, m, nx, nu, ny, nv, nz, ns, soft = d.p, d.m, d.nx, d.nu, d.ny, d.nv, d.nz, d.ns, d.soft
    on_s = d.on_s
    # constraint rows: (row of z, lower map or None, upper map or None)
    two, lower, upper = [], [], []

    def add(Az, base_x, lo_const, hi_const, slack_coef=0.0):
        """Rows ``lo_const - base_x X0 <= Az z (+ slack) <= hi_const - base_x X0``."""
        for r in range(Az.shape[0]):
            row = np.zeros(nz)
            row[:nv] = Az[r]
            lo_f, hi_f = np.isfinite(lo_const[r]), np.isfinite(hi_const[r])
            lo_map = on_s(-base_x[r:r + 1], None, lo_const[r], rows=1)[0] if lo_f else None
            hi_map = on_s(-base_x[r:r + 1], None, hi_const[r], rows=1)[0] if hi_f else None
            if slack_coef:
                row[nv] = slack_coef
            if lo_f and hi_f:
                two.append((row, lo_map, hi_map))
            elif lo_f:
                lower.append((row, lo_map, None))
            elif hi_f:
                upper.append((row, None, hi_map))

    z_lower = np.full(nz, -np.inf)
    z_upper = np.full(nz, np.inf)
    dmax = np.tile(limits.du_max, m)
    if plain:
        z_lower[:nv], z_upper[:nv] = -dmax, dmax  # the moves themselves
    else:
        add(pr.D_z, pr.D_x, -dmax, dmax)
    add(pr.U_z[:nv], pr.U_x[:nv], np.tile(limits.u_min, m), np.tile(limits.u_max, m))
    if soft:
        z_lower[nv] = 0.0
        ylo = np.tile(limits.y_min, p)
        yhi = np.tile(limits.y_max, p)
        inf = np.full(p * ny, np.inf)
        add(pr.Y_z, pr.Y_x, ylo, inf, slack_coef=1.0)  # y + eps >= y_min
        add(pr.Y_z, pr.Y_x, -inf, yhi, slack_coef=-1.0)  # y - eps <= y_max
    if terminal_set is not None:
        if terminal is None:
            raise ValueError("condense: a terminal set needs the terminal cost's target maps")
        Gt, gt = (np.asarray(a, dtype=float) for a in terminal_set)
        E_x, E_z, E_r = _terminal_maps(pr, terminal, nx, nu)
        Mr = np.zeros((Gt.shape[0], p * ny))
        Mr[:, (p - 1) * ny:] = Gt @ E_r
        hi_maps = on_s(-Gt @ E_x, Mr, gt, rows=Gt.shape[0])
        for r in range(Gt.shape[0]):
            row = np.zeros(nz)
            row[:nv] = Gt[r] @ E_z
            upper.append((row, None, hi_maps[r]))
    rows = two + lower + upper
    A_con = np.array([r[0] for r in rows]).reshape(len(rows), nz)
    L = np.array([r[1] for r in two + lower]).reshape(len(two) + len(lower), ns)
    U = np.array([r[2] for r in two + upper]).reshape(len(two) + len(upper), ns)
    return (A_con, L, U, len(two), len(lower), len(upper), z_lower, z_upper)


def condense(model: AugmentedModel, horizon: int, control_horizon: int, weights: QPWeights,
             limits: Limits, *, terminal: TerminalCost | None = None,
             condensing: str = "plain",
             terminal_set: tuple[NDArray, NDArray] | None = None) -> CondensedQP:
    """Build the MPC's QP (see :class:`CondensedQP`).

    Parameters
    ----------
    model : AugmentedModel
    horizon, control_horizon : int
        ``p`` and ``m``.
    weights : QPWeights
    limits : Limits
        In deviation coordinates.
    terminal : TerminalCost, optional
    condensing : {"plain", "prestabilised"}, default "plain"
        The variables of the QP: the moves, or the corrections to the LQR moves (see
        the module's docstring). Same optimum; better conditioning when pre-stabilised.
    terminal_set : tuple (G, g), optional
        A terminal constraint ``Psi (xi(k+p) - xi_s) <= psi``, given as
        ``(G, g) = (Psi, psi)``, on the terminal state's
        deviation from the steady-state target (needs ``terminal``, for ``xi_s``).

    Returns
    -------
    CondensedQP
    """
    p, m = int(horizon), int(control_horizon)
    nx, nu, ny = model.nx, model.B.shape[1], model.C.shape[0]
    gain = None
    if condensing == "prestabilised":
        gain = terminal.gain if terminal is not None else lqr_move_gain(model, weights)[0]
    elif condensing != "plain":
        raise ValueError(f'condense: condensing must be "plain" or "prestabilised", got'
                         f' {condensing!r}')
    pr = lifted_prediction(model, p, m, gain)
    dims = _Dims(nx=nx, nu=nu, ny=ny, p=p, m=m, soft=limits.soft)
    H, F = _quadratic_cost(pr, weights, terminal, dims)
    rows = _constraint_rows(pr, limits, terminal, terminal_set, dims, plain=gain is None)
    A_con, L, U, n_two, n_lower, n_upper, z_lower, z_upper = rows
    soft = dims.soft
    return CondensedQP(H=H, F=F, A_con=A_con, L=L, U=U, n_two=n_two,
                       n_lower=n_lower, n_upper=n_upper, z_lower=z_lower,
                       z_upper=z_upper, prediction=pr, weights=weights, terminal=terminal,
                       soft=soft, condensing=condensing, terminal_set=terminal_set)
