"""The fast path of :class:`~deltalib.mpc.LinearMPC`: one step in a handful of operations.

Everything a step computes before the solver is affine in the measurement, the last
input and the reference, so it is a few matrix-vector products with matrices composed
once, into preallocated buffers:

1. the filtered estimate and the last input, ``X0 = [x(k|k); u(k-1)] = S w`` with
   ``w = [x(k|k-1); u(k-1); y(k); r(k+p); 1]`` (``x(k|k) = (I - K_f C) x(k|k-1) + K_f y``),
   and in the same product the part of the input that does not depend on the QP,
   ``u(k-1) - K X0`` (``K`` the pre-stabilising gain, zero for plain condensing), and a
   copy of ``r(k+p)``: ``[u(k-1) - K X0; X0; r(k+p)] = S_head w``;
2. in one product on ``t = [X0; r; 1]``, the linear term of the QP, ``f = F_held t``,
   when the reference is held over the horizon (the usual case: the reference's ``p``
   rows collapse into ``ny`` columns composed once), and every bound of the QP,
   ``[lower; upper] = F_b t`` (``F_b`` is the attribute ``G_bounds``): the limits
   depend on the estimate and the last input, and the terminal constraint on the last
   reference row only (rows of constant ``-inf``/``inf`` bounds come out of the same
   product);
3. with a reference preview, ``f = F [X0; Y_r; 1]`` instead (``Y_r`` the stacked
   reference).

DAQP then solves, warm started. After it, with the first move ``z[:nu]`` copied in front
of them, one product on ``[z[:nu]; u(k-1) - K X0; x(k|k)]`` writes ``u(k) = u(k-1) - K X0
+ z[:nu]`` and ``x(k+1|k) = A x(k|k) + B u(k)`` straight into the ``w`` of the next step.
The buffer ``t = [z[:nu]; u(k-1) - K X0; X0; r(k+p); 1]`` is laid out so that every
product reads and writes contiguous slices. There are two sets of
buffers, used in turn, so that the last plan
(:attr:`~deltalib.mpc.LinearMPC.last_solution`) can be assembled from the last step's
buffers only when someone asks for it.

The nominal point (``y`` and ``Y_r`` arrive in absolute units) is folded into the constant
columns. The readable version of the same computation is :meth:`DAQPBackend.solve
<deltalib.mpc.backends.DAQPBackend.solve>` after the estimator's ``update``; the tests
check that both give the same inputs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .backends import DAQPBackend
from .formulation import CondensedQP

__all__ = ["FastPath"]


class _Buffers:
    """One set of preallocated arrays of the fast path."""

    __slots__ = ("w", "w_x", "w_u", "w_xu", "w_y", "w_r", "w_yr", "t", "head", "z0", "zux", "g_in",
                 "X0", "t_r", "s", "R", "held", "ft", "f", "bounds", "lo", "hi", "other")


class FastPath:
    """The composed per-step data and the buffers of the fast path.

    Parameters
    ----------
    qp : CondensedQP
        The QP (``s = [x(k|k); u(k-1); Y_r; 1]``, deviations from nominal).
    filter_gain : ndarray, shape (nx, ny)
        The estimator's measurement-update gain ``K_f``.
    A, B, C : ndarray
        The augmented model.
    y_nominal : ndarray, shape (ny,)
        The nominal output (``y`` and ``Y_r`` arrive in absolute units).
    solver : DAQPBackend

    Attributes
    ----------
    S : ndarray
        ``X0 = S w``.
    S_head : ndarray
        ``[u(k-1) - K X0; X0; r(k+p)] = S_head w``: the first product of a step.
    F_held, F : ndarray
        The linear term's maps for a held reference and for a preview.
    G_bounds : ndarray
        ``F_b``: ``[lower; upper] = F_b [X0; r(k+p); 1]`` (simple bounds, then rows).
    G_t : ndarray
        ``[F_held; F_b]``: both in one product, on ``[u(k-1) - K X0; X0; r(k+p); 1]``
        (the first ``nu`` columns are zero).
    gain : ndarray, shape (nu, nx + nu)
        The pre-stabilising gain: ``du(k) = z[:nu] - gain @ X0``.
    BA : ndarray
        ``[[B, B, A], [I, I, 0]]``: ``[x(k+1|k); u(k)]`` from
        ``[z[:nu]; u(k-1) - K X0; x(k|k)]``.
    buf : the current buffers (``w``, ``t``, ``s``, ``f``, ``lo``, ``hi``)
    """

    def __init__(self, qp: CondensedQP, filter_gain: NDArray, A: NDArray, B: NDArray,
                 C: NDArray, y_nominal: NDArray, solver: DAQPBackend):
        self.qp, self.solver = qp, solver
        nx, ny, nu = C.shape[1], C.shape[0], B.shape[1]
        p = qp.prediction.Y_x.shape[0] // ny
        n, nz = nx + nu, qp.nz
        self.dims = (nx, ny, nu, p)
        # 1. X0 = S w, w = [x(k|k-1); u(k-1); y; r(k+p); 1]
        S = np.zeros((n, n + 2 * ny + 1))
        S[:nx, :nx] = np.eye(nx) - filter_gain @ C
        S[:nx, n:n + ny] = filter_gain
        S[:nx, -1] = -filter_gain @ y_nominal
        S[nx:, nx:n] = np.eye(nu)
        self.S = S
        # 2. f on [X0; Y_r; 1] and, with the reference held, on [X0; r; 1]
        self.r_nominal = r_nom = np.tile(y_nominal, p)
        cr = slice(n, n + p * ny)
        F = qp.F.copy()
        F[:, -1] -= qp.F[:, cr] @ r_nom
        self.F = F
        self.F_held = np.hstack([F[:, :n], F[:, cr] @ np.tile(np.eye(ny), (p, 1)),
                                 F[:, -1:]])
        # 3. the bounds on [X0; r(k+p); 1]
        self.G_bounds = self._bound_rows(qp, n, p, ny, y_nominal)
        # f (held reference) and the bounds act on the same vector: one product; its
        # first nu columns (for u(k), which t holds first) are zero
        G_t = np.vstack([self.F_held, self.G_bounds])
        self.G_t = np.hstack([np.zeros((G_t.shape[0], nu)), G_t])
        self.gain = K = qp.prediction.gain
        pick_u = np.zeros((nu, S.shape[1]))
        pick_u[:, nx:n] = np.eye(nu)
        pick_r = np.zeros((ny, S.shape[1]))
        pick_r[:, n + ny:n + 2 * ny] = np.eye(ny)
        self.S_head = np.vstack([pick_u - K @ S, S, pick_r])  # [u(k-1) - K X0; X0; r]
        # [x(k+1|k); u(k)] = [[B, B, A], [I, I, 0]] [z[:nu]; u(k-1) - K X0; x(k|k)]
        eye = np.eye(nu)
        self.BA = np.block([[B, B, A], [eye, eye, np.zeros((nu, nx))]])
        self.nu, self.nx, self.nz = nu, nx, nz
        self.bufs = [self._buffers() for _ in range(2)]
        self.bufs[0].other, self.bufs[1].other = self.bufs[1], self.bufs[0]
        self.buf = self.bufs[0]

    @staticmethod
    def _bound_rows(qp: CondensedQP, n: int, p: int, ny: int, y_nominal: NDArray) -> NDArray:
        """``[lower; upper]`` of DAQP (simple bounds, then rows) on ``[X0; r(k+p); 1]``."""
        last = slice(n + (p - 1) * ny, n + p * ny)
        earlier = slice(n, n + (p - 1) * ny)
        if np.any(qp.L[:, earlier]) or np.any(qp.U[:, earlier]):  # pragma: no cover
            raise RuntimeError("FastPath: a bound depends on reference rows before r(k+p)")

        def on_t(M):
            out = np.hstack([M[:, :n], M[:, last], M[:, -1:]])
            out[:, -1] += M[:, last] @ (-y_nominal)
            return out

        nz, ncon = qp.nz, qp.A_con.shape[0]
        n2, nl = qp.n_two, qp.n_lower
        lo = np.zeros((nz + ncon, n + ny + 1))
        hi = np.zeros((nz + ncon, n + ny + 1))
        lo[:nz, -1], hi[:nz, -1] = qp.z_lower, qp.z_upper
        lo[nz:nz + n2 + nl] = on_t(qp.L)
        lo[nz + n2 + nl:, -1] = -np.inf
        U = on_t(qp.U)
        hi[nz:nz + n2] = U[:n2]
        hi[nz + n2:nz + n2 + nl, -1] = np.inf
        hi[nz + n2 + nl:] = U[n2:]
        return np.vstack([lo, hi])

    def _buffers(self) -> _Buffers:
        nx, ny, nu, p = self.dims
        n, nb = nx + nu, self.G_bounds.shape[0] // 2
        b = _Buffers()
        b.w = np.zeros(n + 2 * ny + 1)  # [x(k|k-1); u(k-1); y(k); r(k+p); 1]
        b.w[-1] = 1.0
        b.w_x, b.w_u, b.w_xu = b.w[:nx], b.w[nx:n], b.w[:n]
        b.w_y, b.w_r, b.w_yr = b.w[n:n + ny], b.w[n + ny:n + 2 * ny], b.w[n:n + 2 * ny]
        # t = [z[:nu]; u(k-1) - K X0; x(k|k); u(k-1); r(k+p); 1]
        b.t = np.zeros(2 * nu + n + ny + 1)
        b.t[-1] = 1.0
        b.z0, b.head, b.zux = b.t[:nu], b.t[nu:2 * nu + n + ny], b.t[:2 * nu + nx]
        b.X0, b.t_r = b.t[2 * nu:2 * nu + n], b.t[2 * nu + n:2 * nu + n + ny]
        b.g_in = b.t[nu:]  # what G_t multiplies
        b.s = np.zeros(n + p * ny + 1)
        b.s[-1] = 1.0
        b.R = b.s[n:n + p * ny].reshape(p, ny)
        b.held = True
        b.ft = np.zeros(self.nz + 2 * nb)  # [f; lower; upper]
        b.f, b.bounds = b.ft[: self.nz], b.ft[self.nz:]
        b.lo, b.hi = b.bounds[:nb], b.bounds[nb:]
        return b

    def reset(self, x_pred: NDArray, u_prev: NDArray) -> None:
        """Start from ``x(k|k-1)`` and ``u(k-1)`` (deviations from nominal)."""
        for b in self.bufs:
            b.w[:] = 0.0
            b.w[-1] = 1.0
        self.buf = self.bufs[0]
        self.buf.w_x[:] = x_pred
        self.buf.w_u[:] = u_prev
        self.solver.reset()

    def reference(self, buf: _Buffers) -> NDArray[np.float64]:
        """The reference rows ``r(k+1..k+p)`` (absolute) that ``buf`` was stepped with."""
        return np.tile(buf.t_r, (self.dims[3], 1)) if buf.held else buf.R.copy()

    def prepare(self) -> None:
        """Stage 1 of :meth:`step`: the estimate, the linear term and the bounds."""
        b = self.buf
        np.dot(self.S_head, b.w, out=b.head)  # [u(k-1) - K X0; x(k|k); u(k-1); r]
        np.dot(self.G_t, b.g_in, out=b.ft)  # f (held reference) and every bound
        if not b.held:  # a preview: f takes every reference row
            b.s[: b.X0.size] = b.X0
            np.dot(self.F, b.s, out=b.f)

    def finish(self, z: NDArray) -> NDArray:
        """Stage 3 of :meth:`step`: ``u(k)`` from the solver's ``z``, then ``x(k+1|k)``.

        Returns ``u(k)`` (deviation from nominal), a view into the next step's ``w``.
        """
        b = self.buf
        b.z0[:] = z[: self.nu]
        nxt = b.other
        np.dot(self.BA, b.zux, out=nxt.w_xu)  # [x(k+1|k); u(k)]
        self.buf = nxt
        return nxt.w_u

    def step(self) -> tuple[NDArray, NDArray, str]:
        """One step from the ``y`` and the reference already written into ``buf``.

        The caller writes ``y`` into ``buf.w_y`` and either a held reference into
        ``buf.w_r`` (``buf.held = True``) or the preview into ``buf.R`` and its last row
        into ``buf.w_r`` (``buf.held = False``). Returns the input ``u(k)`` (deviation
        from nominal; a view, copy it to keep), the solution ``z`` and the status.
        :meth:`prepare`, the solver and :meth:`finish` in turn.
        """
        self.prepare()
        b = self.buf
        z, status = self.solver.solve_bounds(b.f, b.lo, b.hi)
        return self.finish(z), z, status
