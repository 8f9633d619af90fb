"""The paper's published model, verbatim, and what it implies.

"Delta robot joints control-based linear MPC controller", section 2.4, equation (15):
the linearised model as printed, with states ``X``, inputs ``U`` (joint torques) and
outputs ``Y`` (joint angles in degrees).

The paper says that ``X = [phi1, phi2, phi3, phi1_dot, phi2_dot, phi3_dot]`` and
``Y = [phi1, phi2, phi3]``, but its ``C`` is not ``[I 0]``. Since
``A = [[0, I], [A_21, 0]]``, the last three states are the time derivatives of the first
three, and ``C = [C1, 0]`` gives the joint angles in degrees as a linear combination
``C1 @ x[:3]`` of the first three states. The published state is therefore the joint
angles in some other (linear) coordinates. This module undoes that change of
coordinates (:func:`joint_coordinate_transform`, ``paper_model(coordinates="joint")``)
and reads off the inertia and gravity stiffness that the published numbers imply
(:func:`mechanical_blocks`, :func:`implied_inertia`, :func:`implied_stiffness`).
``A~_21`` and ``B~_2`` (the book's tilde A_21, tilde B_2) are the lower blocks of ``A``
and ``B`` as printed, in the paper's coordinates; ``Pi`` and ``Pi_1`` the change to
joint coordinates.

Units: the paper gives none. We take the torques in N m and the states in rad and
rad/s (the factor 57.2958 = 180/pi in ``C`` turns radians into degrees), so the implied
inertia is in kg m^2 and the stiffness in N m/rad.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "A",
    "B",
    "C",
    "COORDINATES",
    "D",
    "MechanicalBlocks",
    "RoundingStudy",
    "implied_inertia",
    "implied_stiffness",
    "joint_coordinate_transform",
    "mechanical_blocks",
    "paper_model",
    "printed_resolution",
    "relative_asymmetry",
    "rounding_study",
]

#: The paper's A matrix, equation (15), exactly as printed.
A = np.array([
    [0, 0, 0, 1, 0, 0],
    [0, 0, 0, 0, 1, 0],
    [0, 0, 0, 0, 0, 1],
    [0.66, -4.64, 10.55, 0, 0, 0],
    [0.17, -2.50, 0.82, 0, 0, 0],
    [3.05, -4.95, 9.15, 0, 0, 0],
])

#: The paper's B matrix, equation (15), exactly as printed.
B = np.array([
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0],
    [-0.81, 15.58, -0.81],
    [-3.70, 3.20, 6.90],
    [-8.68, 4.51, -4.015],
])

#: The paper's C matrix, equation (15), exactly as printed (outputs in degrees).
C = np.array([
    [30.9897, -40.9965, -88.2854, 0, 0, 0],
    [57.2958, 0, 0, 0, 0, 0],
    [-10.0065, 100.6680, -47.2894, 0, 0, 0],
])

#: The paper's D matrix: zero.
D = np.zeros((3, 3))

#: The coordinates :func:`paper_model` accepts.
COORDINATES: tuple[str, ...] = ("paper", "joint")

_DEG = 180.0 / math.pi
_OUTPUTS = ["phi1_deg", "phi2_deg", "phi3_deg"]
_INPUTS = ["T1", "T2", "T3"]
_JOINT_STATES = ["theta1", "theta2", "theta3", "theta1_dot", "theta2_dot", "theta3_dot"]


def _blocks(a: NDArray, b: NDArray, c: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """The non-structural blocks: A_21 = A[3:, :3], B2 = B[3:], C1 = C[:, :3]."""
    return a[3:, :3], b[3:, :], c[:, :3]


def _to_joint(a: NDArray, b: NDArray, c: NDArray) -> tuple[NDArray, NDArray]:
    """Lower blocks (A_21, B_2) of A and B in joint coordinates, from the printed ones."""
    k0, b0, c1 = _blocks(a, b, c)
    t1 = c1 / _DEG
    k = t1 @ np.linalg.solve(t1.T, k0.T).T  # Pi_1 A~_21 Pi_1^-1
    return k, t1 @ b0


def joint_coordinate_transform() -> NDArray[np.float64]:
    """The change of coordinates from the paper's state to joint angles.

    The published output matrix is ``C = [C1, 0]`` with ``C1`` a full 3 x 3 matrix in
    deg per state unit. Reading ``C1 @ x[:3]`` as the joint angles in degrees, the
    joint angles in radians are ``theta = Pi_1 @ x[:3]`` with ``Pi_1 = C1 * pi / 180``;
    the velocity states transform with the same matrix, because ``A``'s upper right
    block is the identity (they are the derivatives of the position states).

    Returns
    -------
    ndarray, shape (6, 6)
        ``Pi = blockdiag(Pi_1, Pi_1)``, so that ``z = Pi @ x`` is
        ``[theta1, theta2, theta3, theta1_dot, theta2_dot, theta3_dot]`` in rad and
        rad/s. Its second row is ``[1, 0, 0, 0, 0, 0]`` to the printed digits:
        the paper's first state is the second joint angle.

    Examples
    --------
    >>> import numpy as np
    >>> from deltalib.paper import C, joint_coordinate_transform
    >>> Pi = joint_coordinate_transform()
    >>> bool(np.allclose(C @ np.linalg.inv(Pi), np.hstack([np.eye(3), np.zeros((3, 3))])
    ...                  * 180 / np.pi))
    True
    """
    t1 = C[:, :3] / _DEG
    t = np.zeros((6, 6))
    t[:3, :3] = t1
    t[3:, 3:] = t1
    return t


def paper_model(coordinates: str = "paper") -> ct.StateSpace:
    """The paper's linearised delta robot, equation (15).

    Parameters
    ----------
    coordinates : {"paper", "joint"}, default "paper"
        ``"paper"``: A, B, C, D exactly as printed, states ``x1..x6`` (the paper's
        X, whatever they are). ``"joint"``: the same input-output system with the
        state ``z = Pi x`` of :func:`joint_coordinate_transform`: the joint angles in
        rad and their rates in rad/s. Then ``A = [[0, I], [A_21, 0]]``,
        ``B = [[0], [M^-1]]`` and ``C = (180/pi) [I, 0]`` (outputs stay in degrees).

    Returns
    -------
    control.StateSpace
        Continuous-time system with inputs named ``T1, T2, T3`` as in the paper (the
        joint torques ``tau_i``, N m) and
        outputs ``phi1_deg, phi2_deg, phi3_deg`` (joint angles in degrees). Its states
        are ``x1..x6`` (paper) or ``theta1..theta3, theta1_dot..theta3_dot`` (joint).

    Raises
    ------
    ValueError
        If ``coordinates`` is not one of :data:`COORDINATES`.

    Notes
    -----
    The joint-coordinate matrices are computed block by block:
    ``A_z = [[0, I], [Pi_1 A~_21 Pi_1^-1, 0]]``, ``B_z = [[0], [Pi_1 B~_2]]`` and
    ``C_z = C1 Pi_1^-1 [I, 0] = (180/pi) [I, 0]`` (exact by construction, so it is set
    exactly). This equals ``control.similarity_transform(paper_model(), Pi)`` up to
    floating-point rounding.
    """
    if not isinstance(coordinates, str) or coordinates not in COORDINATES:
        raise ValueError(
            f"paper_model: unknown coordinates {coordinates!r}; choose one of "
            f"{', '.join(repr(c) for c in COORDINATES)}"
        )
    if coordinates == "paper":
        return ct.ss(
            A, B, C, D,
            states=[f"x{i}" for i in range(1, 7)],
            inputs=_INPUTS,
            outputs=_OUTPUTS,
            name="paper",
        )
    k, bz = _to_joint(A, B, C)
    az = np.zeros((6, 6))
    az[:3, 3:] = np.eye(3)
    az[3:, :3] = k
    bzz = np.vstack([np.zeros((3, 3)), bz])
    cz = np.hstack([_DEG * np.eye(3), np.zeros((3, 3))])
    return ct.ss(az, bzz, cz, D, states=_JOINT_STATES, inputs=_INPUTS, outputs=_OUTPUTS,
                 name="paper_joint")


class MechanicalBlocks(NamedTuple):
    """The mechanical reading of a linear model ``theta_ddot = A_21 theta + M^-1 tau``.

    Attributes
    ----------
    M : ndarray, shape (3, 3)
        Inertia matrix ``B2^-1`` in kg m^2 (``B2`` is the lower block of B).
    K : ndarray, shape (3, 3)
        ``A_21``, the lower left block of A, in rad/s^2 per rad (1/s^2).
    G : ndarray, shape (3, 3)
        The gravity stiffness ``Gamma_theta = -M A_21`` in N m/rad: for
        ``tau = M theta_ddot + Gamma(theta)`` linearised at rest,
        ``Gamma_theta = dGamma/dtheta``. A conservative system has it
        symmetric; a negative eigenvalue makes the robot fall away from the pose.
    """

    M: NDArray[np.float64]
    K: NDArray[np.float64]
    G: NDArray[np.float64]


def mechanical_blocks(sys: ct.StateSpace, *, atol: float = 1e-9) -> MechanicalBlocks:
    """Read inertia and gravity stiffness off a linear model in joint coordinates.

    Parameters
    ----------
    sys : control.StateSpace
        A continuous-time model with states ``[theta, theta_dot]`` (3 + 3) and three
        torque inputs, of the form ``A = [[0, I], [A_21, 0]]``, ``B = [[0], [B2]]``: for
        example ``paper_model("joint")`` or the robot linearised by
        :func:`deltalib.linear.linearize`.
    atol : float, default 1e-9
        Tolerance of the structure check.

    Returns
    -------
    MechanicalBlocks
        ``M = B2^-1``, ``K = A_21`` and ``G = Gamma_theta = -M A_21``.

    Raises
    ------
    ValueError
        If the model does not have 6 states and 3 inputs or not the structure above
        (a model with damping, for example, has a non-zero lower right block of A);
        the message says which block.

    Notes
    -----
    The paper's model in its own coordinates has this structure too, but there the
    "inertia" ``B2^-1`` means nothing (it is far from symmetric): the states must be
    the joint angles, the coordinates conjugate to the torque inputs.
    """
    a, b = np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float)
    if a.shape != (6, 6) or b.shape != (6, 3):
        raise ValueError(
            f"mechanical_blocks needs 6 states and 3 inputs, got A {a.shape} and B {b.shape}"
        )
    checks = {
        "A[:3, :3] (should be 0)": a[:3, :3],
        "A[:3, 3:] (should be I)": a[:3, 3:] - np.eye(3),
        "A[3:, 3:] (should be 0: no damping)": a[3:, 3:],
        "B[:3] (should be 0)": b[:3],
    }
    for what, block in checks.items():
        if np.abs(block).max() > atol:
            raise ValueError(
                f"mechanical_blocks: the model is not of the form [[0, I], [K, 0]], "
                f"[[0], [B2]]: {what} differs by {np.abs(block).max():.3g}. Pass a model "
                "in joint coordinates, e.g. paper_model('joint')."
            )
    m = np.linalg.inv(b[3:])
    k = a[3:, :3].copy()
    return MechanicalBlocks(M=m, K=k, G=-m @ k)


def implied_inertia() -> NDArray[np.float64]:
    """The inertia matrix the paper's model implies, in kg m^2.

    Returns
    -------
    ndarray, shape (3, 3)
        ``M = B_z^-1``, with ``B_z`` the lower block of B in joint coordinates
        (torques in N m, angles in rad). Close to symmetric: its asymmetry is within
        what the printed digits allow (see :func:`rounding_study`).
    """
    return mechanical_blocks(paper_model("joint")).M


def implied_stiffness() -> NDArray[np.float64]:
    """The gravity stiffness the paper's model implies, in N m/rad.

    Returns
    -------
    ndarray, shape (3, 3)
        ``Gamma_theta = -M A_21`` in joint coordinates (the field ``G`` of
        :class:`MechanicalBlocks`), which would be ``dGamma/dtheta`` for a
        mechanical system linearised at rest, and so symmetric. The paper's is not
        symmetric, by far more than its printed digits explain (see
        :func:`rounding_study`).
    """
    return mechanical_blocks(paper_model("joint")).G


def relative_asymmetry(matrix: ArrayLike) -> float:
    """How far a square matrix ``X`` is from symmetric: ``max|X - X^T| / max|X|``.

    Parameters
    ----------
    matrix : array_like, shape (n, n)
        The matrix ``X``.

    Returns
    -------
    float
        0 for a symmetric matrix; the largest mismatch between ``X[i, j]`` and
        ``X[j, i]`` relative to the largest entry otherwise.

    Raises
    ------
    ValueError
        If the matrix is not square, is zero, or has non-finite entries.
    """
    s = np.asarray(matrix, dtype=float)
    if s.ndim != 2 or s.shape[0] != s.shape[1]:
        raise ValueError(f"relative_asymmetry needs a square matrix, got shape {s.shape}")
    if not np.all(np.isfinite(s)):
        raise ValueError("relative_asymmetry: the matrix has NaN or inf entries")
    scale = np.abs(s).max()
    if scale == 0:
        raise ValueError("relative_asymmetry: the matrix is zero")
    return float(np.abs(s - s.T).max() / scale)


def printed_resolution() -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Half a unit of the last printed digit of each entry of A, B and C.

    The printed numbers have 2 decimals in A and B (except ``-4.015``, which has 3)
    and 4 in C. Structural entries (the zeros and ones of the state-space form) are
    exact and get 0.

    Returns
    -------
    dA, dB, dC : ndarray
        Arrays of the shapes of A (6, 6), B (6, 3) and C (3, 6): the largest rounding
        error each printed entry can hide.
    """
    da = np.zeros_like(A)
    da[3:, :3] = 0.005
    db = np.zeros_like(B)
    db[3:, :] = 0.005
    db[5, 2] = 0.0005
    dc = np.zeros_like(C)
    dc[:, :3] = 0.00005
    return da, db, dc


class RoundingStudy(NamedTuple):
    """Asymmetries of the implied inertia and stiffness, as printed and under rounding.

    Attributes
    ----------
    inertia : float
        ``relative_asymmetry(M)`` of the printed numbers.
    stiffness : float
        ``relative_asymmetry(Gamma_theta)`` of the printed numbers.
    inertia_range : tuple of float
        (min, max) of the inertia asymmetry over the perturbed copies.
    stiffness_range : tuple of float
        (min, max) of the stiffness asymmetry over the perturbed copies.
    """

    inertia: float
    stiffness: float
    inertia_range: tuple[float, float]
    stiffness_range: tuple[float, float]


def rounding_study(n: int = 2000, seed: int | None = 0) -> RoundingStudy:
    """Could the printed digits explain the asymmetry of M and Gamma_theta?

    Perturbs every printed entry of A, B and C independently and uniformly within
    half a unit of its last printed digit (:func:`printed_resolution`), ``n`` times,
    and records the relative asymmetry of the implied inertia and stiffness. If the
    true matrices were symmetric, some perturbed copy would come close to symmetric.
    (Written by hand: a Monte Carlo study, nothing python-control provides.)

    Parameters
    ----------
    n : int, default 2000
        Number of perturbed copies.
    seed : int or None, default 0
        Seed of the random generator.

    Returns
    -------
    RoundingStudy
        The nominal asymmetries and their ranges over the perturbed copies.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"rounding_study: n must be a positive integer, got {n!r}")
    rng = np.random.default_rng(seed)
    da, db, dc = printed_resolution()

    def asym(a: NDArray, b: NDArray, c: NDArray) -> tuple[float, float]:
        k, bz = _to_joint(a, b, c)
        m = np.linalg.inv(bz)
        return relative_asymmetry(m), relative_asymmetry(-m @ k)

    nominal = asym(A, B, C)
    runs = np.array([
        asym(A + rng.uniform(-1, 1, A.shape) * da, B + rng.uniform(-1, 1, B.shape) * db,
             C + rng.uniform(-1, 1, C.shape) * dc)
        for _ in range(int(n))
    ])
    return RoundingStudy(
        inertia=nominal[0],
        stiffness=nominal[1],
        inertia_range=(float(runs[:, 0].min()), float(runs[:, 0].max())),
        stiffness_range=(float(runs[:, 1].min()), float(runs[:, 1].max())),
    )
