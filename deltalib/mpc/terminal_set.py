"""Terminal sets: the maximal admissible set of a stable linear system (Gilbert & Tan, 1991).

For the autonomous system :math:`x(k+1) = A x(k)` and the constraint polyhedron
:math:`\\mathcal{X} = \\{x : H x \\le h\\}`, the *maximal (positively invariant) admissible
set* is

.. math::

    \\mathcal{O}_\\infty = \\{x : H A^k x \\le h \\text{ for all } k \\ge 0\\},

the set of initial states whose whole trajectory stays inside :math:`\\mathcal{X}`. It is
positively invariant (:math:`x \\in \\mathcal{O}_\\infty \\Rightarrow A x \\in
\\mathcal{O}_\\infty`), admissible (:math:`\\mathcal{O}_\\infty \\subseteq \\mathcal{X}`) and
contains every other set with these two properties. Gilbert and Tan (1991) showed that
when :math:`A` is asymptotically stable, :math:`(A, H)` is observable and the origin is in
the interior of :math:`\\mathcal{X}`, it is *finitely determined*: with
:math:`\\mathcal{O}_k = \\{x : H A^j x \\le h,\\ j = 0, \\dots, k\\}` there is a smallest
index :math:`k^*` with :math:`\\mathcal{O}_{k^*} = \\mathcal{O}_{k^*+1}`, and then
:math:`\\mathcal{O}_\\infty = \\mathcal{O}_{k^*}`. The test :math:`\\mathcal{O}_k =
\\mathcal{O}_{k+1}` is a set of linear programs: maximise each row of :math:`H A^{k+1}`
over :math:`\\mathcal{O}_k`.

In an MPC, :math:`A = A_\\xi - B_\\xi K` is the plant under the LQR law whose cost is the
terminal cost; :func:`lqr_terminal_set` builds the constraint rows for that case.

Functions: :func:`maximal_admissible_set` (the algorithm), :func:`remove_redundant_rows`,
:func:`chebyshev_center`, :func:`polytope_vertices`, :func:`slice_2d` and
:func:`project_2d` (for drawing), :func:`lqr_terminal_set` (the MPC's terminal set).
Linear programs are solved with :func:`scipy.optimize.linprog` (``method="highs"``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

from ..validation import per_channel, positive_int

__all__ = [
    "AdmissibleSet",
    "chebyshev_center",
    "lqr_terminal_set",
    "maximal_admissible_set",
    "polytope_vertices",
    "project_2d",
    "remove_redundant_rows",
    "slice_2d",
]

_NAME = "maximal_admissible_set"
_LQR = "lqr_terminal_set"


@dataclass(frozen=True, eq=False)
class AdmissibleSet:
    """The polyhedron ``{x : Psi x <= psi}`` returned by :func:`maximal_admissible_set`.

    The fields ``G`` and ``g`` hold ``Psi`` and ``psi``; it unpacks as the pair
    ``(G, g)``: ``G, g = maximal_admissible_set(A, H, h)``.

    Attributes
    ----------
    G : ndarray, shape (m, n)
        ``Psi``, the constraint rows, each of Euclidean norm 1, none redundant.
    g : ndarray, shape (m,)
        ``psi``, the right-hand sides; with unit rows ``g[i]`` is the distance from the
        origin to the i-th facet, and every ``g[i] > 0`` (the origin is an interior
        point).
    iterations : int
        The determinedness index :math:`k^*`: the smallest ``k`` with
        :math:`\\mathcal{O}_k = \\mathcal{O}_{k+1}`. Every facet is a constraint
        ``H[i] A^j x <= h[i]`` with ``j <= k*``: a state outside the set leaves
        ``{H x <= h}`` within ``k*`` steps.
    origin : ndarray of int, shape (m, 2)
        For each row of ``G``, the pair ``(i, j)``: it is row ``i`` of ``H`` applied
        ``j`` steps ahead, ``G[r] = H[i] A^j / norm(H[i] A^j)``.
    """

    G: NDArray[np.float64]
    g: NDArray[np.float64]
    iterations: int
    origin: NDArray[np.int64]

    def __iter__(self) -> Iterator[NDArray[np.float64]]:
        """Unpack as ``(G, g)``."""
        yield self.G
        yield self.g

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_] | bool:
        """Whether ``Psi x <= psi + tol`` for one point (shape (n,)) or many (shape (N, n))."""
        pts = np.asarray(x, dtype=float)
        inside = np.all(pts @ self.G.T <= self.g + tol, axis=-1)
        return bool(inside) if pts.ndim == 1 else inside


# ---------------------------------------------------------------------- validation
# (wrong type -> TypeError, wrong value -> ValueError, naming the function and argument)
def _short(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _matrix(name: str, value: ArrayLike, func: str, ndim: int) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{func}: {name} must be a numeric array, got {_short(value)}") from exc
    if ndim == 1 and arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != ndim:
        shape = "a matrix (2-D array)" if ndim == 2 else "a vector (1-D array)"
        raise ValueError(f"{func}: {name} must be {shape}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{func}: {name} has non-finite entries (NaN or inf); give finite numbers"
            " (drop a constraint row rather than setting its bound to inf)"
        )
    return arr


def _polyhedron(G: ArrayLike, g: ArrayLike, func: str) -> tuple[NDArray, NDArray]:
    G = _matrix("G", G, func, 2)
    g = _matrix("g", g, func, 1)
    if G.shape[0] != g.shape[0]:
        raise ValueError(
            f"{func}: G has {G.shape[0]} rows but g has {g.shape[0]} entries; give one bound"
            " per row"
        )
    return G, g


# ---------------------------------------------------------------------- linear programs
def _linprog(c: NDArray, G: NDArray, g: NDArray) -> object:
    """``min c x`` subject to ``Psi x <= psi`` (given as ``G``, ``g``) with HiGHS."""
    res = linprog(c, A_ub=G, b_ub=g, bounds=(None, None), method="highs")
    if res.status == 2:
        # HiGHS's presolve can report an unbounded problem as infeasible: solve it again
        # without presolve before believing it.
        res = linprog(c, A_ub=G, b_ub=g, bounds=(None, None), method="highs",
                      options={"presolve": False})
    return res


def _lp_max(c: NDArray, G: NDArray, g: NDArray, func: str) -> float:
    """``max c x`` subject to ``Psi x <= psi`` (``G``, ``g``); ``inf`` when unbounded."""
    res = _linprog(-c, G, g)
    if res.status == 0:
        return float(-res.fun)
    if res.status == 3:
        return np.inf
    if res.status == 2:
        raise ValueError(f"{func}: the set {{x : G x <= g}} is empty (HiGHS status 2:"
                         f" {res.message}); check the signs of the bounds")
    raise ValueError(
        f"{func}: a linear program failed (HiGHS status {res.status}: {res.message}); the"
        " constraints are probably badly scaled: scale the states so that the entries of"
        " H and h are of similar size, or loosen tol"
    )


def remove_redundant_rows(
    G: ArrayLike, g: ArrayLike, *, tol: float = 1e-7
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Drop the rows of ``Psi x <= psi`` that do not change the set.

    Row ``i`` is redundant when :math:`\\max\\{\\Psi_i x : \\Psi_j x \\le \\psi_j,\\ j \\ne
    i\\} \\le \\psi_i + \\mathrm{tol}\\,\\lVert \\Psi_i \\rVert` (one linear program per row,
    against the rows kept so far and those not yet checked), so of two equal rows one
    stays. All-zero rows with ``psi_i >= 0`` are dropped without a linear program.

    Parameters
    ----------
    G : array_like, shape (m, n)
        ``Psi``, the rows of the polyhedron.
    g : array_like, shape (m,)
        ``psi``, its right-hand sides.
    tol : float, default 1e-7
        Tolerance, relative to the row norm (a distance).

    Returns
    -------
    G, g : ndarray
        The kept rows and bounds, in their original order and scaling.
    kept : ndarray of int
        Their indices in the input.

    Raises
    ------
    ValueError
        On wrong shapes or non-finite entries, if an all-zero row has ``psi_i < 0`` (the set
        is empty), or if a linear program fails.
    """
    func = "remove_redundant_rows"
    G, g = _polyhedron(G, g, func)
    norms = np.linalg.norm(G, axis=1)
    zero = norms == 0
    if np.any(zero & (g < 0)):
        raise ValueError(f"{func}: a row 0 x <= g with g < 0 makes the set empty")
    keep = ~zero
    for i in np.flatnonzero(keep):
        keep[i] = False
        if _lp_max(G[i], G[keep], g[keep], func) > g[i] + tol * norms[i]:
            keep[i] = True
    kept = np.flatnonzero(keep)
    return G[kept], g[kept], kept


# ---------------------------------------------------------------------- the algorithm
def _check_options(max_iterations: object, tol: object, func: str) -> None:
    positive_int(max_iterations, "max_iterations", func)
    if isinstance(tol, bool) or not isinstance(tol, int | float | np.floating | np.integer):
        raise TypeError(f"{func}: tol must be a number, got {_short(tol)}")
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"{func}: tol must be a finite number >= 0, got {tol!r}")


def _check_stable_observable(A: NDArray, H: NDArray) -> None:
    n = A.shape[0]
    radius = float(np.max(np.abs(np.linalg.eigvals(A))))
    if radius >= 1.0:
        raise ValueError(
            f"{_NAME}: A is not (Schur) stable: its spectral radius is {radius:.6g} >= 1, so"
            " no bounded invariant set is finitely determined. Give the closed-loop matrix"
            " of a stabilising feedback, A - B K (e.g. K from control.dlqr)"
        )
    blocks, Ak = [], np.eye(n)
    for _ in range(n):
        blocks.append(H @ Ak)
        Ak = Ak @ A
    obs = np.vstack(blocks)
    _, s, vt = np.linalg.svd(obs)
    rank_tol = max(obs.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > rank_tol))
    if rank < n:
        v = vt[rank]
        raise ValueError(
            f"{_NAME}: the set is unbounded: the pair (A, H) is unobservable (observability"
            f" rank {rank} < {n}), so no row H A^k ever limits the direction"
            f" v = {np.array2string(v, precision=3)}. Add constraint rows on those states"
            " (or remove them from the model)"
        )


def maximal_admissible_set(
    A: ArrayLike,
    H: ArrayLike,
    h: ArrayLike,
    *,
    max_iterations: int = 200,
    tol: float = 1e-7,
) -> AdmissibleSet:
    """The maximal positively invariant set of ``x+ = A x`` inside ``{x : H x <= h}``.

    Computes :math:`\\mathcal{O}_\\infty = \\{x : H A^k x \\le h,\\ k \\ge 0\\}` by the
    algorithm of Gilbert & Tan (1991). Starting from :math:`\\mathcal{O}_0 = \\{H x \\le
    h\\}`, step :math:`k = 1, 2, \\dots` maximises each candidate row
    :math:`c = (H A^k)_i` over the current set,

    .. math::

        v_i = \\max_x \\{ c\\, x : x \\in \\mathcal{O}_{k-1} \\},

    and adds the rows with :math:`v_i > h_i (1 + \\mathrm{tol})` (one at a time, so each
    later candidate is checked against the set tightened by the earlier ones). When no
    row of step :math:`k` is added, :math:`\\mathcal{O}_{k-1} = \\mathcal{O}_k` and the
    set is finitely determined with :math:`k^* = k - 1`. Redundant rows are then removed
    (:func:`remove_redundant_rows`) and each row is scaled to unit norm.

    Parameters
    ----------
    A : array_like, shape (n, n)
        The (closed-loop) state matrix; it must be Schur stable (spectral radius < 1).
    H : array_like, shape (q, n)
        Constraint rows; ``(A, H)`` must be observable (otherwise the set is unbounded).
    h : array_like, shape (q,)
        Bounds, all positive: the origin must lie in the interior of ``{H x <= h}``.
    max_iterations : int, default 200
        Largest ``k`` tried before giving up.
    tol : float, default 1e-7
        Relative tolerance of the redundancy tests (HiGHS's feasibility tolerance is
        1e-7): a row whose maximum exceeds its bound by less than ``tol`` times the bound
        is treated as redundant, so the set can be larger than the exact one by this
        relative margin.

    Returns
    -------
    AdmissibleSet
        ``G`` (``Psi``, rows of norm 1, none redundant), ``g`` (``psi`` > 0), ``iterations`` (the
        determinedness index :math:`k^*`) and ``origin`` (which row of ``H``, how many
        steps ahead, each facet is). It unpacks as ``G, g``.

    Raises
    ------
    TypeError
        If an array is not numeric, ``max_iterations`` is not an integer or ``tol`` not a
        number.
    ValueError
        If ``A`` is not square, shapes do not match or entries are not finite; if ``A``
        is not Schur stable; if some ``h_i <= 0`` (the origin is not an interior point);
        if ``(A, H)`` is unobservable (the set is unbounded); if the set is not
        determined within ``max_iterations`` steps; or if a linear program fails.

    Notes
    -----
    Rows of ``H`` that are all zero are dropped (with ``h > 0`` they never bind). The
    linear programs are solved with :func:`scipy.optimize.linprog` (HiGHS). An
    unbounded linear program means the candidate row is needed (the set is still
    unbounded in its direction); for an observable pair this stops after at most
    ``n - 1`` steps.

    References
    ----------
    E. G. Gilbert and K. T. Tan, "Linear systems with state and control constraints: the
    theory and application of maximal output admissible sets", IEEE Transactions on
    Automatic Control 36(9), 1008-1020, 1991.

    Examples
    --------
    >>> import numpy as np
    >>> G, g = maximal_admissible_set(np.diag([0.5, -0.8]), np.vstack([np.eye(2), -np.eye(2)]),
    ...                               np.ones(4))
    >>> G.shape
    (4, 2)
    """
    A, H, h, index = _checked_problem(A, H, h, max_iterations, tol)
    # Scale each row to c x <= 1: tol is then relative to the bound.
    return _gilbert_tan(A, H[index] / h[index, None], index, max_iterations, tol)


def _checked_problem(A: ArrayLike, H: ArrayLike, h: ArrayLike, max_iterations: int,
                     tol: float) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The checked ``A, H, h`` of :func:`maximal_admissible_set` and its nonzero rows."""
    A = _matrix("A", A, _NAME, 2)
    H = _matrix("H", H, _NAME, 2)
    h = _matrix("h", h, _NAME, 1)
    n = A.shape[0]
    if A.shape != (n, n) or n == 0:
        raise ValueError(f"{_NAME}: A must be square, got shape {A.shape}")
    if H.shape[1] != n:
        raise ValueError(
            f"{_NAME}: H has {H.shape[1]} columns but A is {n} x {n}; give one column per"
            " state"
        )
    if H.shape[0] != h.shape[0]:
        raise ValueError(
            f"{_NAME}: H has {H.shape[0]} rows but h has {h.shape[0]} entries; give one bound"
            " per row"
        )
    _check_options(max_iterations, tol, _NAME)
    bad = np.flatnonzero(h <= 0)
    if bad.size:
        raise ValueError(
            f"{_NAME}: h has entries <= 0 (rows {bad.tolist()}, values {h[bad].tolist()}), so"
            " the origin is not in the interior of {x : H x <= h}; shift the coordinates to"
            " an equilibrium strictly inside the limits (deviation coordinates), or relax"
            " those limits"
        )
    nonzero = np.linalg.norm(H, axis=1) > 0
    index = np.flatnonzero(nonzero)
    if index.size == 0:
        raise ValueError(f"{_NAME}: every row of H is zero: there is no constraint")
    _check_stable_observable(A, H[index])
    return A, H, h, index


def _gilbert_tan(A: NDArray, F0: NDArray, index: NDArray, max_iterations: int,
                 tol: float) -> AdmissibleSet:
    """Gilbert & Tan's iteration on the scaled rows ``F0 x <= 1`` (``index``: their rows
    of ``H``), then :func:`_finish`."""
    n = A.shape[0]
    rows = [F0]
    origin = [np.column_stack([index, np.zeros(index.size, dtype=int)])]
    cand = F0
    for k in range(1, max_iterations + 1):
        cand = cand @ A
        current = np.vstack(rows)
        added, unbounded = [], False
        for i, c in enumerate(cand):
            value = _lp_max(c, current, np.ones(current.shape[0]), _NAME)
            unbounded |= bool(np.isinf(value))
            if value > 1.0 + tol:
                added.append(i)
                current = np.vstack([current, c])
        if not added:
            return _finish(np.vstack(rows), np.vstack(origin), k - 1, tol)
        if unbounded and k >= n:  # O_{n-1} is bounded for an observable pair: a guard
            raise ValueError(
                f"{_NAME}: the set is still unbounded after {k} steps: (A, H) is"
                " numerically unobservable; add constraints on the unconstrained states"
            )
        rows.append(cand[added])
        origin.append(np.column_stack([index[added], np.full(len(added), k)]))
    raise ValueError(
        f"{_NAME}: the set is not determined after max_iterations = {max_iterations} steps"
        " (some row H A^k still cuts it); raise max_iterations (a spectral radius of A close"
        " to 1 needs many steps) or loosen tol"
    )


def _finish(F: NDArray, origin: NDArray, k_star: int, tol: float) -> AdmissibleSet:
    _, _, kept = remove_redundant_rows(F, np.ones(F.shape[0]), tol=tol)
    F, origin = F[kept], origin[kept]
    norms = np.linalg.norm(F, axis=1)
    G = F / norms[:, None]
    g = 1.0 / norms
    return AdmissibleSet(G=G, g=g, iterations=int(k_star), origin=origin.astype(np.int64))


# ---------------------------------------------------------------------- drawing helpers
def chebyshev_center(G: ArrayLike, g: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """Centre and radius of the largest ball inside ``{x : Psi x <= psi}``.

    Solves the linear program :math:`\\max r` subject to :math:`\\Psi_i x + r \\lVert \\Psi_i
    \\rVert \\le \\psi_i`.

    Parameters
    ----------
    G : array_like, shape (m, n)
        ``Psi``, the rows of the polyhedron.
    g : array_like, shape (m,)
        ``psi``, its right-hand sides.

    Returns
    -------
    center : ndarray, shape (n,)
    radius : float
        ``<= 0`` when the set is empty or has no interior; ``inf`` when it contains
        arbitrarily large balls.

    Raises
    ------
    ValueError
        On wrong shapes or non-finite entries, or if the linear program fails.
    """
    func = "chebyshev_center"
    G, g = _polyhedron(G, g, func)
    n = G.shape[1]
    Gr = np.hstack([G, np.linalg.norm(G, axis=1, keepdims=True)])
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = _linprog(c, Gr, g)
    if res.status == 3:
        return np.zeros(n), np.inf
    if res.status == 2:
        return np.zeros(n), -np.inf
    if res.status != 0:
        raise ValueError(f"{func}: the linear program failed (HiGHS status {res.status}:"
                         f" {res.message})")
    return res.x[:n], float(res.x[-1])


def polytope_vertices(G: ArrayLike, g: ArrayLike) -> NDArray[np.float64]:
    """Vertices of the bounded polyhedron ``{x : Psi x <= psi}`` (a polytope).

    Uses :class:`scipy.spatial.HalfspaceIntersection` (Qhull) with the Chebyshev centre
    (:func:`chebyshev_center`) as the interior point. We chose scipy over a dedicated
    polyhedral library: pycddlib 3 ships no wheel for Linux here (it builds only against
    a system cddlib, which pip cannot install) and pypoman depends on it and on cvxopt;
    Qhull in scipy is already a dependency and enough for the small sets we draw.

    Parameters
    ----------
    G : array_like, shape (m, n), n >= 2
        ``Psi``, the rows of the polyhedron.
    g : array_like, shape (m,)
        ``psi``, its right-hand sides.

    Returns
    -------
    ndarray, shape (v, n)
        The vertices, duplicates merged. In two dimensions they are ordered
        counter-clockwise around the centre (ready for ``plt.fill``).

    Raises
    ------
    ValueError
        If the set is empty, has no interior, is unbounded, has fewer than two
        dimensions, or the inputs are malformed.
    """
    func = "polytope_vertices"
    G, g = _polyhedron(G, g, func)
    n = G.shape[1]
    if n < 2:
        raise ValueError(f"{func}: needs at least 2 dimensions, got {n}; in 1-D the set is"
                         " the interval [max lower bound, min upper bound]")
    center, radius = chebyshev_center(G, g)
    if not radius > 0:
        raise ValueError(f"{func}: the set {{G x <= g}} is empty or has no interior"
                         f" (Chebyshev radius {radius:.3g})")
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        if np.isinf(_lp_max(e, G, g, func)) or np.isinf(_lp_max(-e, G, g, func)):
            raise ValueError(f"{func}: the set is unbounded along coordinate {j}; only a"
                             " bounded set has finitely many vertices: add limits")
    scale = np.linalg.norm(G, axis=1)
    keep = scale > 0
    halfspaces = np.hstack([G[keep], -g[keep, None]]) / scale[keep, None]
    verts = HalfspaceIntersection(halfspaces, center).intersections
    span = max(float(np.max(np.abs(verts))), 1.0)
    _, first = np.unique(np.round(verts / (span * 1e-9)), axis=0, return_index=True)
    verts = verts[np.sort(first)]
    if n == 2:
        angle = np.arctan2(verts[:, 1] - center[1], verts[:, 0] - center[0])
        verts = verts[np.argsort(angle)]
    return verts


def slice_2d(
    G: ArrayLike,
    g: ArrayLike,
    dims: Sequence[int],
    fixed: ArrayLike | None = None,
    *,
    tol: float = 1e-7,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The slice of ``{x : Psi x <= psi}`` through two coordinates, the others held fixed.

    With ``x[dims] = z`` free and the other coordinates ``x[o] = fixed[o]``, the slice is
    :math:`\\{z : \\Psi_{:,dims}\\, z \\le \\psi - \\Psi_{:,o}\\, x_o\\}`; rows that no
    longer bind are removed (:func:`remove_redundant_rows`).

    Parameters
    ----------
    G : array_like, shape (m, n)
        ``Psi``, the rows of the polyhedron.
    g : array_like, shape (m,)
        ``psi``, its right-hand sides.
    dims : pair of int
        The two coordinates kept, in the order of the slice's axes.
    fixed : array_like, shape (n,), optional
        Values of the other coordinates (entries at ``dims`` are ignored); default zeros.
    tol : float, default 1e-7
        Redundancy tolerance.

    Returns
    -------
    G2 : ndarray, shape (m2, 2)
    g2 : ndarray, shape (m2,)

    Raises
    ------
    ValueError
        If ``dims`` is not two distinct valid indices, ``fixed`` has the wrong shape, or
        the slice is empty.
    """
    func = "slice_2d"
    G, g = _polyhedron(G, g, func)
    n = G.shape[1]
    dims = [int(d) for d in dims]
    if len(dims) != 2 or dims[0] == dims[1] or not all(0 <= d < n for d in dims):
        raise ValueError(f"{func}: dims must be two distinct indices in 0..{n - 1}, got {dims}")
    x = np.zeros(n) if fixed is None else _matrix("fixed", fixed, func, 1)
    if x.shape != (n,):
        raise ValueError(f"{func}: fixed must have shape ({n},), got {x.shape}")
    others = [j for j in range(n) if j not in dims]
    G2 = G[:, dims]
    g2 = g - G[:, others] @ x[others]
    if np.any((np.linalg.norm(G2, axis=1) == 0) & (g2 < 0)):
        raise ValueError(f"{func}: the slice is empty: the fixed coordinates violate a"
                         " constraint that does not involve dims")
    G2, g2, _ = remove_redundant_rows(G2, g2, tol=tol)
    if G2.shape[0] and chebyshev_center(G2, g2)[1] < 0:
        raise ValueError(f"{func}: the slice is empty for these fixed coordinates")
    return G2, g2


def _support_point(d: NDArray, G: NDArray, g: NDArray, func: str) -> NDArray:
    res = _linprog(-d, G, g)
    if res.status == 3:
        raise ValueError(f"{func}: the set is unbounded; only a bounded set has a polygon"
                         " as its projection: add limits")
    if res.status != 0:
        raise ValueError(f"{func}: a linear program failed (HiGHS status {res.status}:"
                         f" {res.message})")
    return res.x


def project_2d(
    G: ArrayLike,
    g: ArrayLike,
    dims: Sequence[int],
    *,
    tol: float = 1e-9,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""The projection of the polytope ``{x : Psi x <= psi}`` onto two coordinates.

    The shadow :math:`\{(x_{d_1}, x_{d_2}) : \Psi x \le \psi\}` is a convex polygon. It is
    found exactly from support points: the linear program :math:`\max_x w^\top E_d x` over
    the set (``E_d``, the code's ``P``, picks ``dims``) gives a vertex of the shadow in
    direction ``w``. Starting from the four axis directions, each edge of the current
    polygon is tested with its outward normal; if the support point lies beyond the edge it
    becomes a new vertex between the edge's ends, otherwise the edge is a true edge of the
    shadow. This ends after one linear program per vertex and one per edge. Unlike
    :func:`slice_2d`, the projection of an invariant set contains the projections of all its
    trajectories.

    Parameters
    ----------
    G : array_like, shape (m, n)
        ``Psi``, the rows of the polytope.
    g : array_like, shape (m,)
        ``psi``, its right-hand sides.
    dims : pair of int
        The two coordinates, in the order of the polygon's axes.
    tol : float, default 1e-9
        A support point counts as beyond an edge if it exceeds it by more than ``tol``
        times the polygon's size.

    Returns
    -------
    G2 : ndarray, shape (m2, 2)
    g2 : ndarray, shape (m2,)
        The polygon ``{z : G2 z <= g2}``, one unit-norm row per edge, counter-clockwise.

    Raises
    ------
    ValueError
        If ``dims`` is invalid, the set is empty or unbounded, or its shadow has no
        interior (a segment or a point).
    """
    func = "project_2d"
    G, g = _polyhedron(G, g, func)
    n = G.shape[1]
    dims = [int(d) for d in dims]
    if len(dims) != 2 or dims[0] == dims[1] or not all(0 <= d < n for d in dims):
        raise ValueError(f"{func}: dims must be two distinct indices in 0..{n - 1}, got {dims}")
    if chebyshev_center(G, g)[1] < 0:
        raise ValueError(f"{func}: the set {{G x <= g}} is empty")
    P = np.zeros((2, n))
    P[0, dims[0]] = P[1, dims[1]] = 1.0

    def support(w: NDArray) -> NDArray:
        return P @ _support_point(P.T @ w, G, g, func)

    start = [support(w) for w in ([1.0, 0], [0, 1.0], [-1.0, 0], [0, -1.0])]
    size = max(float(np.max(np.ptp(np.array(start), axis=0))), 1e-300)
    eps = tol * size
    poly: list[NDArray] = []
    for q in start:  # counter-clockwise already; drop repeated points
        if not poly or np.linalg.norm(q - poly[-1]) > eps:
            poly.append(q)
    if len(poly) > 1 and np.linalg.norm(poly[0] - poly[-1]) <= eps:
        poly.pop()
    if len(poly) < 3 and np.min(np.ptp(np.array(start), axis=0)) <= eps:
        raise ValueError(f"{func}: the projection onto {dims} has no interior (a segment"
                         " or a point)")
    # Edges still to test, as a stack of (index of start vertex into `done`).
    done: list[NDArray] = [poly[0]]
    todo = poly[1:] + [poly[0]]
    todo.reverse()
    while todo:
        a, b = done[-1], todo[-1]
        edge = b - a
        normal = np.array([edge[1], -edge[0]])
        length = np.linalg.norm(normal)
        if length <= eps:  # repeated point
            todo.pop()
            continue
        normal /= length
        q = support(normal)
        if normal @ q > normal @ a + eps:
            todo.append(q)
        else:
            done.append(todo.pop())
    verts = np.array(done[:-1])
    # Drop vertices in the middle of an edge (a support point on a flat side).
    prev, nxt = np.roll(verts, 1, axis=0), np.roll(verts, -1, axis=0)
    cross = ((verts - prev)[:, 0] * (nxt - verts)[:, 1]
             - (verts - prev)[:, 1] * (nxt - verts)[:, 0])
    verts = verts[np.abs(cross) > eps * size]
    nxt = np.roll(verts, -1, axis=0)
    edges = nxt - verts
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals, np.einsum("ij,ij->i", normals, verts)


# ---------------------------------------------------------------------- the MPC's set
def _bound(name: str, value: ArrayLike | None, size: int, default: float) -> NDArray:
    """A limit per channel (None: ``default``; inf: no limit), by the validation policy."""
    return per_channel(value, size, name, _LQR, default=default, allow_inf=True)


def lqr_terminal_set(
    A_xi: ArrayLike,
    B_xi: ArrayLike,
    K: ArrayLike,
    *,
    du_max: ArrayLike | None = None,
    u_min: ArrayLike | None = None,
    u_max: ArrayLike | None = None,
    C: ArrayLike | None = None,
    y_min: ArrayLike | None = None,
    y_max: ArrayLike | None = None,
    max_iterations: int = 200,
    tol: float = 1e-7,
) -> AdmissibleSet:
    """Terminal set of an MPC on moves: the maximal admissible set of its LQR law.

    The MPC's terminal state is :math:`\\xi = [x; u(k-1)]` (the plant state and the
    previous input) with the move :math:`\\Delta u` as input,

    .. math::

        \\begin{aligned}
        \\xi(k+1) &= A_\\xi \\xi(k) + B_\\xi \\Delta u(k), \\\\
        A_\\xi &= \\begin{bmatrix} A & B \\\\ 0 & I \\end{bmatrix}, \\quad
        B_\\xi = \\begin{bmatrix} B \\\\ I \\end{bmatrix},
        \\end{aligned}

    all in deviation from the steady state :math:`\\xi_s = [x_s; u_s]`. Under the LQR law
    :math:`\\Delta u = -K \\xi` (``K`` from :func:`control.dlqr` or :func:`control.dare`
    with the terminal cost's weights), :math:`\\xi^+ = (A_\\xi - B_\\xi K)\\xi`, and at every
    step

    .. math::

        \\begin{aligned}
        \\Delta u &= -K \\xi, & u(k) &= (E - K)\\xi, \\\\
        u(k-1) &= E \\xi, & y &= C \\xi, \\qquad E = [0 \\; I],
        \\end{aligned}

    must stay within the limits. This function stacks these rows into :math:`H \\xi \\le
    h` (limits that are ``None`` or infinite give no row) and returns
    :func:`maximal_admissible_set` of the closed loop. In the MPC, the constraint
    :math:`\\xi(k+p) - \\xi_s \\in \\mathcal{O}_\\infty` together with the DARE terminal
    cost gives recursive feasibility and stability for the nominal model.

    Parameters
    ----------
    A_xi : array_like, shape (n, n)
        State matrix of ``[x; u(k-1)]``; its last ``nu`` states are the previous input.
    B_xi : array_like, shape (n, nu)
        Input matrix of the move.
    K : array_like, shape (nu, n)
        The LQR gain, ``du = -K xi``.
    du_max : float or array_like, shape (nu,), optional
        ``|du| <= du_max`` (> 0).
    u_min, u_max : float or array_like, shape (nu,), optional
        Input limits **in deviation from the steady-state input** ``u_s``
        (``u_min - u_s < 0 < u_max - u_s``).
    C : array_like, shape (ny, n) or (ny, n - nu), optional
        Output matrix on ``xi`` (or on the plant state ``x`` alone); needed with
        ``y_min``/``y_max``.
    y_min, y_max : float or array_like, shape (ny,), optional
        Output limits in deviation from the steady-state output. The MPC treats output
        limits as soft; putting them here makes them hard in the terminal set.
    max_iterations, tol
        Passed to :func:`maximal_admissible_set`.

    Returns
    -------
    AdmissibleSet
        ``{xi : Psi xi <= psi}`` in deviation coordinates; ``origin[:, 0]`` indexes the rows
        of ``H`` in the order ``du`` upper, ``du`` lower, ``u`` upper, ``u`` lower,
        ``u(k-1)`` upper, ``u(k-1)`` lower, ``y`` upper, ``y`` lower (each over the
        channels, finite limits only).

    Raises
    ------
    TypeError
        If an argument is not numeric.
    ValueError
        On inconsistent shapes, no finite limit at all, a limit that does not leave the
        origin strictly inside (the steady state is on or beyond a limit), a closed loop
        that is not stable (``K`` does not stabilise), or the errors of
        :func:`maximal_admissible_set`.

    Notes
    -----
    The limits in deviation coordinates move with the steady state: for the target
    input :math:`u_s` they are :math:`u_{min} - u_s` and :math:`u_{max} - u_s`. The set
    only grows with the limits (a larger ``h`` admits more), so a set computed with the
    limits tightened by the largest target expected, ``u_min + s`` and ``u_max - s`` for
    :math:`|u_s| \\le s`, is admissible for every such target; computing it again when
    the target changes gives the exact set. ``du_max`` does not depend on the target.
    """
    A, B, K = _lqr_matrices(A_xi, B_xi, K)
    blocks = _input_blocks(K, du_max, u_min, u_max)
    if y_min is not None or y_max is not None:
        blocks.append(_output_block(C, y_min, y_max, *B.shape))
    H, h = _stack_rows(blocks)
    return maximal_admissible_set(A - B @ K, H, h, max_iterations=max_iterations, tol=tol)



def _lqr_matrices(A_xi: ArrayLike, B_xi: ArrayLike,
                  K: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
    """The checked ``A_xi``, ``B_xi`` and ``K`` of :func:`lqr_terminal_set`."""
    func = _LQR
    A = _matrix("A_xi", A_xi, func, 2)
    B = _matrix("B_xi", B_xi, func, 2)
    K = _matrix("K", K, func, 2)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"{func}: A_xi must be square, got shape {A.shape}")
    nu = B.shape[1]
    if B.shape[0] != n or nu >= n:
        raise ValueError(f"{func}: B_xi must have shape (n, nu) with n = {n} rows and nu < n,"
                         f" got {B.shape}")
    if K.shape != (nu, n):
        raise ValueError(f"{func}: K must have shape ({nu}, {n}) (du = -K xi), got {K.shape}")
    return A, B, K


def _input_blocks(K: NDArray, du_max: ArrayLike | None, u_min: ArrayLike | None,
                  u_max: ArrayLike | None) -> list[tuple[NDArray, NDArray, NDArray]]:
    """The (rows, lower, upper) blocks of ``du = -K xi``, ``u(k) = (E - K) xi`` and
    ``u(k-1) = E xi``."""
    func = _LQR
    nu, n = K.shape
    E = np.hstack([np.zeros((nu, n - nu)), np.eye(nu)])
    dmax = _bound("du_max", du_max, nu, np.inf)
    if np.any(dmax <= 0):
        raise ValueError(f"{func}: du_max must be > 0 (the origin needs room to move), got"
                         f" {dmax.tolist()}")
    lo = _bound("u_min", u_min, nu, -np.inf)
    hi = _bound("u_max", u_max, nu, np.inf)
    if np.any(lo >= 0) or np.any(hi <= 0):
        raise ValueError(
            f"{func}: need u_min < 0 < u_max in deviation coordinates, got u_min ="
            f" {lo.tolist()}, u_max = {hi.tolist()}: the steady-state input must lie strictly"
            " inside the limits (subtract u_s from the absolute limits)"
        )
    return [(-K, -dmax, dmax), (E - K, lo, hi), (E, lo, hi)]


def _output_block(C: ArrayLike | None, y_min: ArrayLike | None, y_max: ArrayLike | None,
                  n: int, nu: int) -> tuple[NDArray, NDArray, NDArray]:
    """The (rows, lower, upper) block of the outputs ``y = C xi``."""
    func = _LQR
    if C is None:
        raise ValueError(f"{func}: y_min/y_max need the output matrix C")
    Cm = _matrix("C", C, func, 2)
    if Cm.shape[1] == n - nu:
        Cm = np.hstack([Cm, np.zeros((Cm.shape[0], nu))])
    if Cm.shape[1] != n:
        raise ValueError(f"{func}: C must have {n} or {n - nu} columns, got {Cm.shape}")
    ylo = _bound("y_min", y_min, Cm.shape[0], -np.inf)
    yhi = _bound("y_max", y_max, Cm.shape[0], np.inf)
    if np.any(ylo >= 0) or np.any(yhi <= 0):
        raise ValueError(f"{func}: need y_min < 0 < y_max in deviation coordinates, got"
                         f" {ylo.tolist()} and {yhi.tolist()}")
    return Cm, ylo, yhi


def _stack_rows(blocks: list[tuple[NDArray, NDArray, NDArray]]) -> tuple[NDArray, NDArray]:
    """``H x <= h`` from the blocks: each block's upper rows, then its lower rows (finite
    limits only)."""
    H_rows, h_rows = [], []
    for rows, lower, upper in blocks:
        up, down = np.isfinite(upper), np.isfinite(lower)
        H_rows += [rows[up], -rows[down]]
        h_rows += [upper[up], -lower[down]]
    H = np.vstack(H_rows)
    h = np.concatenate(h_rows)
    if H.shape[0] == 0:
        raise ValueError(f"{_LQR}: no finite limit given (du_max, u_min, u_max, y_min,"
                         " y_max): there is nothing to be admissible for")
    return H, h
