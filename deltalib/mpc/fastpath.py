"""The fast path of :class:`~deltalib.mpc.LinearMPC`: one step in a handful of operations.

Everything a step computes before the solver is affine in
``w = [x(k|k-1); y(k); u(k-1); vec(R); 1]`` (``y`` and ``R`` in absolute units; the
nominal point is folded into the constant column): the filtered estimate
``x(k|k) = (I - M C) x(k|k-1) + M y``, the linear term ``f`` of the QP and its bounds
(see :class:`~deltalib.mpc.formulation.CondensedQP`). So one matrix ``G``, composed once,
gives all of them in one matrix-vector product into a preallocated buffer:

``[f; x(k|k); u(k-1); lower; upper] = G w``

(rows of constant ``-inf``/``inf`` bounds come out of the same product). DAQP then
solves, warm started. After it, ``x(k+1|k) = [A B] [x(k|k); u(k)]`` is written straight
into the ``w`` of the next step. There are two sets of buffers, used in turn, so that the
last plan (:attr:`~deltalib.mpc.LinearMPC.last_solution`) can be assembled from the last
step's buffers, only when someone asks for it.

The readable version of the same computation is :meth:`DAQPBackend.solve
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

    __slots__ = ("w", "out", "w_x", "w_y", "w_u", "w_r2", "f", "X0", "X0_u", "lo", "hi",
                 "other")


class FastPath:
    """The composed per-step data and the buffers of the fast path.

    Parameters
    ----------
    qp : CondensedQP
        The QP (``s = [x(k|k); u(k-1); vec(R); 1]``, deviations from nominal).
    filter_gain : ndarray, shape (nx, ny)
        The estimator's measurement-update gain ``M``.
    A, B, C : ndarray
        The augmented model.
    y_nominal : ndarray, shape (ny,)
        The nominal output (``y`` and ``R`` arrive in absolute units).
    solver : DAQPBackend
    """

    def __init__(self, qp: CondensedQP, filter_gain: NDArray, A: NDArray, B: NDArray,
                 C: NDArray, y_nominal: NDArray, solver: DAQPBackend):
        self.qp, self.solver = qp, solver
        nx, ny = C.shape[1], C.shape[0]
        nu = B.shape[1]
        p = qp.prediction.Y_x.shape[0] // ny
        n, nz = nx + nu, qp.nz
        nw = nx + ny + nu + p * ny + 1
        cx, cy = slice(0, nx), slice(nx, nx + ny)
        cu, cr = slice(nx + ny, nx + ny + nu), slice(nx + ny + nu, nw - 1)
        self.slices = (cx, cy, cu, cr)
        # s = S w: x(k|k) = Kx x(k|k-1) + M (y - y_nom); u(k-1); R - r_nom; 1
        r_nom = np.tile(y_nominal, p)
        S = np.zeros((n + p * ny + 1, nw))
        S[:nx, cx] = np.eye(nx) - filter_gain @ C
        S[:nx, cy] = filter_gain
        S[:nx, -1] = -filter_gain @ y_nominal
        S[nx:n, cu] = np.eye(nu)
        S[n:n + p * ny, cr] = np.eye(p * ny)
        S[n:n + p * ny, -1] = -r_nom
        S[-1, -1] = 1.0
        self.r_nominal = r_nom
        ncon = qp.A_con.shape[0]
        n2, nl = qp.n_two, qp.n_lower
        lo_rows = np.zeros((nz + ncon, nw))
        hi_rows = np.zeros((nz + ncon, nw))
        lo_rows[:nz, -1], hi_rows[:nz, -1] = qp.z_lower, qp.z_upper
        lo_rows[nz:nz + n2 + nl] = qp.L @ S
        lo_rows[nz + n2 + nl:, -1] = -np.inf
        hi_rows[nz:nz + n2] = (qp.U @ S)[:n2]
        hi_rows[nz + n2:nz + n2 + nl, -1] = np.inf
        hi_rows[nz + n2 + nl:] = (qp.U @ S)[n2:]
        self.G = np.vstack([qp.F @ S, S[:n], lo_rows, hi_rows])
        self.gain = qp.prediction.gain  # du(k) = z[:nu] - gain @ X0
        self.prestabilised = bool(np.any(self.gain))
        self.AB = np.hstack([A, B])
        self.nu, self.nx, self.nz = nu, nx, nz
        self.bufs = [self._buffers(nw, n, nz, ncon, p, ny, cx, cy, cu, cr) for _ in range(2)]
        self.bufs[0].other, self.bufs[1].other = self.bufs[1], self.bufs[0]
        self.buf = self.bufs[0]

    def _buffers(self, nw, n, nz, ncon, p, ny, cx, cy, cu, cr) -> _Buffers:
        b = _Buffers()
        b.w = np.zeros(nw)
        b.w[-1] = 1.0
        b.out = np.zeros(self.G.shape[0])
        b.w_x, b.w_y, b.w_u = b.w[cx], b.w[cy], b.w[cu]
        b.w_r2 = b.w[cr].reshape(p, ny)
        b.f = b.out[:nz]
        b.X0 = b.out[nz:nz + n]  # [x(k|k); u(k-1)], then u(k) in place after the solve
        b.X0_u = b.out[nz + self.nx:nz + n]
        b.lo = b.out[nz + n:nz + n + nz + ncon]
        b.hi = b.out[nz + n + nz + ncon:]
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

    def step(self) -> tuple[NDArray, NDArray, str]:
        """One step from the ``y`` and ``R`` already written into ``buf.w``.

        Returns the input ``u(k)`` (deviation from nominal; a view, copy it to keep),
        the solution ``z`` and the solver's status.
        """
        b = self.buf
        np.dot(self.G, b.w, out=b.out)
        z, status = self.solver.solve_bounds(b.f, b.lo, b.hi)
        u = b.X0_u
        if self.prestabilised:
            u -= self.gain @ b.X0
        u += z[: self.nu]  # u(k) = u(k-1) + du(k)
        nxt = b.other
        np.dot(self.AB, b.X0, out=nxt.w_x)  # x(k+1|k) = A x(k|k) + B u(k)
        nxt.w_u[:] = u
        self.buf = nxt
        return u, z, status
