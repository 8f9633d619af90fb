"""The steady-state Kalman filter that :class:`~deltalib.mpc.LinearMPC` uses.

The model is the discrete linear system

.. math::

    x(k+1) = A x(k) + B u(k) + B_w w(k), \\qquad y(k) = C x(k) + v(k),

with white noises ``w ~ N(0, Sigma_w)`` (in the coordinates of ``B_w``) and
``v ~ N(0, Sigma_v)``. The steady-state prior covariance ``Sigma^-`` of the estimate
``x(k|k-1)`` solves the filter Riccati equation (the dual of the LQR's), computed with
:func:`control.dare` on ``(A^T, C^T, B_w Sigma_w B_w^T, Sigma_v)``. From it

* the measurement-update gain ``K_f = Sigma^- C^T (C Sigma^- C^T + Sigma_v)^{-1}``:
  ``x(k|k) = x(k|k-1) + K_f (y(k) - C x(k|k-1))``;
* the predictor gain ``K_pr = A K_f`` (the gain that ``control.dlqe`` returns and
  calls ``L``):
  ``x(k+1|k) = A x(k|k-1) + B u(k) + K_pr (y(k) - C x(k|k-1))``.

The error ``x(k) - x(k|k-1)`` decays with the eigenvalues of ``A - K_pr C``, the
estimator's poles. The design needs ``(A, C)`` detectable: every eigenvalue that the
outputs cannot see (the PBH rank test, :func:`pbh_unobservable_modes`) must lie
inside the unit circle.

When the model changes from step to step (the LTV controller of chapter 13), the
filter has no steady state; :func:`covariance_update` and :func:`covariance_predict`
are the two steps of the covariance recursion it then runs, from which the
steady-state ``Sigma^-`` above is the fixed point.
"""

from __future__ import annotations

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["KalmanFilter", "covariance_predict", "covariance_update",
           "pbh_unobservable_modes"]


def _matrix(value: ArrayLike, name: str, where: str = "KalmanFilter") -> NDArray[np.float64]:
    """Return ``value`` as a finite 2-D float array, or raise ValueError naming it."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:  # not numbers: a wrong type (house policy)
        raise TypeError(
            f"{where}: {name} must be a real matrix (array_like of numbers), got "
            f"{type(value).__name__} {value!r:.60}"
        ) from exc
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ValueError(
            f"{where}: {name} must be a 2-D matrix, got an array of shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: {name} contains inf or nan; give finite numbers")
    return arr


def _covariance(
    value: ArrayLike, name: str, size: int, *, definite: bool
) -> NDArray[np.float64]:
    """Check that ``value`` is a symmetric (semi)definite ``size x size`` matrix."""
    S = _matrix(value, name)
    if S.shape != (size, size):
        raise ValueError(
            f"KalmanFilter: {name} must have shape ({size}, {size}), got {S.shape}"
        )
    scale = max(1.0, float(np.abs(S).max()))
    if not np.allclose(S, S.T, rtol=0.0, atol=1e-10 * scale):
        raise ValueError(
            f"KalmanFilter: {name} must be symmetric (largest |S - S^T| = "
            f"{np.abs(S - S.T).max():.3g}); pass 0.5 * (S + S.T)"
        )
    S = 0.5 * (S + S.T)
    smallest = float(np.linalg.eigvalsh(S).min()) if size else 0.0
    if definite and smallest <= 1e-12 * scale:
        raise ValueError(
            f"KalmanFilter: {name} must be positive definite (smallest eigenvalue "
            f"{smallest:.3g}); every measurement needs some noise, e.g. add 1e-6 * I"
        )
    if not definite and smallest < -1e-10 * scale:
        raise ValueError(
            f"KalmanFilter: {name} must be positive semidefinite (smallest eigenvalue "
            f"{smallest:.3g}); a variance cannot be negative"
        )
    return S


def pbh_unobservable_modes(
    A: ArrayLike, C: ArrayLike, tol: float = 1e-8
) -> NDArray[np.complex128]:
    """The eigenvalues of ``A`` that the outputs ``y = C x`` cannot see (PBH test).

    An eigenvalue ``lam`` of ``A`` is unobservable when the Popov-Belevitch-Hautus
    matrix ``[lam I - A; C]`` loses rank. Numerically, eigenvalues closer than
    ``sqrt(tol) * max(1, |lam|)`` are taken as one (a repeated eigenvalue), and the
    rank deficiency of the PBH matrix at their mean (its singular values below ``tol``
    times the norm of ``[A; C]``) says how many times that eigenvalue is returned.
    Two *distinct* eigenvalues closer than that are tested as one.

    Parameters
    ----------
    A : array_like, shape (n, n)
        The state matrix.
    C : array_like, shape (ny, n)
        The output matrix.
    tol : float, optional
        Relative tolerance of the rank test (default ``1e-8``).

    Returns
    -------
    ndarray of complex, shape (k,)
        The unobservable eigenvalues, each as often as the PBH matrix is rank
        deficient there; empty when ``(A, C)`` is observable. ``(A, C)`` is
        detectable when all of them have modulus below 1.

    Raises
    ------
    TypeError
        When ``A`` or ``C`` is not an array of numbers.
    ValueError
        When the shapes do not fit or ``tol`` is not positive.

    Examples
    --------
    >>> import numpy as np
    >>> pbh_unobservable_modes(np.diag([0.5, 2.0]), [[0.0, 1.0]])
    array([0.5+0.j])
    """
    A = _matrix(A, "A")
    C = _matrix(C, "C")
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"pbh_unobservable_modes: A must be square, got shape {A.shape}")
    if C.shape[1] != n:
        raise ValueError(
            f"pbh_unobservable_modes: C must have {n} columns (one per state), got {C.shape}"
        )
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"pbh_unobservable_modes: tol must be positive, got {tol!r}")
    eig = np.linalg.eigvals(A)
    scale = max(1.0, float(np.linalg.norm(np.vstack([A, C]), 2)))
    modes: list[complex] = []
    used = np.zeros(n, dtype=bool)
    for i in range(n):
        if used[i]:
            continue
        merge = np.sqrt(tol) * max(1.0, abs(eig[i]))
        group = (~used) & (np.abs(eig - eig[i]) <= merge)
        used |= group
        lam = complex(eig[group].mean())
        pbh = np.vstack([lam * np.eye(n) - A, C.astype(complex)])
        sv = np.linalg.svd(pbh, compute_uv=False)
        deficiency = int(np.sum(sv <= tol * scale))
        modes.extend([lam] * min(deficiency, int(group.sum())))
    return np.array(modes, dtype=complex)


def covariance_update(P: ArrayLike, C: ArrayLike, R: ArrayLike
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The measurement update of a Kalman filter's covariance, and its gain.

    ``K_f = Sigma^- C^T (C Sigma^- C^T + Sigma_v)^{-1}`` and the posterior covariance
    in Joseph's form, ``Sigma = (I - K_f C) Sigma^- (I - K_f C)^T + K_f Sigma_v K_f^T``,
    which equals ``(I - K_f C) Sigma^-`` in exact arithmetic but stays symmetric and
    positive semidefinite in floating point (written here because neither
    python-control nor scipy offers one filter step).

    Parameters
    ----------
    P : array_like, shape (n, n)
        ``Sigma^-``, the prior covariance of ``x(k) - x(k|k-1)``.
    C : array_like, shape (ny, n)
        The output matrix at this step.
    R : array_like, shape (ny, ny)
        ``Sigma_v``, the measurement-noise covariance (positive definite).

    Returns
    -------
    Sigma : ndarray, shape (n, n)
        The posterior covariance of ``x(k) - x(k|k)``.
    K_f : ndarray, shape (n, ny)
        The measurement-update gain: ``x(k|k) = x(k|k-1) + K_f (y - C x(k|k-1))``.

    Raises
    ------
    TypeError
        If a matrix is not numbers.
    ValueError
        If the shapes do not fit.
    """
    P, C, R = (_matrix(v, k, "covariance_update") for v, k in ((P, "P"), (C, "C"), (R, "R")))
    n = P.shape[0]
    if P.shape != (n, n) or C.shape[1:] != (n,) or R.shape != (C.shape[0],) * 2:
        raise ValueError(f"covariance_update: P must be (n, n), C (ny, n) and R (ny, ny); "
                         f"got {P.shape}, {C.shape} and {R.shape}")
    S = C @ P @ C.T + R
    M = np.linalg.solve(S.T, (P @ C.T).T).T
    IMC = np.eye(n) - M @ C
    post = IMC @ P @ IMC.T + M @ R @ M.T
    return 0.5 * (post + post.T), M


def covariance_predict(P: ArrayLike, A: ArrayLike, W: ArrayLike) -> NDArray[np.float64]:
    """The time update of a Kalman filter's covariance, ``A Sigma A^T + B_w Sigma_w B_w^T``.

    Parameters
    ----------
    P : array_like, shape (n, n)
        ``Sigma``, the posterior covariance of ``x(k) - x(k|k)``.
    A : array_like, shape (n, n)
        The state matrix of the step from ``k`` to ``k + 1``.
    W : array_like, shape (n, n)
        The process noise in the state, ``B_w Sigma_w B_w^T``.

    Returns
    -------
    ndarray, shape (n, n)
        ``Sigma^-``, the prior covariance of ``x(k+1) - x(k+1|k)`` (symmetrised).

    Raises
    ------
    TypeError
        If a matrix is not numbers.
    ValueError
        If the shapes do not fit.
    """
    P, A, W = (_matrix(v, k, "covariance_predict") for v, k in ((P, "P"), (A, "A"), (W, "W")))
    n = P.shape[0]
    if P.shape != (n, n) or A.shape != (n, n) or W.shape != (n, n):
        raise ValueError(f"covariance_predict: P, A and W must be ({n}, {n}); got "
                         f"{P.shape}, {A.shape} and {W.shape}")
    prior = A @ P @ A.T + W
    return 0.5 * (prior + prior.T)


class KalmanFilter:
    """Steady-state Kalman filter of ``x(k+1) = A x + B u + B_w w``, ``y = C x + v``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Discrete state matrix.
    C : array_like, shape (ny, n)
        Output matrix.
    process_covariance : array_like, shape (nw, nw)
        Covariance ``Sigma_w`` of the process noise ``w`` (symmetric, positive
        semidefinite), in the coordinates of ``noise_input``.
    measurement_covariance : array_like, shape (ny, ny)
        Covariance ``Sigma_v`` of the measurement noise ``v`` (symmetric, positive
        definite).
    B : array_like, shape (n, nu), optional
        Input matrix; without it the model has no known input (``nu = 0``).
    noise_input : array_like, shape (n, nw), optional
        ``B_w``, how the process noise enters the state; the identity by default.

    Attributes
    ----------
    A, B, C : ndarray
        The model (``B`` has shape (n, 0) when not given).
    noise_input : ndarray
        ``B_w``.
    process_covariance, measurement_covariance : ndarray
        ``Sigma_w`` and ``Sigma_v`` (symmetrised).
    covariance : ndarray, shape (n, n)
        ``Sigma^-``, the steady-state covariance of the prediction error
        ``x(k) - x(k|k-1)``, from :func:`control.dare`.
    gain : ndarray, shape (n, ny)
        The measurement-update gain ``K_f = Sigma^- C^T (C Sigma^- C^T + Sigma_v)^{-1}``.
    predictor_gain : ndarray, shape (n, ny)
        ``K_pr = A K_f``, the gain of the one-step predictor (the gain that
        ``control.dlqe`` returns and calls ``L``).
    innovation_covariance : ndarray, shape (ny, ny)
        ``Sigma_e = C Sigma^- C^T + Sigma_v``, the covariance of the innovation.
    poles : ndarray of complex, shape (n,)
        The estimator poles, the eigenvalues of ``A - K_pr C``.

    Raises
    ------
    TypeError
        When a matrix is not an array of numbers.
    ValueError
        When a shape does not fit, a covariance is not symmetric or not (semi)definite,
        ``(A, C)`` is not detectable (the message names the unobservable modes on or
        outside the unit circle), or the Riccati equation has no stabilising solution.

    Notes
    -----
    The Riccati equation is solved by :func:`control.dare` (python-control), not by
    hand. The update/predict split is the "current estimator": the MPC uses the
    filtered estimate ``x(k|k)`` and then predicts with the model,
    ``x(k+1|k) = A x(k|k) + B u(k)``; the two steps together are the predictor with
    gain ``K_pr = A K_f``.

    Examples
    --------
    >>> import numpy as np
    >>> kf = KalmanFilter([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> round(float(kf.covariance[0, 0]), 4)  # Sigma^- = (1 + sqrt 5) / 2
    1.618
    """

    def __init__(
        self,
        A: ArrayLike,
        C: ArrayLike,
        process_covariance: ArrayLike,
        measurement_covariance: ArrayLike,
        *,
        B: ArrayLike | None = None,
        noise_input: ArrayLike | None = None,
    ) -> None:
        A = _matrix(A, "A")
        n = A.shape[0]
        if A.shape != (n, n) or n == 0:
            raise ValueError(f"KalmanFilter: A must be square and non-empty, got {A.shape}")
        C = _matrix(C, "C")
        if C.shape[1] != n or C.shape[0] == 0:
            raise ValueError(
                f"KalmanFilter: C must have shape (ny, {n}) with ny >= 1 (one column per "
                f"state of A), got {C.shape}"
            )
        ny = C.shape[0]
        if B is None:
            B = np.zeros((n, 0))
        else:
            B = _matrix(B, "B")
            if B.shape[0] != n:
                raise ValueError(
                    f"KalmanFilter: B must have {n} rows (one per state), got {B.shape}"
                )
        G = np.eye(n) if noise_input is None else _matrix(noise_input, "noise_input")
        if G.shape[0] != n:
            raise ValueError(
                f"KalmanFilter: noise_input must have {n} rows (one per state), got {G.shape}"
            )
        Q = _covariance(process_covariance, "process_covariance", G.shape[1], definite=False)
        R = _covariance(measurement_covariance, "measurement_covariance", ny, definite=True)

        hidden = pbh_unobservable_modes(A, C)
        bad = hidden[np.abs(hidden) >= 1.0 - 1e-9]
        if bad.size:
            raise ValueError(
                "KalmanFilter: (A, C) is not detectable: the outputs cannot see the "
                f"mode(s) z = {np.round(bad, 6).tolist()} (PBH test), which do not decay. "
                "Measure a combination of these states, or remove them from the model "
                "(e.g. a disturbance integrator that the outputs cannot tell from the plant)."
            )
        W = G @ Q @ G.T
        W = 0.5 * (W + W.T)
        try:
            P, _, _ = ct.dare(A.T, C.T, W, R)
        except Exception as exc:  # python-control / scipy raise several types here
            raise ValueError(
                "KalmanFilter: the filter Riccati equation has no stabilising solution "
                "(is every mode on the unit circle excited by the process noise? give "
                "process noise to every undamped mode or integrator): " + str(exc)
            ) from exc
        P = np.asarray(P, dtype=float)
        P = 0.5 * (P + P.T)
        S = C @ P @ C.T + R
        M = np.linalg.solve(S.T, (P @ C.T).T).T  # K_f = Sigma^- C^T Sigma_e^{-1}

        self.A, self.B, self.C = A, B, C
        self.noise_input = G
        self.process_covariance = Q
        self.measurement_covariance = R
        self.covariance = P
        self.innovation_covariance = 0.5 * (S + S.T)
        self.gain = M
        self.predictor_gain = A @ M
        self.poles = np.linalg.eigvals(A - self.predictor_gain @ C)
        slow = self.poles[np.abs(self.poles) >= 1.0 - 1e-10]
        if slow.size:
            raise ValueError(
                "KalmanFilter: the filter Riccati equation has no stabilising solution: "
                f"the estimator keeps the pole(s) z = {np.round(slow, 6).tolist()} on or "
                "outside the unit circle, because no process noise reaches these modes. "
                "Give process noise to every undamped mode or integrator (a larger "
                "process_covariance or a noise_input that reaches them)."
            )

    # --- sizes ---------------------------------------------------------------------
    @property
    def nx(self) -> int:
        """Number of states ``n``."""
        return self.A.shape[0]

    @property
    def ny(self) -> int:
        """Number of measured outputs."""
        return self.C.shape[0]

    @property
    def nu(self) -> int:
        """Number of known inputs (0 when ``B`` was not given)."""
        return self.B.shape[1]

    # --- the filter's steps ---------------------------------------------------------
    def _vector(self, value: ArrayLike, size: int, name: str) -> NDArray[np.float64]:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (size,):
            raise ValueError(
                f"KalmanFilter: {name} must have shape ({size},), got {arr.shape}"
            )
        return arr

    def innovation(self, x_pred: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """The innovation ``y - C x(k|k-1)``: what the measurement says that is new.

        Parameters
        ----------
        x_pred : array_like, shape (n,)
            The prior estimate ``x(k|k-1)``.
        y : array_like, shape (ny,)
            The measurement ``y(k)``.

        Returns
        -------
        ndarray, shape (ny,)
            The innovation; white with covariance :attr:`innovation_covariance` when
            the model and the noise covariances are right.
        """
        x_pred = self._vector(x_pred, self.nx, "x_pred")
        return self._vector(y, self.ny, "y") - self.C @ x_pred

    def update(self, x_pred: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Measurement update ``x(k|k) = x(k|k-1) + K_f (y - C x(k|k-1))``.

        Parameters
        ----------
        x_pred : array_like, shape (n,)
            The prior estimate ``x(k|k-1)``.
        y : array_like, shape (ny,)
            The measurement ``y(k)``.

        Returns
        -------
        ndarray, shape (n,)
            The filtered estimate ``x(k|k)``.
        """
        e = self.innovation(x_pred, y)
        return np.asarray(x_pred, dtype=float) + self.gain @ e

    def predict(self, x_filt: ArrayLike, u: ArrayLike | None = None) -> NDArray[np.float64]:
        """Time update ``x(k+1|k) = A x(k|k) + B u(k)``.

        Parameters
        ----------
        x_filt : array_like, shape (n,)
            The filtered estimate ``x(k|k)``.
        u : array_like, shape (nu,), optional
            The input applied at ``k``; zero when omitted.

        Returns
        -------
        ndarray, shape (n,)
            The prediction ``x(k+1|k)``.
        """
        x_filt = self._vector(x_filt, self.nx, "x_filt")
        x_next = self.A @ x_filt
        if u is not None:
            x_next = x_next + self.B @ self._vector(u, self.nu, "u")
        return x_next

    def run(
        self,
        y: ArrayLike,
        u: ArrayLike | None = None,
        x0: ArrayLike | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Filter a whole record of measurements (update, then predict, per sample).

        Parameters
        ----------
        y : array_like, shape (N, ny)
            The measurements ``y(0), ..., y(N-1)``.
        u : array_like, shape (N, nu), optional
            The inputs applied at the same samples; zero when omitted.
        x0 : array_like, shape (n,), optional
            The first prior estimate ``x(0|-1)``; zero when omitted.

        Returns
        -------
        x_pred, x_filt : ndarray, shape (N, n)
            The priors ``x(k|k-1)`` and the filtered estimates ``x(k|k)``.
        """
        Y = np.asarray(y, dtype=float)
        if Y.ndim != 2 or Y.shape[1] != self.ny:
            raise ValueError(f"KalmanFilter.run: y must have shape (N, {self.ny}), got {Y.shape}")
        N = Y.shape[0]
        U = np.zeros((N, self.nu)) if u is None else np.asarray(u, dtype=float)
        if U.shape != (N, self.nu):
            raise ValueError(f"KalmanFilter.run: u must have shape ({N}, {self.nu}), got {U.shape}")
        x = np.zeros(self.nx) if x0 is None else self._vector(x0, self.nx, "x0")
        x_pred = np.empty((N, self.nx))
        x_filt = np.empty((N, self.nx))
        for k in range(N):
            x_pred[k] = x
            x_filt[k] = self.update(x, Y[k])
            x = self.predict(x_filt[k], U[k] if self.nu else None)
        return x_pred, x_filt

    def as_statespace(self, dt: float | bool = True) -> ct.StateSpace:
        """The filter as a discrete :class:`control.StateSpace` block.

        Its state is the prior ``x(k|k-1)``, its inputs ``[y; u]`` (named ``y[i]``
        and ``u[i]``) and its outputs the filtered estimate ``x(k|k)`` (``xhat[i]``),
        so that :func:`control.interconnect` can close a state feedback through it.

        Parameters
        ----------
        dt : float or True, optional
            The sample time of the block (``True``: discrete, unspecified).

        Returns
        -------
        control.StateSpace
            ``x(k+1|k) = (A - K_pr C) x(k|k-1) + K_pr y + B u``,
            ``x(k|k) = (I - K_f C) x(k|k-1) + K_f y``.
        """
        n, ny, nu = self.nx, self.ny, self.nu
        L, M = self.predictor_gain, self.gain
        return ct.ss(
            self.A - L @ self.C,
            np.hstack([L, self.B]),
            np.eye(n) - M @ self.C,
            np.hstack([M, np.zeros((n, nu))]),
            dt,
            inputs=[f"y[{i}]" for i in range(ny)] + [f"u[{i}]" for i in range(nu)],
            outputs=[f"xhat[{i}]" for i in range(n)],
            states=[f"xpred[{i}]" for i in range(n)],
            name="kalman",
        )

    def __repr__(self) -> str:
        slowest = float(np.abs(self.poles).max())
        return (
            f"KalmanFilter(nx={self.nx}, ny={self.ny}, nu={self.nu}, "
            f"slowest pole |z| = {slowest:.4g})"
        )
