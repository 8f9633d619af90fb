"""Robustness of the MPC's linear loop: loop-at-a-time loops, disk margins, delays.

While no limit is active the MPC is the linear controller of
:func:`~deltalib.mpc.unconstrained_controller`, and its loop at the
plant input, :func:`~deltalib.mpc.input_loop`, is an ordinary
discrete loop transfer function ``L_loop`` (the book's script L). Chapter 16 reads its
robustness from ``L_loop``:

* :func:`loop_at_a_time`: the SISO loop seen at one plant input while the other
  loops stay closed, whose gain and phase margins are the *loop-at-a-time* margins;
* :func:`loop_margins`: the gain and phase margins of a SISO loop from
  :func:`control.stability_margins`, each crossing checked on the frequency response;
* :func:`disk_margin`: the symmetric disk margin ``alpha`` of a SISO or MIMO loop
  (Seiler, Packard & Gahinet, 2020), with the gain and phase variations it
  guarantees;
* :func:`with_input_delay`: a discrete plant with its inputs delayed by whole samples,
  to test the loop against a delay.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import control as ct
import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from .linear_controller import input_loop

if TYPE_CHECKING:  # only for the annotations
    from .controller import LinearMPC

__all__ = ["DiskMargin", "LoopMargins", "disk_margin", "loop_at_a_time", "loop_margins",
           "with_input_delay"]


@dataclass(frozen=True)
class DiskMargin:
    """The symmetric disk margin of a loop (see :func:`disk_margin`).

    Attributes
    ----------
    alpha : float
        The disk margin: the loop stays stable for every (simultaneous, complex)
        multiplicative input perturbation ``f = (2 + delta) / (2 - delta)`` with
        ``|delta| < alpha``. Zero if the nominal loop is unstable, ``inf`` if no
        frequency limits it.
    frequency : float
        The frequency (rad/s) of the worst case, ``argmax sigma_max(S - S_c) / 2``.
    gain_margin : tuple of float
        ``((2 - alpha) / (2 + alpha), (2 + alpha) / (2 - alpha))``: the gain
        factors the loop tolerates (upper value ``inf`` when ``alpha >= 2``).
    phase_margin_deg : float
        ``2 atan(alpha / 2)`` in degrees: the phase change the loop tolerates.
    """

    alpha: float
    frequency: float
    gain_margin: tuple[float, float]
    phase_margin_deg: float


def _margins_of_alpha(alpha: float) -> tuple[tuple[float, float], float]:
    if alpha >= 2.0:
        gm = (0.0, float("inf"))
    else:
        gm = ((2.0 - alpha) / (2.0 + alpha), (2.0 + alpha) / (2.0 - alpha))
    return gm, float(np.degrees(2.0 * np.arctan(alpha / 2.0)))


def disk_margin(L: ct.StateSpace | ct.TransferFunction, omega: ArrayLike) -> DiskMargin:
    """The symmetric disk margin of the loop ``L_loop`` under negative feedback.

    With the sensitivity ``S = (I + L_loop)^{-1}`` and the complementary sensitivity
    ``S_c = L_loop (I + L_loop)^{-1}``, the symmetric (skew zero) disk margin is
    (Seiler, Packard & Gahinet, 2020)

    ``alpha = 1 / max_omega sigma_max((S - S_c) / 2) = 1 / max_omega sigma_max(S - I / 2)``.

    For a SISO loop this is the exact disk margin: the loop stays stable for every
    gain and phase change ``f = (2 + delta) / (2 - delta)``, ``|delta| < alpha``,
    which contains the gains in ``gain_margin`` and the phases within
    ``+-phase_margin_deg``. For a MIMO loop the largest singular value makes it the
    margin against a full complex perturbation ``I + Delta`` of that size at the plant
    input, and so a guaranteed (possibly conservative) margin for independent,
    simultaneous changes in every channel.

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        The square loop transfer function ``L_loop`` (continuous or discrete), e.g.
        :func:`~deltalib.mpc.input_loop` or
        :func:`loop_at_a_time`.
    omega : array_like
        Frequencies in rad/s at which ``S - S_c`` is evaluated (for a discrete loop, up
        to the Nyquist frequency ``pi / dt``); the maximum is taken over these
        samples, so a grid too coarse near the peak overestimates ``alpha``.

    Returns
    -------
    DiskMargin
        ``alpha``, the frequency of the worst case, and the gain and phase margins
        ``alpha`` implies. If the closed loop ``(I + L_loop)^{-1}`` is unstable,
        ``alpha = 0`` and the margins are ``(1, 1)`` and 0 deg.

    Raises
    ------
    TypeError
        If ``L`` is not a python-control LTI system.
    ValueError
        If ``L`` is not square or ``omega`` is not a non-empty array of finite,
        non-negative frequencies.

    References
    ----------
    P. Seiler, A. Packard and P. Gahinet, "An introduction to disk margins", IEEE
    Control Systems Magazine 40(5), 78-95, 2020.
    """
    if not isinstance(L, (ct.StateSpace, ct.TransferFunction)):
        raise TypeError(
            f"disk_margin: L must be a control.StateSpace or TransferFunction, got"
            f" {type(L).__name__}"
        )
    if L.ninputs != L.noutputs:
        raise ValueError(
            f"disk_margin: L must be square (a loop), got {L.noutputs} outputs and"
            f" {L.ninputs} inputs"
        )
    try:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
    except (TypeError, ValueError) as exc:
        raise ValueError("disk_margin: omega must be an array of frequencies in rad/s") from exc
    if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(
            "disk_margin: omega must be a 1-D, non-empty array of finite frequencies >= 0"
            " rad/s, e.g. np.linspace(0, np.pi / dt, 2000)"
        )
    n = L.ninputs
    sys = ct.ss(L)
    closed = ct.feedback(sys, np.eye(n))
    cl_poles = closed.poles()
    unstable = (np.any(np.abs(cl_poles) >= 1.0) if sys.isdtime()
                else np.any(cl_poles.real >= 0.0))
    if unstable:
        gm, pm = _margins_of_alpha(0.0)
        return DiskMargin(0.0, float("nan"), gm, pm)
    with warnings.catch_warnings():  # a sample on a pole of L gives inf, handled below
        warnings.filterwarnings("ignore", message="singular matrix")
        resp = ct.frequency_response(sys, w).complex  # (n, n, len(w)) for MIMO
    Lw = np.reshape(resp, (n, n, w.size)).transpose(2, 0, 1)
    eye = np.eye(n)
    # S at every frequency at once (a stack of n x n solves); at a pole of L on the
    # axis L is infinite and S vanishes
    finite = np.all(np.isfinite(Lw), axis=(1, 2))
    S = np.zeros(Lw.shape, dtype=complex)
    if finite.any():
        S[finite] = np.linalg.solve(eye + Lw[finite],
                                    np.broadcast_to(eye, (int(finite.sum()), n, n)))
    sigma = np.linalg.svd(S - 0.5 * eye, compute_uv=False)[:, 0]
    k = int(np.argmax(sigma))  # the first of equal peaks
    peak, at = float(sigma[k]), float(w[k])
    alpha = float("inf") if peak == 0.0 else 1.0 / peak
    gm, pm = _margins_of_alpha(alpha)
    return DiskMargin(alpha, at, gm, pm)


@dataclass(frozen=True)
class LoopMargins:
    """The classical margins of a SISO loop (see :func:`loop_margins`).

    Attributes
    ----------
    gain_low, gain_high : float
        The loop stays stable for gain factors between them: ``gain_low`` (0 if no
        crossing limits it; above 0 for an open-loop unstable plant, which needs a
        minimum gain) and ``gain_high`` (``inf`` if none).
    phase_margin_deg : float
        The smallest phase margin over the gain crossovers, in degrees (``inf`` if the
        gain never crosses 1).
    crossover : float
        The gain crossover frequency of that margin, rad/s (``nan`` if none).
    """

    gain_low: float
    gain_high: float
    phase_margin_deg: float
    crossover: float


def _phase_margin(at, refine, w_pm) -> tuple[float, float]:
    """The smallest phase margin (deg) over the refined gain crossovers, and where."""
    best_pm, best_w = float("inf"), float("nan")
    for w in np.unique(np.round(np.atleast_1d(w_pm).astype(float), 12)):
        if not np.isfinite(w) or w <= 1e-9:
            continue
        wr = refine(lambda x: abs(at(x)) - 1.0, float(w))
        if wr is None:
            continue
        p = float(np.degrees(np.angle(-at(wr))))  # 180 deg + the phase of L_loop
        if p < best_pm:
            best_pm, best_w = p, wr
    return best_pm, best_w


def loop_margins(L: ct.StateSpace | ct.TransferFunction, *,
                 bracket: float = 0.05) -> LoopMargins:
    """Gain and phase margins of a SISO loop, each crossing checked and refined.

    :func:`control.stability_margins` (``returnall=True``) finds the phase crossovers
    (``L_loop`` real and negative) and the gain crossovers (``|L_loop| = 1``) as roots of a
    polynomial. For a high-order discrete loop these roots are inaccurate and can
    include spurious ones, and an integrator adds a crossing at ``omega = 0``. Here
    each candidate above ``1e-9`` rad/s is refined on the frequency response itself
    (:func:`scipy.optimize.brentq` on ``Im L_loop`` or ``|L_loop| - 1`` within ``+-bracket``,
    relative, of the candidate) and kept only if such a crossing exists there, with
    ``Re L_loop < 0`` for a phase crossover. A crossing at ``omega = 0`` counts only if
    ``L_loop`` is finite there (not for an integrator, whose phase at zero frequency is
    not a crossing).

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        A SISO loop transfer function ``L_loop`` (negative feedback), continuous or
        discrete.
    bracket : float, default 0.05
        Relative half-width of the frequency interval searched around a candidate.

    Returns
    -------
    LoopMargins

    Raises
    ------
    TypeError
        If ``L`` is not a python-control LTI system.
    ValueError
        If ``L`` is not SISO.
    """
    if not isinstance(L, (ct.StateSpace, ct.TransferFunction)):
        raise TypeError(
            f"loop_margins: L must be a control.StateSpace or TransferFunction, got"
            f" {type(L).__name__}"
        )
    if L.ninputs != 1 or L.noutputs != 1:
        raise ValueError(
            f"loop_margins: L must be SISO, got {L.noutputs} outputs and {L.ninputs}"
            " inputs; break one channel first (loop_at_a_time)"
        )
    with warnings.catch_warnings():  # evaluating L at its own poles (z = 1) is expected
        warnings.filterwarnings("ignore", message="singular matrix")
        gm, pm, _, w_gm, w_pm, _ = ct.stability_margins(L, returnall=True)
    w_top = np.pi / L.dt if L.isdtime(strict=True) else np.inf

    def at(w: float) -> complex:
        s = np.exp(1j * w * L.dt) if L.isdtime(strict=True) else 1j * w
        with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="singular matrix")  # at a pole: inf
            return complex(np.ravel(L(s))[0])

    def refine(fun, w: float) -> float | None:
        lo, hi = w * (1.0 - bracket), min(w * (1.0 + bracket), w_top)
        try:
            if fun(lo) * fun(hi) > 0:
                return None
            return float(brentq(fun, lo, hi, xtol=1e-12 * w, maxiter=200))
        except (ValueError, RuntimeError):
            return None

    lows, highs = [], []
    candidates = np.atleast_1d(w_gm).astype(float)
    if L.isdtime(strict=True):  # z = -1 is real for a real L: a crossing if L < 0 there
        candidates = np.append(candidates, w_top)
    for w in np.unique(np.round(candidates, 12)):
        if not np.isfinite(w):
            continue
        if w <= 1e-9:  # a real crossing at DC, unless L has a pole there (integrator)
            v = at(0.0)
            real_negative = v.real < 0 and abs(v.imag) <= 1e-9 * abs(v)
            if np.isfinite(v) and 0 < abs(v) < 1e9 and real_negative:
                g = 1.0 / abs(v)
                (lows if g < 1.0 else highs).append(g)
            continue
        if np.isclose(w, w_top, rtol=1e-9, atol=0.0):
            wr = w_top
        else:
            wr = refine(lambda x: at(x).imag, float(w))
        if wr is None:
            continue
        v = at(wr)
        if not np.isfinite(v) or abs(v) == 0.0:
            continue
        if v.real < 0:
            g = 1.0 / abs(v)
            (lows if g < 1.0 else highs).append(g)
    best_pm, best_w = _phase_margin(at, refine, w_pm)
    return LoopMargins(max(lows, default=0.0), min(highs, default=float("inf")), best_pm,
                       best_w)


def loop_at_a_time(mpc: LinearMPC, plant: ct.StateSpace | None = None,
                   channel: int = 0) -> ct.StateSpace:
    """The SISO loop at plant input ``channel`` with the other loops closed.

    Break the loop at one plant input only: the signal injected there comes back,
    through the plant, the controller and the other (closed) loops, as ``-L_loop_i``
    times itself. The gain and phase margins of ``L_loop_i`` (e.g. with
    :func:`control.stability_margins`) are the loop-at-a-time margins of that
    channel: how much gain or phase that one input may lose while the others are
    exact.

    Parameters
    ----------
    mpc : LinearMPC
        The controller (its unconstrained law, valid while no limit is active).
    plant : control.StateSpace, optional
        As in :func:`~deltalib.mpc.closed_loop`; default the
        controller's own model.
    channel : int, default 0
        The plant input at which the loop is broken, ``0 <= channel < nu``.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = mpc.dt``), one input ``<input>_in`` and one output
        ``<input>_back``; negative feedback of it closes the loop.

    Raises
    ------
    ValueError
        If ``channel`` is not an integer in ``0 .. nu - 1``.
    """
    nu = int(mpc.nu)
    if (isinstance(channel, bool) or not isinstance(channel, (int, np.integer))
            or not 0 <= int(channel) < nu):
        raise ValueError(
            f"loop_at_a_time: channel must be an integer from 0 to {nu - 1} (the plant"
            f" input at which the loop is broken), got {channel!r}"
        )
    i = int(channel)
    L = input_loop(mpc, plant)
    others = np.eye(nu)
    others[i, i] = 0.0
    # u_back = L (w - E u_back): the other channels closed, channel i open
    partly_closed = ct.feedback(L, others)
    name = mpc.input_names[i]
    return ct.ss(partly_closed.A, partly_closed.B[:, [i]], partly_closed.C[[i], :],
                 partly_closed.D[[i], [i]].reshape(1, 1), mpc.dt, inputs=[f"{name}_in"],
                 outputs=[f"{name}_back"], name=f"loop_{name}")


def with_input_delay(plant_discrete: ct.StateSpace, samples: int = 1) -> ct.StateSpace:
    """A discrete plant whose inputs arrive ``samples`` sample times late.

    Each input passes a shift register of ``samples`` states before it reaches the
    plant, ``u_plant(k) = u(k - samples)``: the delay of a computation that takes a
    whole sample, or of a bus.

    Parameters
    ----------
    plant_discrete : control.StateSpace
        A discrete plant (``dt`` set).
    samples : int, default 1
        The delay in samples, ``>= 0``.

    Returns
    -------
    control.StateSpace
        The same inputs and outputs (names kept), ``nx + samples nu`` states: the
        plant's, then the delayed inputs ``<input>_d1, ..., <input>_d<samples>``.

    Raises
    ------
    TypeError
        If the plant is not a control.StateSpace.
    ValueError
        If it is continuous, or ``samples`` is not a non-negative integer.
    """
    if not isinstance(plant_discrete, ct.StateSpace):
        raise TypeError(
            "with_input_delay: plant_discrete must be a control.StateSpace, got"
            f" {type(plant_discrete).__name__}"
        )
    if not plant_discrete.isdtime(strict=True):
        raise ValueError(
            "with_input_delay: the plant must be discrete; sample it first, e.g."
            " control.c2d(plant, dt)"
        )
    if (isinstance(samples, bool) or not isinstance(samples, (int, np.integer))
            or samples < 0):
        raise ValueError(
            f"with_input_delay: samples must be an integer >= 0, got {samples!r}"
        )
    d = int(samples)
    A, B, C, D = (np.asarray(M, dtype=float) for M in
                  (plant_discrete.A, plant_discrete.B, plant_discrete.C, plant_discrete.D))
    if d == 0:
        return ct.ss(A, B, C, D, plant_discrete.dt, inputs=plant_discrete.input_labels,
                     outputs=plant_discrete.output_labels,
                     states=plant_discrete.state_labels, name=f"{plant_discrete.name}_delayed")
    nx, nu = B.shape
    n = nx + d * nu
    Ad = np.zeros((n, n))
    Ad[:nx, :nx] = A
    Ad[:nx, n - nu:] = B  # the oldest stored input drives the plant
    for j in range(1, d):  # stage j+1 takes the value of stage j
        Ad[nx + j * nu: nx + (j + 1) * nu, nx + (j - 1) * nu: nx + j * nu] = np.eye(nu)
    Bd = np.zeros((n, nu))
    Bd[nx: nx + nu] = np.eye(nu)
    Cd = np.hstack([C, np.zeros((C.shape[0], d * nu))])
    Dd = np.zeros_like(D)
    Cd[:, n - nu:] += D  # a feedthrough sees the delayed input too
    states = list(plant_discrete.state_labels) + [
        f"{u}_d{j + 1}" for j in range(d) for u in plant_discrete.input_labels]
    return ct.ss(Ad, Bd, Cd, Dd, plant_discrete.dt, inputs=plant_discrete.input_labels,
                 outputs=plant_discrete.output_labels, states=states,
                 name=f"{plant_discrete.name}_delayed")
