"""Checks for the exercises of chapter 2 (The delta robot).

* :func:`check_base_joint`: the position of arm i's actuated joint;
* :func:`check_elbow`: the positions of the three elbows for given joint angles;
* :func:`check_translation_choice`: why the platform only translates (a choice among
  :data:`TRANSLATION_OPTIONS`);
* :func:`check_sideways_choice`: a prediction of how the three joint angles change when
  the platform moves towards -y (a choice among :data:`SIDEWAYS_OPTIONS`).

The function checks are tested on the book's presets and on a modified robot, so an
answer that hard-codes one robot's numbers is caught. Each check prints ``Correct:
...`` and returns True, or prints ``Not yet: ...`` and a ``Hint: ...`` and returns
False; none raises on a wrong answer, none prints the expected value, and ``hint=2``
gives a more detailed hint than the default ``hint=1``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..kinematics import elbow_positions, sample_workspace
from ..robot import AZIMUTHS_DEG, DeltaRobot
from ._common import (
    array_or_none,
    call_student,
    close,
    fail,
    grade_choice,
    succeed,
    tiered_hint,
)

__all__ = ["SIDEWAYS_OPTIONS", "TRANSLATION_OPTIONS", "check_base_joint", "check_elbow",
           "check_sideways_choice", "check_translation_choice"]


def _robots() -> list[DeltaRobot]:
    """The robots the checks use: both presets and one with unusual radii."""
    odd = DeltaRobot().replace(base_radius=0.2, platform_radius=0.03, upper_arm=0.3,
                               name="modified robot")
    return [DeltaRobot.preset(name) for name in DeltaRobot.PRESETS] + [odd]


def _compare_mm(arr: np.ndarray | None, expected: np.ndarray, *, name: str, at: str,
                got: Any, hints: tuple[str, str], hint: int) -> bool:
    """True if ``arr`` is ``expected`` to 1e-9 m; else print what differs, not the answer."""
    text = tiered_hint(hints, hint)
    if arr is None:
        return fail(f"{name} {at} should be numbers, got a {type(got).__name__}", text)
    if arr.shape != expected.shape:
        return fail(f"{name} {at} has shape {arr.shape}, expected {expected.shape}", text)
    if not np.all(np.isfinite(arr)):
        return fail(f"{name} {at} contains NaN or inf", text)
    if close(arr, expected, atol=1e-9):
        return True
    err = np.abs(arr - expected)
    k = tuple(int(j) for j in np.unravel_index(int(np.argmax(err)), err.shape))
    with np.errstate(over="ignore"):
        size = f"{1e3 * float(err.max()):.1g} mm"
    return fail(f"{name} {at} is off by about {size} at index {k} (the check allows "
                "1e-06 mm)", text)


def _fmt(x: np.ndarray) -> str:
    return np.array2string(np.asarray(x), precision=4, suppress_small=True)


def _base_joint_diagnosis(robot: DeltaRobot, i: int, got: np.ndarray | None) -> str | None:
    """A hint naming the likely mistake, or None."""
    a_deg = AZIMUTHS_DEG[i]
    R = robot.base_radius
    if close(got, R * np.array([np.cos(a_deg), np.sin(a_deg), 0.0]), atol=1e-9):
        return ("you passed the azimuth in degrees to np.cos and np.sin, which expect "
                "radians: use np.radians(AZIMUTHS_DEG[i])")
    for j in range(3):
        if j != i and close(got, robot.base_joints[j], atol=1e-9):
            return (f"this is the joint of arm index {j}: in code the arms are numbered "
                    "i = 0, 1, 2 (the text says 1, 2, 3), and AZIMUTHS_DEG[i] belongs to "
                    "arm i")
    if close(got, robot.platform_radius * robot.arm_directions[i], atol=1e-9):
        return "you used the platform radius; the actuated joints sit on the base circle"
    if close(got, robot.arm_directions[i], atol=1e-9):
        return "this is the unit vector u_i; scale it by robot.base_radius"
    if got is not None and got.shape == (3,) and np.allclose(got[:2], robot.base_joints[i][:2]):
        return "the joints lie in the base plane z = 0"
    if close(got, -robot.base_joints[i], atol=1e-9):
        return "the sign is flipped: u_i = (cos a_i, sin a_i, 0) points from the centre out"
    return None


def check_base_joint(func: Callable[[DeltaRobot, int], Any], hint: int = 1) -> bool:
    """Check a function that returns the position of arm i's actuated joint.

    The expected answer is ``robot.base_joints[i]``: ``base_radius * u_i`` with
    ``u_i = (cos a_i, sin a_i, 0)`` and ``a_i`` the azimuth of arm ``i``
    (``AZIMUTHS_DEG = (-90, 30, 150)`` degrees).

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, i) -> array of shape (3,)`` in m, with
        ``i = 0, 1, 2``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with ``robot.base_joints`` for every arm of several
        robots (to 1e-9 m).
    """
    for robot in _robots():
        for i in range(3):
            at = f"for the robot {robot.name!r}"
            ok, got = call_student(func, robot, i, what="base_joint")
            if not ok:
                return False
            expected = robot.base_joints[i]
            if got is None:
                return fail(f"base_joint(robot, {i}) returned None {at}",
                            "end your function with return and the position, a NumPy "
                            "array of shape (3,)")
            arr = array_or_none(got)
            found = _base_joint_diagnosis(robot, i, arr)
            detail = ("u_i = (cos a_i, sin a_i, 0) with a_i = AZIMUTHS_DEG[i] in radians, "
                      "and the joint is at robot.base_radius * u_i, in m (use the robot's "
                      "attributes, not one robot's numbers)")
            hints = ((found, f"{found}; {detail}") if found else
                     ("compare with eq-delta-ui: the direction u_i, then the radius", detail))
            if not _compare_mm(arr, expected, name=f"base_joint(robot, {i})", at=at,
                               got=got, hints=hints, hint=hint):
                return False
    return succeed("your function puts each actuated joint at base_radius * u_i, for every "
                   "arm and every robot tried, the same as robot.base_joints.")


def _elbow_cases(robot: DeltaRobot) -> list[np.ndarray]:
    """Joint angles to test: home, one pose with distinct angles, workspace samples."""
    _, theta = sample_workspace(robot, 3, seed=7)
    distinct = np.radians([25.0, -10.0, 50.0])
    return [np.zeros(3), distinct, *theta]


def _elbow_diagnosis(robot: DeltaRobot, theta: np.ndarray, got: np.ndarray | None) -> str | None:
    u = robot.arm_directions
    L = robot.upper_arm
    ez = np.array([0.0, 0.0, 1.0])
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    if close(got, robot.base_joints + L * (c * u + s * ez), atol=1e-9):
        return ("the elbows go up when theta grows; in the book a positive theta swings the "
                "elbow DOWN: E_i = R u_i + L (cos theta_i u_i - sin theta_i e_z)")
    if close(got, L * (c * u - s * ez), atol=1e-9):
        return "you forgot the joint position R u_i (robot.base_joints[i]) at the start"
    if close(got, robot.base_joints + robot.forearm * (c * u - s * ez), atol=1e-9):
        return "the upper arm is robot.upper_arm (L); robot.forearm (l) is the forearm"
    if close(got, elbow_positions(robot, np.radians(theta)), atol=1e-9):
        return "theta is already in radians: do not convert it with np.radians"
    if close(got, elbow_positions(robot, theta).T, atol=1e-9):
        return "the result is transposed: row i must be the elbow of arm i"
    for shift in (1, 2):
        if close(got, np.roll(elbow_positions(robot, theta), shift, axis=0), atol=1e-9):
            return ("the rows are in the wrong order: row i must be arm i (i = 0, 1, 2), "
                    "whose azimuth is AZIMUTHS_DEG[i]")
    if close(got, robot.base_joints + L * (s * u - c * ez), atol=1e-9):
        return ("sin and cos are swapped: theta = 0 is the upper arm horizontal, pointing "
                "radially outward")
    return None


def check_elbow(func: Callable[[DeltaRobot, np.ndarray], Any], hint: int = 1) -> bool:
    """Check a function that returns the three elbow positions.

    The expected answer is :func:`deltalib.kinematics.elbow_positions`:
    ``E_i = R u_i + L (cos theta_i u_i - sin theta_i e_z)``, one row per arm.

    Parameters
    ----------
    func : callable
        The student's function ``func(robot, theta) -> array of shape (3, 3)`` in m,
        with ``theta`` of shape (3,) in rad; row ``i`` is the elbow of arm ``i``.
    hint : int, default 1
        1 for a short hint, 2 for a more detailed one.

    Returns
    -------
    bool
        True if ``func`` agrees with ``elbow_positions`` at several joint angles of
        several robots (to 1e-9 m).
    """
    for robot in _robots():
        for theta in _elbow_cases(robot):
            at = f"at theta = {_fmt(np.degrees(theta))} deg for the robot {robot.name!r}"
            ok, got = call_student(func, robot, theta.copy(), what="elbows")
            if not ok:
                return False
            if got is None:
                return fail(f"elbows(robot, theta) returned None {at}",
                            "end your function with return and a (3, 3) array")
            expected = elbow_positions(robot, theta)
            found = _elbow_diagnosis(robot, theta, array_or_none(got))
            detail = ("row i is R u_i + L (cos theta_i u_i - sin theta_i e_z), with "
                      "u_i = robot.arm_directions[i], R = robot.base_radius, "
                      "L = robot.upper_arm (the robot's attributes, not one robot's "
                      "numbers), theta in rad")
            hints = ((found, f"{found}; {detail}") if found else
                     ("compare with eq-delta-elbow, term by term", detail))
            if not _compare_mm(array_or_none(got), expected, name="elbows(robot, theta)",
                               at=at, got=got, hints=hints, hint=hint):
                return False
    return succeed("your elbows agree with deltalib.kinematics.elbow_positions for every "
                   "pose and robot tried.")


# ------------------------------------------------------------------ why it translates
#: The options of :func:`check_translation_choice`: why the platform of a delta robot
#: cannot turn.
TRANSLATION_OPTIONS: dict[str, str] = {
    "a": "The three motors are controlled so that they keep the platform level.",
    "b": "Each parallelogram keeps one edge of the platform parallel to its motor axis; "
         "three axes in three directions leave the platform no way to turn.",
    "c": "The platform is light, so gravity keeps it level.",
    "d": "The ball joints at the ends of the forearms cannot rotate.",
}

_TRANSLATION_FEEDBACK = {
    "a": ("the orientation is fixed by the mechanism whatever the motors do: three motor "
          "angles are exactly used up by the three positions x, y, z",
          "count: three motors, and how many coordinates does the platform's position "
          "already need?"),
    "c": ("gravity does not enter the kinematics at all; the platform stays level even "
          "upside down or when the robot accelerates",
          "reread the paragraph on the parallelogram in the Architecture section"),
    "d": ("ball joints do rotate freely: that is what lets the forearms swing in every "
          "direction",
          "what do the two parallel rods of each forearm do that a single rod would not?"),
}


def check_translation_choice(answer: Any, hint: int = 1) -> bool:
    """Check the choice among :data:`TRANSLATION_OPTIONS` (a letter).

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
        answer, TRANSLATION_OPTIONS, "b", _TRANSLATION_FEEDBACK, hint=hint,
        first_hint="the answer is in the mechanism, not in the control",
        success="the parallelograms keep the platform's three edges parallel to three "
                "motor axes of different directions, so the platform can only "
                "translate, whatever the motors and the loads do.",
    )


# ------------------------------------------------------------------ sideways move
#: The options of :func:`check_sideways_choice`: what the joint angles do when the
#: platform moves a little from home towards -y.
SIDEWAYS_OPTIONS: dict[str, str] = {
    "a": "All three angles grow by the same amount.",
    "b": "theta_1 decreases (elbow 1 rises); theta_2 and theta_3 increase, by equal "
         "amounts.",
    "c": "theta_1 increases (elbow 1 drops); theta_2 and theta_3 decrease, by equal "
         "amounts.",
    "d": "Only theta_1 changes: the move lies in the plane of arm 1, so arms 2 and 3 "
         "keep their angles.",
}

_SIDEWAYS_FEEDBACK = {
    "a": ("equal changes of the three angles move the platform straight up or down, "
          "not sideways",
          "by symmetry, which move of the platform keeps the three angles equal?"),
    "c": ("the signs are reversed: arm 1 points along -y, towards the move, so its "
          "platform joint comes closer to its motor",
          "a forearm of fixed length whose far end comes closer: must the elbow go up "
          "or down? Positive theta swings the elbow down"),
    "d": ("arms 2 and 3 point partly away from the move (u_2 and u_3 have a component "
          "+1/2 along y), so their platform joints move away from their motors",
          "compute u_2 . (0, -1, 0) and u_3 . (0, -1, 0): is it zero?"),
}


def check_sideways_choice(answer: Any, hint: int = 1) -> bool:
    """Check the prediction among :data:`SIDEWAYS_OPTIONS` (a letter).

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
        answer, SIDEWAYS_OPTIONS, "b", _SIDEWAYS_FEEDBACK, hint=hint,
        first_hint="arm 1 points along -y (azimuth -90 deg); where do arms 2 and 3 point?",
        success="arm 1 points towards the move, so its elbow rises; arms 2 and 3 point "
                "partly away from it, symmetrically about the y axis, so their elbows "
                "drop by the same amount. Check it with ik in the next cell.",
    )
