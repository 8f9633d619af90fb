"""Checks for the exercises of chapter 7 (Linearisation).

* :func:`check_operating_torque`: a function giving the torque that holds a pose, by
  virtual work;
* :func:`check_state_matrix`: the linearised state matrix ``A = [[0, I], [A_21, 0]]``
  with ``A_21 = -M^{-1} Gamma_theta``, ``Gamma_theta = dGamma/dtheta``;
* :func:`check_pole_pattern_choice`: a conceptual choice, the poles of the linear model
  at a pose where the gravity stiffness has one negative eigenvalue;
* :func:`check_error_growth`: a prediction, how much the linearisation error grows
  when the excursion is ten times larger.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer, and none
prints the expected value. ``hint=2`` gives a more detailed hint than ``hint=1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..dynamics import elbow_mass, gravity_stiffness, gravity_torque, mass_matrix, platform_mass
from ..kinematics import jacobian, sample_workspace
from ..linear import linearize
from ..robot import DeltaRobot
from ._common import (
    array_or_none,
    call_student,
    close,
    fail,
    grade_choice,
    resolve_robot,
    succeed,
    tiered_hint,
)

__all__ = [
    "POLE_PATTERN_OPTIONS",
    "check_error_growth",
    "check_operating_torque",
    "check_pole_pattern_choice",
    "check_state_matrix",
]


def _test_poses(robot: DeltaRobot) -> np.ndarray:
    return sample_workspace(robot, 40, seed=13)[1][[0, 13, 26]]


def _deg(theta: np.ndarray) -> str:
    return f"theta0 = {np.array2string(np.degrees(theta), precision=1)} deg"


def _form_problem(got: Any, shape: tuple[int, ...], name: str, at: str) -> str | None:
    """What is wrong with the form of an answer (None, not numbers, shape), or None."""
    if got is None:
        return f"{name} {at} is None: did you forget to return it?"
    g = array_or_none(got)
    if g is None:
        return f"{name} {at} should be numbers, got {type(got).__name__}"
    if g.shape != shape:
        return f"{name} {at} has shape {g.shape}, expected {shape}"
    if not np.all(np.isfinite(g)):
        return f"{name} {at} contains NaN or inf"
    return None


# ------------------------------------------------------------------ holding torque
def _torque_diagnosis(got: Any, robot: DeltaRobot, theta: np.ndarray, at: str,
                      hint: int) -> bool:
    """Compare a holding torque with Gamma(theta), naming the typical mistakes."""
    problem = _form_problem(got, (3,), "tau0", at)
    if problem:
        return fail(problem, tiered_hint((
            "return a numpy array of three torques in N m",
            "the arms' part and the platform's part are each a 3-vector"), hint))
    expected = gravity_torque(robot, theta)
    if close(got, expected, rtol=1e-6):
        return True
    g = robot.gravity
    jac = jacobian(robot, theta)
    arm = -g * (robot.upper_arm_mass * robot.upper_arm_com * robot.upper_arm
                + elbow_mass(robot) * robot.upper_arm) * np.cos(theta)
    mp = platform_mass(robot)
    if np.all(np.asarray(got, dtype=float) == 0):
        return fail(f"tau0 {at} is zero", tiered_hint((
            "gravity pulls on the arms and the platform: the motors must push back",
            "fill in both parts of the scaffold: the arms' own weight and the platform's"),
            hint))
    wrong = [
        (-expected, "has the wrong sign",
         ("the motors hold the robot up",
          "tau0 = Gamma(theta0) = dV/dtheta: with theta positive downwards the motors "
          "mostly push up, so tau0 is mostly negative")),
        (arm, "holds the arms but not the platform",
         ("the platform's weight counts too",
          "map the upward force the platform needs to the joints with J^T")),
        (mp * g * jac[2], "holds the platform but not the arms",
         ("the upper arms and elbows have weight too",
          "each arm's own weight gives a torque proportional to cos theta_i")),
        (arm + mp * g * jac[:, 2], "uses the third column of J instead of its third row",
         ("J^T f, not J f", "J^T f with f along e_z picks the z row of J")),
        (arm + robot.moving_platform_mass * g * jac[2],
         "uses a platform mass without the forearms' share",
         ("the forearms give part of their mass to the platform",
          "use the m_p of the scaffold, which includes the forearms' share")),
        (arm - mp * g * jac[2], "has the platform term with the wrong sign",
         ("the platform needs an upward force",
          "the platform's potential energy is +m_p g p_z (z up), so its torque is "
          "+m_p g dp_z/dtheta")),
        (np.degrees(expected), "looks like it was multiplied by 180/pi",
         ("torques are in N m", "keep angles in rad inside the computation")),
    ]
    for candidate, what, hints in wrong:
        if close(got, candidate, rtol=1e-6):
            return fail(f"tau0 {at} {what}", tiered_hint(hints, hint))
    if close(got, expected, rtol=1e-2):
        return fail(f"tau0 {at} is close: a mass or a length is a little off", tiered_hint((
            "compare each mass and length with the exercise's text",
            "the arm's moment is (m_u c + m_e) L; the platform mass includes the payload "
            "and the forearms' share"), hint))
    return fail(f"tau0 {at} does not hold the robot still", tiered_hint((
        "add the arms' own weight and the platform's weight mapped to the joints",
        "the arms' part has cos theta_i; the platform's part is J^T times an upward "
        "force"), hint))


def check_operating_torque(func: Any, robot: DeltaRobot | None = None,
                           hint: int = 1) -> bool:
    """Check a function giving the holding torque at a pose, ``tau0 = Gamma(theta0)``.

    ``func(robot, theta)`` must return the three torques in N m that hold the robot at
    rest at ``theta``; it is checked at a few poses of the workspace against
    :func:`deltalib.dynamics.gravity_torque` to 1e-6 relative. An array (the torques
    of one pose) does not pass: the check needs the function.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta) -> tau0``.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if the torques hold the robot still at every pose tested.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    if not callable(func):
        return fail(f"the answer should be a function of (robot, theta), got "
                    f"{type(func).__name__}",
                    tiered_hint(("torques for one pose cannot be checked at other poses",
                                 "pass my_holding_torque itself, without calling it"), hint))
    for theta in _test_poses(robot):
        ok, got = call_student(func, robot, theta.copy(), what="your torque function")
        if not ok:
            return False
        if not _torque_diagnosis(got, robot, theta, f"at {_deg(theta)}", hint):
            return False
    return succeed("your function gives the torque that holds the robot at rest, at "
                   "every pose tested: tau0 = Gamma(theta0).")


# ------------------------------------------------------------------ state matrix
def check_state_matrix(func: Callable[[DeltaRobot, np.ndarray], Any],
                       robot: DeltaRobot | None = None, hint: int = 1) -> bool:
    """Check a student's linearised state matrix ``A`` at rest.

    ``func(robot, theta0)`` must return the 6 x 6 matrix ``A = [[0, I], [A_21, 0]]`` with
    ``A_21 = -M(theta0)^{-1} Gamma_theta`` (the gravity stiffness
    ``Gamma_theta = dGamma/dtheta(theta0)`` may be computed
    by finite differences of :func:`deltalib.dynamics.gravity_torque`). It is
    compared with :func:`deltalib.linear.linearize` at a few poses, to 1e-5 relative.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta0) -> A``.
    robot : DeltaRobot or str, optional
        The robot of the notebook (default: the book's default robot).
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with ``linearize(robot, theta0).A`` at every pose.
    """
    robot = resolve_robot(robot)
    if robot is None:
        return False
    z, eye = np.zeros((3, 3)), np.eye(3)
    for theta in _test_poses(robot):
        ok, got = call_student(func, robot, theta.copy(), what="your state-matrix function")
        if not ok:
            return False
        at = f"at {_deg(theta)}"
        problem = _form_problem(got, (6, 6), "A", at)
        if problem:
            return fail(problem, tiered_hint((
                "return a numpy array of shape (6, 6)",
                "np.block([[Z, I], [K, Z]]) with 3 x 3 blocks is 6 x 6"), hint))
        expected = linearize(robot, theta).A
        if close(got, expected, rtol=1e-5):
            continue
        m = mass_matrix(robot, theta)
        dg = gravity_stiffness(robot, theta)
        minv = np.linalg.inv(m)
        if np.all(np.asarray(got, dtype=float) == 0):
            return fail(f"A {at} is all zeros", tiered_hint((
                "fill in the three TODO lines of the scaffold",
                "the top right block is the identity (d theta/dt = theta_dot) and the "
                "bottom left block is K"), hint))
        wrong = [
            (np.block([[z, eye], [minv @ dg, z]]), "has K with the wrong sign",
             ("a larger Gamma pulls the acceleration down",
              "M dthd/dt = tau - Gamma(theta): K has a minus sign")),
            (np.block([[z, eye], [-m @ dg, z]]), "multiplies by M instead of M^-1",
             ("the acceleration is the torque divided by the inertia",
              "use np.linalg.solve(M0, dGamma), which computes M0^-1 dGamma")),
            (np.block([[z, eye], [-dg @ minv, z]]), "has the product in the wrong order",
             ("matrix products do not commute", "M0^-1 goes on the left of dGamma")),
            (np.block([[z, eye], [-dg, z]]), "forgets the inverse mass matrix",
             ("divide by the inertia", "K = -M0^-1 dGamma/dtheta")),
            (np.block([[eye, z], [z, -minv @ dg]]), "has the blocks in the wrong places",
             ("the state is [theta, theta_dot]",
              "d theta/dt = theta_dot puts I in the top right block")),
            (np.block([[z, z], [-minv @ dg, z]]), "is missing the identity block",
             ("the first three rows say d theta/dt = theta_dot",
              "A[:3, 3:] is the identity")),
            (np.block([[-minv @ dg, z], [z, eye]]), "has the blocks in the wrong places",
             ("the state is [theta, theta_dot]",
              "K multiplies theta in the rows of the acceleration: bottom left")),
        ]
        for candidate, what, hints in wrong:
            if close(got, candidate, rtol=1e-5):
                return fail(f"your A {at} {what}", tiered_hint(hints, hint))
        arr = np.asarray(got, dtype=float)
        if np.allclose(arr[:3], expected[:3]) and close(arr[3:], expected[3:], rtol=1e-2):
            return fail(f"your A {at} has the right structure but K is not accurate enough "
                        "(the check allows 1e-5 of the largest entry)", tiered_hint((
                            "the finite difference of Gamma is not accurate enough",
                            "a central difference of gravity_torque with a small step is "
                            "accurate to about 1e-9"), hint))
        return fail(f"your A {at} is not the linearised state matrix", tiered_hint((
            "check the structure first, then K",
            "A = [[0, I], [K, 0]]; column j of dGamma comes from perturbing theta_j"), hint))
    return succeed("your A has the structure [[0, I], [K, 0]] and agrees with "
                   "deltalib.linear.linearize at every pose tested.")


# ------------------------------------------------------------------ pole pattern
#: The options of :func:`check_pole_pattern_choice`: the poles of the linear model
#: where dGamma/dtheta has one negative and two positive eigenvalues.
POLE_PATTERN_OPTIONS: dict[str, str] = {
    "a": "One pole in the right half-plane and five with negative real parts.",
    "b": "A real pair +s and -s, and two pairs on the imaginary axis.",
    "c": "Six poles on the imaginary axis: the model has no damping, so no pole can "
         "leave it.",
    "d": "A complex pair with positive real parts, and its mirror image in the left "
         "half-plane.",
}

_POLE_FEEDBACK = {
    "a": ("with no damping the poles come in pairs s and -s: every mode k gives "
          "s^2 = k, so a pole in the right half-plane has a twin in the left one, and "
          "the stable modes have no negative real part",
          "solve s^2 = k for k > 0 and for k < 0"),
    "c": ("no damping puts the *stable* modes on the imaginary axis; a negative "
          "stiffness gives k > 0 and s = +-sqrt(k), real",
          "K = -M0^-1 dGamma/dtheta: what is the sign of k for a negative eigenvalue "
          "of dGamma/dtheta?"),
    "d": ("M0 is symmetric positive definite and dGamma/dtheta symmetric, so K has real "
          "eigenvalues k, and s^2 = k has either two real or two imaginary roots",
          "K is similar to the symmetric matrix -M0^-1/2 dGamma M0^-1/2"),
}


def check_pole_pattern_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`POLE_PATTERN_OPTIONS` (a letter).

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
        answer, POLE_PATTERN_OPTIONS, "b", _POLE_FEEDBACK, hint=hint,
        success="each eigenvalue k of K gives s^2 = k: the negative stiffness gives "
                "k > 0 and a real pair +-sqrt(k), the two positive ones k < 0 and two "
                "undamped imaginary pairs.",
        first_hint="each eigenvalue k of K gives the poles s with s^2 = k")


# ------------------------------------------------------------------ error growth
def check_error_growth(factor: Any, hint: int = 1) -> bool:
    """Check a prediction: how many times larger the linearisation error gets when
    the excursion is ten times larger.

    The linear model neglects terms of second order in the excursion, so the error
    grows like its square: a factor of about 100 for ten times the step. Any
    prediction between 50 and 200 is accepted (the right order of magnitude).

    Parameters
    ----------
    factor : float
        The predicted ratio of the two errors.
    hint : int, optional
        1 (default) for a short hint, 2 for a detailed one.

    Returns
    -------
    bool
        True for a prediction of the right order of magnitude.
    """
    if factor is None:
        return fail("my_factor is None: commit to a number before you run the check",
                    "set my_factor = ... (a ratio, no unit)")
    arr = array_or_none(factor)
    if isinstance(factor, bool) or arr is None or arr.size != 1 \
            or not np.all(np.isfinite(arr)):
        return fail(f"my_factor should be one finite number, got {type(factor).__name__}",
                    "set my_factor to the ratio of the two errors, e.g. my_factor = 3")
    value = float(arr.reshape(()))
    if value <= 0:
        return fail("my_factor should be positive: it is a ratio of two error sizes",
                    "the larger excursion cannot have a smaller error here")
    if 50 <= value <= 200:
        return succeed("the linear model is exact to first order, so its error is of "
                       "second order: ten times the step, a hundred times the error.")
    decades = math.log10(value)
    if value < 2:
        return fail("your prediction says the error hardly grows", tiered_hint((
            "the linear model is exact only at the operating point",
            "the neglected terms grow with the excursion: to which power?"), hint))
    if 0.6 <= decades < 1.5:
        return fail("your prediction grows like the step itself, as a first-order error "
                    "would", tiered_hint((
                        "the linear model matches the first-order terms exactly",
                        "the first term it neglects is of second order in the "
                        "excursion"), hint))
    if 2.5 <= decades < 3.5:
        return fail("your prediction grows like the cube of the step", tiered_hint((
            "which is the first term of the Taylor series that the linear model drops?",
            "the linear model keeps the first-order terms; the next ones are of second "
            "order"), hint))
    return fail("your prediction is not of the right order of magnitude", tiered_hint((
        "think of a Taylor series: which terms does the linear model keep?",
        "an error of order n in the excursion grows 10^n times when the step does ten "
        "times"), hint))
