"""Checks for the exercises of chapter 1 (Introduction).

* :func:`check_deg_to_rad`: the warm-up that shows how an exercise works;
* :func:`check_irb360_radii`: a function that turns the triangle sides of a delta
  robot's base and platform (as Williams (2016) gives them for an IRB 360-sized robot)
  into the book's ``base_radius`` and ``platform_radius``, tried on several triangles;
* :func:`check_c_factor`: the exact value of the factor 57.2958 in the paper's output
  matrix C, and a function that inverts that output row;
* :func:`check_receding_choice`: what the MPC does at every sample (a choice among
  :data:`RECEDING_OPTIONS`, feedback on each wrong option).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, none prints
the expected value, and ``hint=2`` gives a more detailed hint than the default
``hint=1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ._common import call_student, fail, grade_choice, miss_text, succeed, tiered_hint

__all__ = ["RECEDING_OPTIONS", "check_c_factor", "check_deg_to_rad", "check_irb360_radii",
           "check_receding_choice"]

#: Triangle sides of the IRB 360-sized geometry given by Williams (2016), in m.
SIDE_BASE = 0.567
SIDE_PLATFORM = 0.076

_DEG = 180.0 / math.pi


def _number(value: Any) -> float | None:
    """One finite float, or None (also for booleans, functions and arrays)."""
    if value is None or isinstance(value, (bool, np.bool_)) or callable(value):
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.size != 1:
        return None
    x = float(arr.reshape(()))
    return x if math.isfinite(x) else None


def _kind(value: Any) -> str:
    """What a wrong answer is, without its numbers."""
    shape = getattr(np.asarray(value, dtype=object), "shape", ()) if isinstance(
        value, (list, tuple, np.ndarray)) else ()
    return f"a {type(value).__name__}" + (f" of shape {shape}" if shape else "")


def check_deg_to_rad(func: Callable[[Any], Any], hint: int = 1) -> bool:
    """Check a function that converts angles from degrees to radians.

    The warm-up exercise of chapter 1. ``func(angle_deg)`` must return the angle in
    radians, for a single number and for a NumPy array of angles.

    Parameters
    ----------
    func : callable
        The student's function ``func(angle_deg) -> angle_rad``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with ``numpy.radians`` on every test angle.
    """
    cases: list[Any] = [90.0, -40.0, 10.0, np.array([0.0, 30.0, -20.0, 180.0])]
    for angle in cases:
        shown = "an array of angles" if np.ndim(angle) else f"{angle:g}"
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
            return fail(f"deg_to_rad({shown}) returned {_kind(got)}, not a number",
                        "return a number (or an array of numbers for an array of angles)")
        if g.shape != np.shape(expected):
            return fail(f"deg_to_rad({shown}) returned shape {g.shape}, expected "
                        f"{np.shape(expected)}", tiered_hint((
                            "one angle in, one angle out; an array in, an array out",
                            "NumPy arithmetic works element by element: avoid math "
                            "functions, which accept one number only"), hint))
        if not np.all(np.isfinite(g)):
            return fail(f"deg_to_rad({shown}) returned NaN or inf",
                        "multiplying by a constant keeps every angle finite")
        if np.allclose(g, angle) and np.any(np.asarray(angle) != 0):
            return fail(f"deg_to_rad({shown}) returned the angle unchanged", tiered_hint((
                "one full turn is 360 deg, and also 2 pi rad",
                "so one degree is how many radians? NumPy's np.pi is pi, and its "
                "arithmetic works on arrays element by element"), hint))
        if np.allclose(g, np.degrees(angle)):
            return fail(f"deg_to_rad({shown}) multiplies by 180 / pi", tiered_hint((
                "that converts radians to degrees", "multiply by pi / 180 instead"), hint))
        if not np.allclose(g, expected, rtol=1e-9, atol=1e-12):
            k = int(np.argmax(np.abs(np.ravel(g) - np.ravel(expected))))
            miss = miss_text(np.ravel(g)[k], np.ravel(expected)[k], rtol=1e-9)
            return fail(f"deg_to_rad({shown}) is {miss}", tiered_hint((
                "use the exact factor", "write pi as np.pi, not as 3.14"), hint))
    return succeed("your function converts degrees to radians, for numbers and arrays.")


#: The triangles (side of the base, side of the platform), m, the radii check uses.
_TRIANGLES = ((SIDE_BASE, SIDE_PLATFORM), (0.40, 0.10), (1.0, 0.25), (0.30, 0.06))


def _radii_mistake(rb: float, rp: float, sb: float, sp: float, hint: int) -> str | None:
    """A message naming the likely mistake, or None."""
    s3 = math.sqrt(3.0)
    base_in, base_circ, plat_in, plat_circ = sb * s3 / 6, sb * s3 / 3, sp * s3 / 6, sp * s3 / 3
    near = math.isclose
    if near(rb, base_in, rel_tol=1e-2) and near(rp, plat_circ, rel_tol=1e-2):
        return None  # close: the caller says by how much
    if near(rb, plat_circ, rel_tol=1e-6) and near(rp, base_in, rel_tol=1e-6):
        return "the two radii are swapped: return (base_radius, platform_radius)"
    if near(rb, 1e3 * base_in, rel_tol=1e-6) or near(rp, 1e3 * plat_circ, rel_tol=1e-6):
        return "your radii look like millimetres: deltalib works in metres"
    parts = []
    if not near(rb, base_in, rel_tol=1e-6):
        if near(rb, base_circ, rel_tol=1e-6):
            parts.append(tiered_hint((
                "your base radius is the distance from the centre to a vertex",
                "the motors sit at the midpoints of the base triangle's sides: you need the "
                "distance from the centre to a side"), hint))
        elif near(rb, sb / 2, rel_tol=1e-6):
            parts.append("your base radius is half the side of the base triangle")
        else:
            parts.append("your base radius is neither the distance from the centre to a "
                         "side nor to a vertex")
    if not near(rp, plat_circ, rel_tol=1e-6):
        if near(rp, plat_in, rel_tol=1e-6):
            parts.append(tiered_hint((
                "your platform radius is the distance from the centre to a side",
                "the forearms meet the platform at its triangle's vertices: you need the "
                "distance from the centre to a vertex"), hint))
        elif near(rp, sp / 2, rel_tol=1e-6):
            parts.append("your platform radius is half the side of the platform triangle")
        else:
            parts.append("your platform radius is neither the distance from the centre to "
                         "a side nor to a vertex")
    return "; ".join(parts) if parts else None


def check_irb360_radii(func: Callable[[float, float], Any], hint: int = 1) -> bool:
    """Check a function that turns triangle sides into the book's two radii.

    A delta robot described like the IRB 360-sized robot of Williams (2016) has an
    equilateral base triangle of side ``sB`` with a motor at the midpoint of each
    side, and an equilateral platform triangle of side ``sP`` with a forearm joint at
    each vertex. ``func(sB, sP)`` must return ``(base_radius, platform_radius)`` in m:
    the inradius ``sB sqrt(3) / 6`` and the circumradius ``sP sqrt(3) / 3``. It is
    tried on Williams' sides and on three other pairs, so numbers typed in for one
    robot do not pass.

    Parameters
    ----------
    func : callable
        The student's function ``radii_from_sides(side_base, side_platform)``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if both radii agree to a relative 1e-6 on every pair of sides.
    """
    first: tuple[float, float] | None = None
    for sb, sp in _TRIANGLES:
        what = f"radii_from_sides({sb:g}, {sp:g})"
        ok, got = call_student(func, sb, sp, what="radii_from_sides")
        if not ok:
            return False
        try:
            rb_raw, rp_raw = got
        except (TypeError, ValueError):
            return fail(f"{what} returned {_kind(got)}, not two numbers",
                        "return base_radius, platform_radius (a tuple of two numbers in m)")
        rb, rp = _number(rb_raw), _number(rp_raw)
        if rb is None or rp is None:
            return fail(f"{what} should return two finite numbers in m",
                        "return base_radius, platform_radius, each a float")
        s3 = math.sqrt(3.0)
        ok_b = math.isclose(rb, sb * s3 / 6, rel_tol=1e-6)
        ok_p = math.isclose(rp, sp * s3 / 3, rel_tol=1e-6)
        if ok_b and ok_p:
            first = first or (rb, rp)
            continue
        if first is not None and math.isclose(rb, first[0]) and math.isclose(rp, first[1]):
            return fail(f"{what} returned the same radii as for Williams' sides",
                        tiered_hint(("your radii must change with the sides",
                                     "compute them from side_base and side_platform, not "
                                     "from typed-in numbers"), hint))
        mistake = _radii_mistake(rb, rp, sb, sp, hint)
        if mistake is None:  # close but not within the tolerance
            bad, exp = (rb, sb * s3 / 6) if not ok_b else (rp, sp * s3 / 3)
            name = "base_radius" if not ok_b else "platform_radius"
            mistake = f"your {name} is {miss_text(bad, exp, rtol=1e-6)}"
        return fail(f"{what}: {mistake}", tiered_hint((
            "draw the triangle with the motors (or joints) where the text puts them",
            "in an equilateral triangle of side s the height is s sqrt(3) / 2, and the "
            "centre is one third of the height from each side"), hint))
    return succeed("your function gives the distance from the centre to a side of the base "
                   "triangle (the motors) and to a vertex of the platform triangle (the "
                   "forearm joints), for every pair of sides tried, as in "
                   "DeltaRobot.abb_irb360().")


def check_c_factor(factor: Any, x1_for: Callable[[Any], Any], hint: int = 1) -> bool:
    """Check the exact factor of the paper's C matrix and a function that inverts it.

    The second row of the paper's output matrix C (equation (15)) is
    ``[57.2958, 0, 0, 0, 0, 0]``: the second output, in degrees, is the first state, in
    radians, times that factor.

    Parameters
    ----------
    factor : float
        The student's exact expression for the factor, in deg/rad. The printed
        57.2958 is a rounding and does not pass: the check asks for 180 / pi to a
        relative 1e-12.
    x1_for : callable
        The student's function ``x1_for(y2_deg) -> x1`` (rad): the state for which the
        second output reads ``y2_deg``; tried on several readings.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if both are right.
    """
    f = _number(factor)
    if f is None:
        return fail(f"factor should be one finite number in deg/rad, got {_kind(factor)}",
                    "write the factor as a short expression, e.g. with np.pi")
    if not math.isclose(f, _DEG, rel_tol=1e-12):
        if math.isclose(f, 1 / _DEG, rel_tol=1e-3):
            return fail("factor is the inverse of the printed value", tiered_hint((
                "the factor turns radians into degrees",
                "one radian is how many degrees?"), hint))
        if math.isclose(f, _DEG, rel_tol=1e-5):
            return fail("factor is the printed value, rounded to six digits",
                        tiered_hint(("give the exact expression it rounds",
                                     "a half turn is pi rad and also 180 deg"), hint))
        return fail("factor is not the number printed in C", tiered_hint((
            "a half turn is pi rad and also 180 deg",
            "how many degrees in one radian? Write it with np.pi"), hint))
    readings = (10.0, -20.0, 0.5)
    for y2 in readings:
        ok, got = call_student(x1_for, y2, what="x1_for")
        if not ok:
            return False
        x = _number(got)
        if x is None:
            return fail(f"x1_for({y2:g}) should return one finite number (rad), got "
                        f"{_kind(got)}", "return the state x1 in rad")
        expected = y2 / _DEG
        if math.isclose(x, expected, rel_tol=1e-9):
            continue
        if math.isclose(x, y2 * _DEG, rel_tol=1e-6):
            return fail(f"x1_for({y2:g}) multiplies the reading by the factor",
                        tiered_hint(("y2 = factor * x1: solve for x1",
                                     "divide by the factor, do not multiply"), hint))
        if math.isclose(x, y2, rel_tol=1e-9):
            return fail(f"x1_for({y2:g}) returns the reading itself, in degrees",
                        tiered_hint(("the state x1 is in radians",
                                     "x1 = y2 / factor"), hint))
        if math.isclose(x, 10.0 / _DEG, rel_tol=1e-9):
            return fail(f"x1_for({y2:g}) gives the state for 10 deg, whatever the reading",
                        "use the argument y2_deg")
        return fail(f"x1_for({y2:g}) is {miss_text(x, expected, rtol=1e-9)}",
                    tiered_hint(("solve y2 = factor * x1 for x1",
                                 "x1 = y2 / factor, with the exact factor"), hint))
    return succeed("57.2958 is 180 / pi, the degrees in one radian, so y2 is the first "
                   "state in degrees, and your function inverts it. The outputs are in "
                   "degrees, the states in radians.")


#: The options of :func:`check_receding_choice`: what the paper's MPC does at every
#: sample k.
RECEDING_OPTIONS: dict[str, str] = {
    "a": "It applies the next move of the plan it computed at the first sample; it "
         "plans only once.",
    "b": "It plans the moves over the horizon again from the new measurement, applies "
         "the first move only, and discards the rest.",
    "c": "It applies the average of the moves it planned, to smooth the torques.",
    "d": "It applies the whole planned sequence of moves before it measures again.",
}

_RECEDING_FEEDBACK = {
    "a": ("a plan made once never learns what the disturbance did: that is open-loop "
          "control, not feedback",
          "where does the new measurement y(k) enter if the plan is never recomputed?"),
    "c": ("the average of the plan is not optimal for any cost the MPC minimises, and "
          "nothing in the loop figure averages",
          "read the loop of the figure again: what goes from the MPC to the robot?"),
    "d": ("applying the whole plan before measuring again ignores every disturbance "
          "over the horizon",
          "the loop closes once per sample k: how many moves can the robot receive "
          "before the next measurement?"),
}


def check_receding_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`RECEDING_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True for the right letter.
    """
    return grade_choice(
        answer, RECEDING_OPTIONS, "b", _RECEDING_FEEDBACK, hint=hint,
        first_hint="reread the paragraph on the controller and its loop figure",
        success="the receding horizon: plan, apply the first move, measure, plan again. "
                "The new measurement at every sample is what makes the MPC a feedback "
                "controller.",
    )
