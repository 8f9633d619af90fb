"""Checks for the exercises of chapter 16 (The MPC as a linear controller).

* :func:`check_first_move`: a function that returns the first move of the
  unconstrained optimum ``z* = -H^{-1} f``;
* :func:`check_disk_margin`: a function that computes the symmetric disk margin of a
  SISO loop from its frequency response;
* :func:`check_disk_guarantee`: a function that turns a disk margin into the gain
  interval and phase it guarantees;
* :func:`check_short_horizon_choice`: a conceptual choice, why a one-sample horizon
  destabilises the loop and the terminal cost does not (feedback on each option);
* :func:`check_delay_margin`: a function that turns a phase margin and a crossover
  frequency into a delay margin in samples.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none prints
the expected value. ``hint=2`` gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._common import call_student, fail, grade_choice, succeed, tiered_hint

__all__ = [
    "SHORT_HORIZON_OPTIONS",
    "check_delay_margin",
    "check_disk_guarantee",
    "check_disk_margin",
    "check_first_move",
    "check_short_horizon_choice",
]


def _vector(value: Any) -> NDArray[np.float64] | None:
    """A finite 1-D float array, or None."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        return None
    return arr


def _scalar(value: Any) -> float | None:
    """A finite float, or None (also for bools and arrays of more than one value)."""
    if isinstance(value, bool):
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.size != 1 or not np.isfinite(arr).all():
        return None
    return float(arr.reshape(()))


def _close(a: float | NDArray, b: float | NDArray, rtol: float = 1e-6) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(
        np.allclose(a, b, rtol=rtol, atol=rtol * max(1.0, float(np.abs(b).max())))
    )


# ------------------------------------------------------------------ first move
def _move_cases() -> list[tuple[str, NDArray, NDArray, int]]:
    """(description, H, f, nu) of the QPs the first-move check uses."""
    rng = np.random.default_rng(16)
    cases = [("a 2-variable QP with one input", np.array([[2.0, 0.5], [0.5, 1.0]]),
              np.array([1.0, -3.0]), 1)]
    for n, nu in ((6, 3), (4, 2)):
        G = rng.normal(size=(n, n))
        H = G @ G.T + n * np.eye(n)
        cases.append((f"a random {n}-variable QP with {nu} inputs", H, rng.normal(size=n),
                      nu))
    return cases


def check_first_move(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(H, f, nu)``, the first move of ``argmin 0.5 z^T H z + f^T z``.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the first ``nu`` entries of ``-H^{-1} f`` come back on three QPs.
    """
    for what, H, f, nu in _move_cases():
        ok, got = call_student(func, H.copy(), f.copy(), nu, what="first_move(H, f, nu)")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {what}: did you forget to "
                        "return?", "end it with return ...[:nu]")
        v = _vector(got)
        z = -np.linalg.solve(H, f)
        if v is None:
            return fail(f"your function returned {type(got).__name__}, not a finite "
                        f"vector, for {what}", "return a 1-D array of nu numbers")
        if v.shape == z.shape and _close(v, z):
            return fail(f"your function returned the whole plan ({z.size} entries) for "
                        f"{what}, not the first move", tiered_hint((
                            "the controller applies only the first nu entries",
                            "keep z[:nu]: the rest is recomputed at the next sample"), hint))
        if v.shape != (nu,):
            return fail(f"your move for {what} has {v.size} entries, expected {nu}",
                        "keep the first nu entries of the optimum z")
        if _close(v, -z[:nu]):
            return fail(f"your move for {what} has the wrong sign", tiered_hint((
                "the gradient H z + f vanishes at the optimum",
                "solve H z = -f, i.e. z = -np.linalg.solve(H, f)"), hint))
        if _close(v, z[-nu:]):
            return fail(f"your move for {what} is the last one of the plan", tiered_hint((
                "the first move is at the start of z", "use z[:nu], not z[-nu:]"), hint))
        if not _close(v, z[:nu]):
            return fail(f"your move for {what} is not the first move of the optimum",
                        tiered_hint(("the optimum solves H z = -f",
                               "z = -np.linalg.solve(H, f); return z[:nu] (np.linalg.inv"
                               "(H) @ f works too, with the minus sign)"), hint))
    return succeed("the first move of the unconstrained optimum, on all three QPs.")


# ------------------------------------------------------------------ disk margin
def _disk_cases() -> list[tuple[str, NDArray[np.complex128]]]:
    """(description, L_loop(j omega) samples) of the loops the disk-margin check uses."""
    w = np.geomspace(1e-3, 1e3, 4000)
    s = 1j * w
    return [
        ("L = 2 / s (an integrator)", 2.0 / s),
        ("L = 4 / (s (s + 2))", 4.0 / (s * (s + 2.0))),
        ("L = 5 / (s + 1)^3", 5.0 / (s + 1.0) ** 3),
    ]


def _disk_ref(Lw: NDArray[np.complex128]) -> float:
    S = 1.0 / (1.0 + Lw)
    return float(1.0 / np.abs(S - 0.5).max())


def check_disk_margin(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(L_values) -> alpha``, the symmetric disk margin of a SISO loop.

    ``alpha = 1 / max |S - 1/2|`` with ``S = 1 / (1 + L_loop)`` over the samples
    ``L_values`` of the loop ``L_loop(j omega)``
    (Seiler, Packard & Gahinet, 2020), on three stable loops.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``alpha`` is right (relative 1e-6) on every loop.
    """
    for what, Lw in _disk_cases():
        ok, got = call_student(func, Lw.copy(), what="my_disk_margin(L_values)")
        if not ok:
            return False
        if got is None:
            return fail(f"your function returned None for {what}: did you forget to "
                        "return?", "end it with return alpha")
        a = _scalar(got)
        if a is None:
            return fail(f"your function returned {type(got).__name__}, not one finite "
                        f"number, for {what}", "return a float: 1 / max |S - 1/2|")
        S = 1.0 / (1.0 + Lw)
        ref = _disk_ref(Lw)
        if _close(a, 1.0 / np.abs(S).max()):
            return fail(f"your alpha for {what} is the modulus margin 1 / max |S|",
                        tiered_hint(("the symmetric disk is centred: S - 1/2",
                               "alpha = 1 / max |S - 1/2| = 1 / max |(S - T) / 2|"), hint))
        T = Lw / (1.0 + Lw)
        if _close(a, 1.0 / np.abs(S - T).max()):
            return fail(f"your alpha for {what} forgets the factor 1/2", tiered_hint((
                "the disk margin uses (S - T) / 2",
                "alpha = 1 / max |(S - T) / 2|, i.e. twice 1 / max |S - T|"), hint))
        if _close(a, np.abs(S - 0.5).max()):
            return fail(f"your alpha for {what} is the peak, not its inverse",
                        "alpha = 1 / max |S - 1/2|")
        if not _close(a, ref):
            return fail(f"your alpha for {what} is not the symmetric disk margin", tiered_hint((
                "compute S = 1 / (1 + L) at every sample first",
                "S = 1 / (1 + L_values); alpha = 1 / np.abs(S - 0.5).max()"), hint))
    return succeed("the symmetric disk margin of all three loops.")


# ------------------------------------------------------------------ guarantee
def check_disk_guarantee(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(alpha) -> (gain_low, gain_high, phase_deg)`` for three disk margins.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the gains ``(2 -+ alpha) / (2 +- alpha)`` and the phase
        ``2 atan(alpha / 2)`` in degrees come back for ``alpha = 0.2, 0.37, 1.0``.
    """
    for alpha in (0.2, 0.37, 1.0):
        what = f"alpha = {alpha:g}"
        ok, got = call_student(func, alpha, what="disk_guarantee(alpha)")
        if not ok:
            return False
        try:
            lo, hi, ph = got
        except (TypeError, ValueError):
            return fail(f"your function returned {type(got).__name__} for {what}, not "
                        "three numbers", "return gain_low, gain_high, phase_deg")
        lo, hi, ph = _scalar(lo), _scalar(hi), _scalar(ph)
        if lo is None or hi is None or ph is None:
            return fail(f"your result for {what} should be three finite numbers",
                        "return gain_low, gain_high, phase_deg")
        ref_lo, ref_hi = (2 - alpha) / (2 + alpha), (2 + alpha) / (2 - alpha)
        ref_ph = float(np.degrees(2 * np.arctan(alpha / 2)))
        if _close(lo, 1 - alpha) or _close(hi, 1 + alpha):
            return fail(f"your gains for {what} are 1 -+ alpha", tiered_hint((
                "the disk maps delta to (2 + delta) / (2 - delta)",
                "put delta = -alpha and +alpha into (2 + delta) / (2 - delta)"), hint))
        if not (_close(lo, ref_lo) and _close(hi, ref_hi)):
            return fail(f"your gain interval for {what} is not the disk's", tiered_hint((
                "the gains are the real values of (2 + delta) / (2 - delta)",
                "gain_low = (2 - alpha) / (2 + alpha), gain_high = its inverse"), hint))
        if _close(ph, np.radians(ref_ph)):
            return fail(f"your phase for {what} is in radians", "convert with np.degrees")
        if _close(ph, np.degrees(np.arctan(alpha / 2))):
            return fail(f"your phase for {what} is half of it", tiered_hint((
                "the phase is twice an arctangent",
                "phase = 2 atan(alpha / 2), in degrees"), hint))
        if not _close(ph, ref_ph):
            return fail(f"your phase for {what} is not the disk's", tiered_hint((
                "the disk's boundary |delta| = alpha reaches a phase of 2 atan(alpha / 2)",
                "phase_deg = np.degrees(2 * np.arctan(alpha / 2))"), hint))
    return succeed("the gain interval and the phase a disk margin guarantees.")


# ------------------------------------------------------------------ choice
#: The options of :func:`check_short_horizon_choice`: why ``p = m = 1`` with a rate
#: weight of 3 is unstable without the terminal cost and stable with it.
SHORT_HORIZON_OPTIONS: dict[str, str] = {
    "a": "The estimator poles move outside the unit circle when the horizon is short.",
    "b": "The torque limits become active at short horizons, and the linear analysis "
         "breaks down.",
    "c": "The one-sample cost barely sees a move's effect on the angles, so the "
         "cheapest plan lets the robot fall; the terminal cost adds the infinite-"
         "horizon cost-to-go, and with m = p the MPC becomes the stabilising LQR.",
    "d": "Any horizon shorter than the unstable time constant is unstable, terminal "
         "cost or not; the terminal cost only speeds up the response.",
}

_CHOICE_FEEDBACK = {
    "a": ("the estimator poles do not depend on the horizon or the weights: they are "
          "the red diamonds that never move in the pole-path figure",
          "the separation principle: which poles do p, m and the weights move?"),
    "b": ("the analysis uses the unconstrained law, with no limits at all, and still "
          "finds a pole outside the unit circle",
          "closed_loop(mpc) contains no limit: look at what the cost counts instead"),
    "d": ("the terminal cost makes p = 1 stable, so a short horizon is not unstable by "
          "itself",
          "compare the pole radius with and without terminal_cost='dare' at p = 1"),
}


def check_short_horizon_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`SHORT_HORIZON_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the right letter.
    """
    return grade_choice(
        answer, SHORT_HORIZON_OPTIONS, "c", _CHOICE_FEEDBACK, hint=hint, name="my_choice",
        first_hint="think about what the finite-horizon cost counts",
        wrong="({letter}) is not it: {why}",
        success=("a one-sample cost does not see the fall; the terminal cost restores the "
                 "infinite-horizon cost, a Lyapunov function of the loop."))


# ------------------------------------------------------------------ delay margin
def check_delay_margin(func: Callable[..., Any], hint: int = 1) -> bool:
    """Check ``func(pm_deg, w_c, dt) -> samples``, the delay margin in samples.

    Parameters
    ----------
    func : callable
        The student's function.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``radians(pm_deg) / (w_c dt)`` comes back on three loops.
    """
    for pm, wc, dt in ((22.8, 22.9, 0.05), (45.0, 2.0, 0.1), (60.0, 10.0, 0.001)):
        what = f"PM = {pm:g} deg at {wc:g} rad/s, dt = {dt:g} s"
        ok, got = call_student(func, pm, wc, dt, what="delay_margin_samples(pm_deg, w_c, dt)")
        if not ok:
            return False
        v = _scalar(got)
        if v is None:
            return fail(f"your function returned {type(got).__name__} for {what}, not one "
                        "finite number", "return a float: the delay margin in samples")
        ref = np.radians(pm) / (wc * dt)
        if _close(v, pm / (wc * dt)):
            return fail(f"your delay margin for {what} uses the phase in degrees",
                        tiered_hint(("w_c tau is a phase in radians",
                               "convert the margin with np.radians first"), hint))
        if _close(v, np.radians(pm) / wc):
            return fail(f"your delay margin for {what} is in seconds, not samples",
                        "divide by the sample time dt")
        if not _close(v, ref):
            return fail(f"your delay margin for {what} is not right", tiered_hint((
                "a delay tau lags the phase by w_c tau at the crossover",
                "tau_max = radians(pm_deg) / w_c; in samples tau_max / dt"), hint))
    return succeed("the delay margin in samples, on all three loops.")
