"""Checks for the exercises of chapter 1 (Introduction).

* :func:`check_deg_to_rad`: the warm-up that shows how an exercise works;
* :func:`check_irb360_radii`: base and platform radii of the ABB IRB 360 preset from
  the triangle sides given by Williams (2016);
* :func:`check_c_factor`: the factor 57.2958 in the paper's output matrix C.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ._common import call_student, close, compare, fail, succeed

__all__ = ["check_c_factor", "check_deg_to_rad", "check_irb360_radii"]

#: Triangle sides of the ABB IRB 360 geometry given by Williams (2016), in m.
SIDE_BASE = 0.567
SIDE_PLATFORM = 0.076

_DEG = 180.0 / math.pi


def _number(value: Any, name: str, unit: str, hint: str) -> float | None:
    """Turn a student's scalar into a float, or print why it is not one and return None."""
    if value is None:
        fail(f"{name} is None: give it a value (a number in {unit})", hint)
        return None
    if isinstance(value, (bool, np.bool_)):
        fail(f"{name} should be a number in {unit}, got the boolean {value!r}", hint)
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        fail(f"{name} should be a number in {unit}, got {value!r}", hint)
        return None
    if arr.size != 1:
        fail(f"{name} should be a single number in {unit}, got an array of shape "
             f"{arr.shape}", hint)
        return None
    x = float(arr.reshape(()))
    if not math.isfinite(x):
        fail(f"{name} is {x}, not a finite number", hint)
        return None
    return x


def check_deg_to_rad(func: Callable[[Any], Any]) -> bool:
    """Check a function that converts angles from degrees to radians.

    The warm-up exercise of chapter 1. ``func(angle_deg)`` must return the angle in
    radians, for a single number and for a NumPy array of angles.

    Parameters
    ----------
    func : callable
        The student's function ``func(angle_deg) -> angle_rad``.

    Returns
    -------
    bool
        True if ``func`` agrees with ``numpy.radians`` on every test angle.
    """
    cases: list[Any] = [90.0, -40.0, 10.0, np.array([0.0, 30.0, -20.0, 180.0])]
    for angle in cases:
        shown = np.array2string(np.asarray(angle), precision=1) if np.ndim(angle) else angle
        ok, got = call_student(func, angle, what="deg_to_rad")
        if not ok:
            return False
        expected = np.radians(angle)
        if got is None:
            return fail(f"deg_to_rad({shown}) returned None",
                        "end your function with a return statement")
        try:
            g = np.asarray(got, dtype=float)
        except (TypeError, ValueError):
            return fail(f"deg_to_rad({shown}) returned {got!r}, not a number",
                        "return a number (or an array of numbers for an array of angles)")
        if g.shape == np.shape(expected) and np.all(np.isfinite(g)):
            if np.allclose(g, angle) and np.any(np.asarray(angle) != 0):
                return fail(f"deg_to_rad({shown}) returned {shown}: the angle is unchanged",
                            "one full turn is 360 deg = 2 pi rad, so multiply by pi / 180")
            if np.allclose(g, np.degrees(angle)):
                return fail(
                    f"deg_to_rad({shown}) returned {np.array2string(g, precision=4)}, "
                    "which is the angle multiplied by 180 / pi",
                    "that converts radians to degrees; multiply by pi / 180 instead",
                )
        if not compare(got, expected, name=f"deg_to_rad({shown})", unit=" rad", atol=1e-9,
                       hint="multiply by np.pi / 180 and make it work on arrays too "
                            "(use np.pi, not math functions that accept one number only)"):
            return False
    return succeed("your function converts degrees to radians, for numbers and arrays.")


def check_irb360_radii(base_radius: Any, platform_radius: Any) -> bool:
    """Check the ABB IRB 360 preset's radii computed from its triangle sides.

    Williams (2016) describes the base and the platform as equilateral triangles of
    sides ``sB = 0.567`` m and ``sP = 0.076`` m. The motors sit at the midpoints of the
    base triangle's sides, the forearms meet the platform at its triangle's vertices.

    Parameters
    ----------
    base_radius : float
        The student's distance from the base centre to a motor axis, in m.
    platform_radius : float
        The student's distance from the platform centre to a forearm joint, in m.

    Returns
    -------
    bool
        True if both agree with ``sB * sqrt(3) / 6`` and ``sP * sqrt(3) / 3`` to 0.1 %.
    """
    hint_type = "give plain numbers in metres, e.g. base_radius = 0.567 * np.sqrt(3) / 6"
    rb = _number(base_radius, "base_radius", "m", hint_type)
    if rb is None:
        return False
    rp = _number(platform_radius, "platform_radius", "m", hint_type)
    if rp is None:
        return False
    s3 = math.sqrt(3.0)
    base_in, base_circ = SIDE_BASE * s3 / 6, SIDE_BASE * s3 / 3
    plat_in, plat_circ = SIDE_PLATFORM * s3 / 6, SIDE_PLATFORM * s3 / 3
    ok_base = close(rb, base_in, rtol=1e-3)
    ok_plat = close(rp, plat_circ, rtol=1e-3)
    if ok_base and ok_plat:
        return succeed(
            f"base_radius = {1e3 * rb:.2f} mm (the inradius of the base triangle) and "
            f"platform_radius = {1e3 * rp:.2f} mm (the circumradius of the platform "
            "triangle), as in DeltaRobot.abb_irb360()."
        )
    if close(rb, plat_circ, rtol=1e-3) and close(rp, base_in, rtol=1e-3):
        return fail("the two values are swapped: base_radius should be the larger one",
                    "the base triangle has side 0.567 m, the platform triangle 0.076 m")
    for name, got in (("base_radius", rb), ("platform_radius", rp)):
        for target in (base_in, base_circ, plat_in, plat_circ):
            if close(got, 1e3 * target, rtol=1e-3):
                return fail(f"{name} = {got:g} looks like millimetres",
                            "deltalib works in metres: divide by 1000")
    if not ok_base:
        if close(rb, base_circ, rtol=1e-3):
            why = "the circumradius (centre to a vertex) of the base triangle"
            hint = ("the motors sit at the midpoints of the base triangle's sides: you need "
                    "the distance from the centre to a side, the inradius s * sqrt(3) / 6")
        elif close(rb, SIDE_BASE / 2, rtol=1e-3):
            why = "half the side of the base triangle"
            hint = "the inradius of an equilateral triangle of side s is s * sqrt(3) / 6"
        else:
            why = "neither the inradius nor the circumradius of the base triangle"
            hint = ("draw the base triangle of side sB = 0.567 m with a motor at the middle of "
                    "each side; the radius is the distance from the centre to a side")
        return fail(f"base_radius = {rb:.6g} m is {why} (expected about "
                    f"{base_in:.4f} m)", hint)
    if close(rp, plat_in, rtol=1e-3):
        why = "the inradius (centre to a side) of the platform triangle"
        hint = ("the forearms meet the platform at the triangle's vertices: you need the "
                "distance from the centre to a vertex, the circumradius s * sqrt(3) / 3")
    elif close(rp, SIDE_PLATFORM / 2, rtol=1e-3):
        why = "half the side of the platform triangle"
        hint = "the circumradius of an equilateral triangle of side s is s * sqrt(3) / 3"
    else:
        why = "neither the inradius nor the circumradius of the platform triangle"
        hint = ("draw the platform triangle of side sP = 0.076 m with a forearm joint at each "
                "vertex; the radius is the distance from the centre to a vertex")
    return fail(f"platform_radius = {rp:.6g} m is {why} (expected about "
                f"{plat_circ:.4f} m)", hint)


def check_c_factor(factor: Any, x1_for_10deg: Any) -> bool:
    """Check what the factor 57.2958 in the paper's C matrix is, and use it.

    The second row of the paper's output matrix C (equation (15)) is
    ``[57.2958, 0, 0, 0, 0, 0]``: the second output, in degrees, is the first state, in
    radians, times that factor.

    Parameters
    ----------
    factor : float
        The student's exact expression for the factor (for example computed with
        ``numpy``), in deg/rad.
    x1_for_10deg : float
        The value of the state ``x1`` (rad) for which the second output reads 10 deg.

    Returns
    -------
    bool
        True if ``factor`` is 180/pi (to 1e-4 deg/rad, so 57.2958 passes) and
        ``x1_for_10deg`` is 10 deg in rad (to 1e-6 rad).
    """
    f = _number(factor, "factor", "deg/rad",
                "write the factor as a short expression, e.g. with np.pi")
    if f is None:
        return False
    if abs(f - _DEG) > 1e-4:
        if close(f, 1 / _DEG, rtol=1e-3):
            return fail(f"factor = {f:.6g} is pi / 180, the inverse of the printed 57.2958",
                        "the factor turns radians into degrees: one radian is how many "
                        "degrees?")
        return fail(f"factor = {f:.6g} deg/rad, but the printed value is 57.2958",
                    "a half turn is pi rad and also 180 deg; how many degrees in one "
                    "radian?")
    x = _number(x1_for_10deg, "x1_for_10deg", "rad",
                "give the state value in radians, e.g. 10 / factor")
    if x is None:
        return False
    expected = 10.0 / _DEG
    if abs(x - expected) > 1e-6:
        if close(x, 10.0 * _DEG, rtol=1e-3):
            return fail(f"x1_for_10deg = {x:.6g} is 10 times the factor",
                        "y2 = factor * x1, so x1 = y2 / factor: divide, do not multiply")
        if close(x, 10.0, rtol=1e-3):
            return fail("x1_for_10deg = 10 is the output in degrees, not the state",
                        "the state x1 is in radians: x1 = 10 / factor")
        return fail(f"x1_for_10deg = {x:.6g} rad gives y2 = {_DEG * x:.4g} deg, not 10 deg",
                    "solve y2 = factor * x1 for x1 with y2 = 10")
    return succeed(f"57.2958 is 180 / pi = {_DEG:.6f} deg per rad, and y2 = 10 deg needs "
                   f"x1 = {expected:.6f} rad. The outputs are in degrees, the states in "
                   "radians.")
