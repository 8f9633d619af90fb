"""Checks for the exercises of chapter 8 (The paper's model).

* :func:`check_transform`: a function that builds the similarity transform ``z = Pi x``
  from an output matrix C (tried on the paper's C and on other ones);
* :func:`check_implied_inertia`: a function that reads the inertia matrix off a model
  in joint coordinates (tried on the paper's model and on ours at several poses);
* :func:`check_implied_stiffness`: a function that reads the gravity stiffness
  ``Gamma_theta = -M A21`` off such a model;
* :func:`check_stiffness_choice`: what the asymmetric implied stiffness tells
  (a choice among :data:`STIFFNESS_OPTIONS`).

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False; ``hint=2`` gives a more detailed hint. None of them
raises on a wrong answer, and no message of a wrong answer prints a value that passes.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import control as ct
import numpy as np
from numpy.typing import NDArray

from .. import paper as _paper
from ..linear import linearize
from ..robot import DeltaRobot
from ._common import array_or_none, call_student, close, fail, grade_choice, succeed, tiered_hint

__all__ = [
    "STIFFNESS_OPTIONS",
    "check_implied_inertia",
    "check_implied_stiffness",
    "check_stiffness_choice",
    "check_transform",
]

_DEG = 180.0 / math.pi


# ------------------------------------------------------------------ test cases
def _other_outputs() -> list[NDArray[np.float64]]:
    """Output matrices C = (180/pi) [C1, 0] of made-up models, besides the paper's."""
    rng = np.random.default_rng(8)
    out = []
    for _ in range(2):
        c1 = rng.normal(size=(3, 3)) + 2 * np.eye(3)
        out.append(np.hstack([_DEG * c1, np.zeros((3, 3))]))
    return out


def _reference_transform(C: NDArray) -> NDArray:
    t1 = np.asarray(C, dtype=float)[:, :3] / _DEG
    return np.block([[t1, np.zeros((3, 3))], [np.zeros((3, 3)), t1]])


@lru_cache(maxsize=1)
def _models() -> tuple[tuple[str, ct.StateSpace], ...]:
    """Models in joint coordinates: the paper's, and ours at a few poses."""
    cases = [("the paper's model paper_model('joint')", _paper.paper_model("joint"))]
    for preset, pose in (("book_default", (0.0, 0.0, 0.0)),
                         ("book_default", (10.0, -5.0, 20.0)),
                         ("abb_irb360", (15.0, 5.0, -10.0))):
        robot = DeltaRobot.preset(preset)
        cases.append((f"our {preset} robot linearised at {list(pose)} deg",
                       linearize(robot, np.radians(pose))))
    return tuple(cases)


def _student_matrix(func: Any, arg: Any, shape: tuple[int, int], what: str,
                    hints: tuple[str, str], hint: Any) -> NDArray | None:
    """Call the student's function and return its result as an array, or None."""
    ok, value = call_student(func, arg, what=what)
    if not ok:
        return None
    arr = array_or_none(value)
    if arr is None or arr.shape != shape or not np.all(np.isfinite(arr)):
        got = "None" if value is None else (f"shape {arr.shape}" if arr is not None
                                            else type(value).__name__)
        fail(f"{what} should return a finite {shape[0]} x {shape[1]} array, got {got}",
             tiered_hint(hints, hint))
        return None
    return arr


def _not_a_function(value: Any, what: str, example: str) -> bool:
    return fail(f"pass the function {what} itself, not a {type(value).__name__}: "
                "the check calls it on other models too, so a fixed matrix cannot pass",
                f"define def {example}: ... return ..., then pass {what.split('(')[0]}")


# ------------------------------------------------------------------ transform
def check_transform(func: Any, hint: int = 1) -> bool:
    """Check a function that builds the transform ``z = Pi x`` from an output matrix C.

    For a model whose state ``x`` has position states ``x[:3]`` and their rates
    ``x[3:]``, and whose outputs are joint angles in degrees, ``y = C x``, the new state
    ``z = Pi x`` must be the joint angles and rates in rad and rad/s, so that
    ``C Pi^-1 = (180/pi) [I, 0]``. The check tries the function on the paper's C and on
    two made-up ones.

    Parameters
    ----------
    func : callable
        ``func(C) -> Pi``, with C of shape (3, 6) and Pi of shape (6, 6).
    hint : int, default 1
        1 says what differs; 2 says more.

    Returns
    -------
    bool
        True if ``func(C)`` equals the transform (``blockdiag(Pi1, Pi1)`` with
        ``Pi1 = (pi/180) C[:, :3]``) to a relative 1e-4 for every C tried (so 57.2958
        may stand for 180/pi).
    """
    hints = ("z holds the angles in rad: start from what C says about the angles, in "
             "degrees, and turn degrees into radians",
             "C[:, :3] x[:3] is the angles in degrees; the rates are the derivatives of "
             "the angles, so the velocity block is the same matrix as the position block")
    if not callable(func):
        return _not_a_function(func, "my_transform", "my_transform(C)")
    for k, c in enumerate([np.asarray(_paper.C, dtype=float), *_other_outputs()]):
        t = _student_matrix(func, c, (6, 6), "my_transform(C)", hints, hint)
        if t is None:
            return False
        if not close(t, _reference_transform(c), rtol=1e-4):
            where = "the paper's C" if k == 0 else "another C (a made-up model)"
            if k > 0 and close(t, _reference_transform(_paper.C), rtol=1e-4):
                return fail(f"for {where} your function returns the paper's transform: "
                            "it ignores its argument",
                            "build the transform from the C passed in, not from paper.C")
            return _diagnose_transform(t, c, where, hints, hint)
    return succeed("z = Pi x turns the state into the joint angles (rad) and rates (rad/s), "
                   "for the paper's C and for others; C Pi^-1 = (180/pi) [I, 0]. For the "
                   "paper, row 2 of Pi1 is e1: its x1 is the second joint angle.")


def _diagnose_transform(t: NDArray, c: NDArray, where: str, hints: tuple[str, str],
                        hint: Any) -> bool:
    ref = _reference_transform(c)
    c1 = c[:, :3]
    at = f" (for {where})"
    if close(t, ref * _DEG, rtol=1e-4):
        return fail(f"Pi is too large by the number of degrees in a radian{at}: with it the "
                    "new state is the joint angles in degrees",
                    tiered_hint(("z is in rad and rad/s", "C gives degrees: divide by "
                                 "180/pi"), hint))
    if abs(np.linalg.det(t)) > 1e-12 and close(np.linalg.inv(t), ref, rtol=1e-4):
        return fail(f"your matrix is the inverse of the transform{at}: it gives x = Pi z, "
                    "not z = Pi x", tiered_hint(hints, hint))
    if np.abs(t[:3, 3:]).max() > 1e-12 or np.abs(t[3:, :3]).max() > 1e-12:
        return fail(f"Pi mixes positions and velocities{at}: its off-diagonal 3 x 3 blocks "
                    "are not zero", tiered_hint(("a change of the position coordinates "
                                                 "does not involve the rates",
                                                 "Pi is block diagonal"), hint))
    if close(t[:3, :3], ref[:3, :3], rtol=1e-4):
        return fail(f"the position block Pi[:3, :3] is right, but the velocity block "
                    f"Pi[3:, 3:] is not{at}",
                    tiered_hint(("what are the last three states of the model?",
                                 "the last three states are the derivatives of the first "
                                 "three (A[:3, 3:] = I), so the rates transform with the same "
                                 "matrix"), hint))
    if close(t[:3, :3], c1.T / _DEG, rtol=1e-4):
        return fail(f"Pi[:3, :3] is transposed{at}",
                    tiered_hint(("row i of the position block must give joint angle i",
                                 "row i of C gives output i, the angle of joint i: no "
                                 "transpose"), hint))
    if abs(np.linalg.det(t)) < 1e-12:
        return fail(f"Pi is singular{at}: a change of coordinates must be invertible",
                    tiered_hint(hints, hint))
    cz = np.round(c1 @ np.linalg.inv(t[:3, :3]), 3)
    return fail(f"with your position block Pi1 = Pi[:3, :3]{at}, C[:, :3] Pi1^-1 is\n{cz}\n"
                "instead of 180/pi times the identity", tiered_hint(hints, hint))


# ------------------------------------------------------------------ inertia
def check_implied_inertia(func: Any, hint: int = 1) -> bool:
    """Check a function that reads the implied inertia matrix off a linear model.

    For ``theta_ddot = A21 theta + B2 tau`` (the lower rows of ``A`` and ``B`` of a
    model in joint coordinates) and ``M theta_ddot + ... = tau``, ``B2 = M^-1``, so
    ``M = B2^-1`` (kg m^2 if the torques are in N m). The check tries the function on
    the paper's model and on ours at several poses.

    Parameters
    ----------
    func : callable
        ``func(sys) -> M`` for a ``control.StateSpace`` ``sys`` in joint coordinates.
    hint : int, default 1
        1 says what differs; 2 says more.

    Returns
    -------
    bool
        True if ``func(sys)`` equals ``deltalib.paper.mechanical_blocks(sys).M`` to a
        relative 1e-4 for every model tried.
    """
    hints = ("which block of B maps the torques to the accelerations, and how is it "
             "related to M?",
             "the lower three rows of B give theta_ddot per torque: that block is M^-1")
    if not callable(func):
        return _not_a_function(func, "my_implied_inertia", "my_implied_inertia(sys)")
    for name, sys in _models():
        m = _student_matrix(func, sys, (3, 3), "my_implied_inertia(sys)", hints, hint)
        if m is None:
            return False
        ref = _paper.mechanical_blocks(sys).M
        if close(m, ref, rtol=1e-4):
            continue
        b2 = np.asarray(sys.B, dtype=float)[3:]
        at = f" (for {name})"
        if close(m, b2, rtol=1e-4):
            return fail(f"your M is the block B2 itself{at}, which is M^-1 (accelerations "
                        "per torque)", tiered_hint(("M is torque per acceleration",
                                                    "invert the block"), hint))
        if close(m, ref.T, rtol=1e-4) and not close(ref, ref.T, rtol=1e-4):
            return fail(f"your M is the transpose of the implied inertia{at}",
                        tiered_hint(hints, hint))
        if close(m, -ref, rtol=1e-4):
            return fail(f"your M has the wrong sign{at}: an inertia matrix is positive "
                        "definite", tiered_hint(hints, hint))
        b_up = np.asarray(sys.B, dtype=float)[:3]
        if np.abs(b_up).max() < 1e-12 and np.abs(m).max() < 1e-12:
            return fail(f"your M is zero{at}: the upper rows of B are zero in joint "
                        "coordinates (torques do not change the angles directly)",
                        tiered_hint(hints, hint))
        return fail(f"your M is not the inverse of the lower block B2 of B{at}: M @ B2 "
                    f"should be the identity, yours gives\n{np.round(m @ b2, 3)}",
                    tiered_hint(hints, hint))
    ref = _paper.implied_inertia()
    return succeed("M = B2^-1, for the paper's model and for ours. The paper's is symmetric "
                   f"to {100 * _paper.relative_asymmetry(ref):.2f} % of its largest entry "
                   "and positive definite, as an inertia matrix should be.")


# ------------------------------------------------------------------ stiffness
def check_implied_stiffness(func: Any, hint: int = 1) -> bool:
    """Check a function that reads the gravity stiffness off a linear model.

    With ``theta_ddot = A21 theta + B2 tau`` and ``M = B2^-1``, the linearisation at rest
    of ``M theta_ddot + P theta_dot + Gamma(theta) = tau`` gives
    ``Gamma_theta = dGamma/dtheta = -M A21`` (N m/rad).

    Parameters
    ----------
    func : callable
        ``func(sys) -> Gamma_theta`` for a ``control.StateSpace`` in joint coordinates.
    hint : int, default 1
        1 says what differs; 2 says more.

    Returns
    -------
    bool
        True if ``func(sys)`` equals ``deltalib.paper.mechanical_blocks(sys).G`` to a
        relative 1e-4 for the paper's model and ours at several poses.
    """
    hints = ("write the linearised equation M theta_ddot + Gamma_theta theta = tau and "
             "compare it with theta_ddot = A21 theta + B2 tau",
             "multiply theta_ddot = A21 theta + B2 tau by M = B2^-1 from the left and move "
             "the theta term to the left-hand side")
    if not callable(func):
        return _not_a_function(func, "my_implied_stiffness", "my_implied_stiffness(sys)")
    for name, sys in _models():
        g = _student_matrix(func, sys, (3, 3), "my_implied_stiffness(sys)", hints, hint)
        if g is None:
            return False
        blocks = _paper.mechanical_blocks(sys)
        if close(g, blocks.G, rtol=1e-4):
            continue
        at = f" (for {name})"
        m, a21 = blocks.M, blocks.K
        if close(g, -blocks.G, rtol=1e-4):
            return fail(f"the sign is wrong{at}: with your matrix a pose that falls would "
                        "look stiff",
                        tiered_hint(("on which side of the equation does the gravity term "
                                     "sit?", hints[1]), hint))
        if close(g, -a21 @ m, rtol=1e-4) or close(g, a21 @ m, rtol=1e-4):
            return fail(f"the factors are in the wrong order{at}",
                        tiered_hint(("matrix products do not commute: which side does M "
                                     "multiply from?", hints[1]), hint))
        if close(g, a21, rtol=1e-4) or close(g, -a21, rtol=1e-4):
            return fail(f"your matrix is (plus or minus) the block A21 itself{at}, an "
                        "acceleration per angle (1/s^2), not a torque per angle",
                        tiered_hint(("multiply by the inertia", hints[1]), hint))
        if close(g, -np.linalg.solve(m, a21), rtol=1e-4) or close(g, -(np.asarray(
                sys.B, dtype=float)[3:] @ a21), rtol=1e-4):
            return fail(f"your matrix uses M^-1 where M belongs{at}",
                        tiered_hint(("M is the inverse of the lower block of B", hints[1]),
                                    hint))
        return fail(f"your matrix is not -M A21{at}", tiered_hint(hints, hint))
    g = _paper.implied_stiffness()
    return succeed("Gamma_theta = -M A21, for the paper's model and for ours. Ours is "
                   "symmetric, as the Hessian of a potential energy must be; the paper's is "
                   f"{_paper.relative_asymmetry(g):.0%} asymmetric.")


# ------------------------------------------------------------------ conceptual
STIFFNESS_OPTIONS: dict[str, str] = {
    "a": "The printed digits are rounded: with the exact numbers the implied stiffness "
         "would be symmetric.",
    "b": "The paper's robot is not symmetric (its arms differ), so its stiffness "
         "need not be symmetric either.",
    "c": "The printed A cannot be the linearisation at rest of a conservative system "
         "M theta_ddot + P theta_dot + Gamma(theta) = tau, whatever the robot.",
    "d": "The transform Pi is wrong: in the right joint coordinates the implied "
         "stiffness would be symmetric.",
}

_STIFFNESS_FEEDBACK = {
    "a": ("the rounding study perturbs every printed entry within half a unit of its last "
          "digit, and the asymmetry never comes anywhere near zero",
          "compare the range of the stiffness's asymmetry under rounding with the "
          "inertia's"),
    "b": ("the stiffness is the Hessian of the potential energy V(theta), and a Hessian is "
          "symmetric whatever the geometry; the implied inertia is even three-fold "
          "symmetric",
          "what is Gamma in terms of the potential energy, and what is its derivative?"),
    "d": ("a change of coordinates turns a symmetric stiffness into a symmetric one "
          "(Pi1^T Gamma_theta Pi1), and with this Pi the implied inertia does come out "
          "symmetric, while in the paper's coordinates it does not",
          "which test of the chapter tells the right transform from a wrong one?"),
}


def check_stiffness_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`STIFFNESS_OPTIONS` (a letter).

    Parameters
    ----------
    answer : str
        ``"a"``, ``"b"``, ``"c"`` or ``"d"`` (case and spaces ignored).
    hint : int, default 1
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for the option that matches the chapter's conclusion.
    """
    return grade_choice(
        answer, STIFFNESS_OPTIONS, "c", _STIFFNESS_FEEDBACK, hint=hint,
        success="a linearisation at rest of M theta_ddot + P theta_dot + Gamma = tau has "
                "the stiffness dGamma/dtheta, the Hessian of V, which is symmetric in any "
                "coordinates. The printed A breaks that by far more than rounding allows, "
                "so it is not such a linearisation (a pose not held at rest, numerical "
                "differentiation or a misprint would explain it).",
        first_hint="reread the section on the implied stiffness and the rounding study")
