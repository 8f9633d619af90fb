"""Checks for the exercises of chapter 8 (The paper's model).

* :func:`check_transform`: the similarity transform ``z = T x`` from the paper's state
  to the joint angles and rates, read off the published C;
* :func:`check_implied_inertia`: the inertia matrix the published B implies.

Each check prints ``Correct: ...`` and returns True, or prints ``Not yet: ...`` and a
``Hint: ...`` and returns False. None of them raises on a wrong answer.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import paper as _paper
from ._common import as_array, close, fail, succeed

__all__ = ["check_implied_inertia", "check_transform"]

_DEG = 180.0 / math.pi


def check_transform(T: Any) -> bool:
    """Check the 6 x 6 matrix that turns the paper's state into joint angles and rates.

    With ``z = T @ x`` the new state must be ``[theta1, theta2, theta3, theta1_dot,
    theta2_dot, theta3_dot]`` in rad and rad/s, so that the transformed model has
    ``C_z = C T^-1 = (180/pi) [I, 0]`` and keeps ``A_z = [[0, I], [K, 0]]``.

    Parameters
    ----------
    T : array_like, shape (6, 6)
        The student's transform (``z = T x``).

    Returns
    -------
    bool
        True if ``T`` equals :func:`deltalib.paper.joint_coordinate_transform` to a
        relative 1e-4 (so 57.2958 may stand for 180/pi).
    """
    hint = ("z = T x with T = blockdiag(C1, C1) * pi / 180, where C1 = C[:, :3] is the "
            "left 3 x 3 block of the paper's C")
    t = as_array(T, "T", (6, 6), hint)
    if t is None:
        return False
    ref = _paper.joint_coordinate_transform()
    c1 = _paper.C[:, :3]
    if close(t, ref, rtol=1e-4):
        return succeed("z = T x turns the paper's state into the joint angles (rad) and "
                       "rates (rad/s); C T^-1 = (180/pi) [I, 0]. Note T[1] = e1: the paper's "
                       "x1 is the second joint angle.")
    if close(t, ref * _DEG, rtol=1e-4):
        return fail("T is 180/pi (57.3) times too large: with blockdiag(C1, C1) the new "
                    "state is the joint angles in degrees",
                    "C gives degrees; divide C1 by 180/pi so that z is in rad and rad/s")
    if np.linalg.matrix_rank(t) == 6 and close(np.linalg.inv(t), ref, rtol=1e-4):
        return fail("T is the inverse of the transform: it gives x = T z, not z = T x",
                    "the joint angles are theta = (pi/180) C1 x_pos: that matrix maps x to z")
    if close(t[:3, :3], ref[:3, :3], rtol=1e-4) and not close(t[3:, 3:], ref[3:, 3:], rtol=1e-4):
        return fail("the position block T[:3, :3] is right, but the velocity block "
                    "T[3:, 3:] is not",
                    "the last three states are the derivatives of the first three "
                    "(A[:3, 3:] = I), so the rates transform with the same matrix")
    if close(t[:3, :3], c1.T / _DEG, rtol=1e-4):
        return fail("T[:3, :3] is the transpose of C1 * pi / 180",
                    "row i of C1 gives joint angle i: theta = (pi/180) C1 x_pos, no transpose")
    if np.abs(t[:3, 3:]).max() > 1e-12 or np.abs(t[3:, :3]).max() > 1e-12:
        return fail("T mixes positions and velocities: its off-diagonal 3 x 3 blocks are "
                    "not zero", "T is block diagonal: blockdiag(T1, T1)")
    if abs(np.linalg.det(t)) < 1e-12:
        return fail("T is singular: a change of coordinates must be invertible", hint)
    cz = np.round(c1 @ np.linalg.inv(t[:3, :3]), 4)
    if not close(t[:3, :3], ref[:3, :3], rtol=1e-4):
        return fail("with your position block T1 = T[:3, :3], C1 T1^-1 is\n"
                    f"{cz}\ninstead of (180/pi) I = 57.2958 I",
                    hint)
    return fail("the position block is right but T is not blockdiag(T1, T1)", hint)


def check_implied_inertia(M: Any) -> bool:
    """Check the inertia matrix implied by the published model.

    In joint coordinates ``theta_ddot = K theta + B_z tau`` with ``B_z`` the lower
    3 x 3 block of ``paper_model("joint").B``; for ``M theta_ddot + ... = tau`` that
    block is ``M^-1``, so ``M = B_z^-1`` (kg m^2, if the torques are in N m).

    Parameters
    ----------
    M : array_like, shape (3, 3)
        The student's implied inertia matrix in kg m^2.

    Returns
    -------
    bool
        True if ``M`` equals :func:`deltalib.paper.implied_inertia` to a relative 1e-4.
    """
    hint = ("take the lower 3 x 3 block of paper_model('joint').B (rows 3 to 5) and invert "
            "it with np.linalg.inv")
    m = as_array(M, "M", (3, 3), hint)
    if m is None:
        return False
    ref = _paper.implied_inertia()
    joint = _paper.paper_model("joint")
    bz = np.asarray(joint.B)[3:]
    b0 = _paper.B[3:]
    if close(m, ref, rtol=1e-4):
        return succeed(f"M = B_z^-1 has diagonal {np.diag(ref).round(4)} kg m^2 and is "
                       f"symmetric to {100 * _paper.relative_asymmetry(ref):.2f} % of its "
                       "largest entry, as an inertia matrix should be.")
    if close(m, bz, rtol=1e-4):
        return fail("M is B_z itself, which is M^-1 (accelerations per torque)",
                    "invert the block: np.linalg.inv(B_z)")
    if close(m, np.linalg.inv(b0), rtol=1e-4):
        return fail("M is the inverse of the printed B block, in the paper's coordinates: "
                    f"it is far from symmetric ({_paper.relative_asymmetry(m):.0%})",
                    "use the model in joint coordinates, paper_model('joint'), whose inputs "
                    "and states are conjugate (torque and angle of the same joint)")
    if close(m, b0, rtol=1e-4):
        return fail("M is the printed B block, in the paper's coordinates and not inverted",
                    "transform to joint coordinates (paper_model('joint')) and invert the "
                    "lower block of B")
    if close(m, ref.T, rtol=1e-4):
        return fail("M is the transpose of the implied inertia", hint)
    if close(m, -ref, rtol=1e-4):
        return fail("M has the wrong sign: an inertia matrix is positive definite", hint)
    return fail("M is not the inverse of the lower block B_z of B: M @ B_z should be the "
                f"identity, yours gives\n{np.round(m @ bz, 4)}", hint)
