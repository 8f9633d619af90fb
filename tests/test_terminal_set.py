"""Tests of the maximal admissible set (Gilbert & Tan, 1991) and its drawing helpers."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

import deltalib as dl
from deltalib.mpc.terminal_set import chebyshev_center, remove_redundant_rows

BOX2 = np.vstack([np.eye(2), -np.eye(2)])


def lp_max(c, G, g):
    """max c x over G x <= g (inf if unbounded), independent of the module's helper."""
    # presolve off: HiGHS's presolve may call an unbounded problem infeasible
    res = linprog(-np.asarray(c), A_ub=G, b_ub=g, bounds=(None, None), method="highs",
                  options={"presolve": False})
    assert res.status in (0, 3), res.message
    return np.inf if res.status == 3 else -res.fun


def box(n, lo, hi):
    return np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo])


@st.composite
def stable_systems(draw, dims=(2, 3)):
    """A random Schur-stable A (spectral radius 0.3..0.97) and a box around the origin."""
    n = draw(st.sampled_from(dims))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    radius = draw(st.floats(0.3, 0.97))
    A = M * radius / np.max(np.abs(np.linalg.eigvals(M)))
    hi = rng.uniform(0.5, 3.0, n)
    lo = -rng.uniform(0.5, 3.0, n)
    H, h = box(n, lo, hi)
    # sometimes a coupling row too (like a feedback limit |k x| <= 1)
    if draw(st.booleans()):
        k = rng.normal(size=(1, n))
        H, h = np.vstack([H, k, -k]), np.concatenate([h, [1.0, 1.0]])
    return A, H, h, rng


def inside_points(S, rng, count=30):
    """Vertices of the set and random convex combinations of them (all inside)."""
    V = dl.polytope_vertices(S.G, S.g)
    w = rng.dirichlet(np.ones(len(V)), size=count)
    return np.vstack([V, w @ V])


def scale(S):
    return float(np.max(S.g))


# ------------------------------------------------------------------ properties
@settings(max_examples=25, deadline=None)
@given(stable_systems())
def test_invariant_and_admissible(system):
    A, H, h, rng = system
    S = dl.maximal_admissible_set(A, H, h)
    X = inside_points(S, rng)
    tol = 1e-6 * scale(S)
    assert np.all(X @ S.G.T <= S.g + tol)  # sanity: the samples are inside
    # invariance: one step (and hence all) stays inside
    assert np.all((X @ A.T) @ S.G.T <= S.g + tol)
    # admissibility: the set lies inside {H x <= h} (its vertices do)
    V = dl.polytope_vertices(S.G, S.g)
    assert np.all(V @ H.T <= h + 1e-6 * np.max(h))


@settings(max_examples=25, deadline=None)
@given(stable_systems())
def test_maximal_with_certificate(system):
    """A point just outside leaves {H x <= h} within k* steps; facets are H A^j rows."""
    A, H, h, rng = system
    S = dl.maximal_admissible_set(A, H, h)
    k = S.iterations
    # every facet is a normalised row H[i] A^j with j <= k*
    for row, (i, j) in zip(S.G, S.origin, strict=True):
        assert 0 <= j <= k
        c = H[i] @ np.linalg.matrix_power(A, j)
        assert np.allclose(row, c / np.linalg.norm(c), atol=1e-9)
    # points 0.1 % beyond the boundary along random rays
    powers = [np.linalg.matrix_power(A, j) for j in range(k + 1)]
    for d in rng.normal(size=(20, A.shape[0])):
        Gd = S.G @ d
        t = np.min(S.g[Gd > 0] / Gd[Gd > 0])
        x = 1.001 * t * d
        assert not S.contains(x)
        assert any(np.any(H @ (P @ x) > h) for P in powers)
        y = 0.999 * t * d  # and just inside, it never leaves (checked over k* + 20 steps)
        assert all(np.all(H @ (np.linalg.matrix_power(A, j) @ y) <= h + 1e-9)
                   for j in range(k + 21))


@settings(max_examples=20, deadline=None)
@given(stable_systems())
def test_determinedness_index(system):
    """O_{k*} = O_{k*+1} and, when k* > 0, O_{k*-1} != O_{k*} (k* is the smallest)."""
    A, H, h, _ = system
    S = dl.maximal_admissible_set(A, H, h)
    k = S.iterations

    def rows_up_to(kk):  # O_kk: all rows H A^j, j = 0..kk
        return (np.vstack([H @ np.linalg.matrix_power(A, j) for j in range(kk + 1)]),
                np.tile(h, kk + 1))

    G, g = rows_up_to(k)
    nxt = H @ np.linalg.matrix_power(A, k + 1)
    assert all(lp_max(c, G, g) <= hi * (1 + 1e-6) for c, hi in zip(nxt, h, strict=True))
    if k > 0:
        G, g = rows_up_to(k - 1)
        last = H @ np.linalg.matrix_power(A, k)
        assert any(lp_max(c, G, g) > hi * (1 + 1e-6) for c, hi in zip(last, h, strict=True))


@settings(max_examples=20, deadline=None)
@given(stable_systems())
def test_no_redundant_rows(system):
    A, H, h, _ = system
    G, g = dl.maximal_admissible_set(A, H, h)
    assert np.allclose(np.linalg.norm(G, axis=1), 1.0)
    assert np.all(g > 0)
    for i in range(len(g)):
        others = np.delete(np.arange(len(g)), i)
        assert lp_max(G[i], G[others], g[others]) > g[i] + 1e-8


@settings(max_examples=15, deadline=None)
@given(stable_systems(), st.floats(0.0, 1.0))
def test_monotone_in_the_limits(system, grow):
    """Larger limits give a larger set (why tightened limits serve every target)."""
    A, H, h, rng = system
    small = dl.maximal_admissible_set(A, H, h)
    big = dl.maximal_admissible_set(A, H, h * (1 + grow * rng.random(len(h))))
    assert np.all(big.contains(dl.polytope_vertices(small.G, small.g), tol=1e-6 * scale(big)))


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-0.99, 0.99), min_size=1, max_size=4),
    st.data(),
)
def test_diagonal_system_in_a_box_closed_form(diagonal, data):
    """x_i+ = a_i x_i in lo <= x <= hi: the box itself if a_i >= 0; if a_i < 0 the sign
    flips each step, so x_i must also satisfy lo <= a_i x_i <= hi:
    [max(lo, hi / a), min(hi, lo / a)]."""
    n = len(diagonal)
    a = np.array(diagonal)
    hi = np.array(data.draw(st.lists(st.floats(0.1, 10), min_size=n, max_size=n)))
    lo = -np.array(data.draw(st.lists(st.floats(0.1, 10), min_size=n, max_size=n)))
    H, h = box(n, lo, hi)
    S = dl.maximal_admissible_set(np.diag(a), H, h)
    neg = a < 0
    upper = np.where(neg, np.minimum(hi, lo / np.where(neg, a, -1)), hi)
    lower = np.where(neg, np.maximum(lo, hi / np.where(neg, a, -1)), lo)
    assert len(S.g) == 2 * n
    for row, bound in zip(S.G, S.g, strict=True):
        i = int(np.argmax(np.abs(row)))
        assert np.allclose(np.abs(row), np.eye(n)[i])
        assert np.isclose(bound, upper[i] if row[i] > 0 else -lower[i])
    cut = np.any(neg & ((hi / np.where(neg, a, -1) > lo) | (lo / np.where(neg, a, -1) < hi)))
    assert S.iterations == (1 if cut else 0)
    if np.all(a >= 0) or np.allclose(hi, -lo):  # then the box itself
        assert np.allclose(np.sort(S.g), np.sort(h))


def test_known_rotation_needs_iterations():
    """A contracting rotation by 45 deg in the unit box: the set is an octagon."""
    c = 0.9 / np.sqrt(2)
    A = np.array([[c, -c], [c, c]])
    S = dl.maximal_admissible_set(A, BOX2, np.ones(4))
    # one step ahead the box rotated back by 45 deg and grown by 1/0.9 cuts its corners
    assert S.iterations == 1
    assert len(S.g) == 8
    assert np.allclose(np.sort(S.g), np.r_[[1.0] * 4, [1 / 0.9] * 4])


def test_unpacks_as_pair_and_contains():
    S = dl.maximal_admissible_set(np.diag([0.5, 0.2]), BOX2, np.ones(4))
    G, g = S
    assert G is S.G and g is S.g
    assert S.contains([0.5, -0.5]) is True
    assert S.contains([1.5, 0.0]) is False
    assert S.contains(np.array([[0, 0], [2, 2]])).tolist() == [True, False]
    assert isinstance(S, dl.AdmissibleSet)


def test_zero_rows_of_H_are_ignored():
    H = np.vstack([BOX2, np.zeros((1, 2))])
    S = dl.maximal_admissible_set(np.diag([0.5, 0.2]), H, np.ones(5))
    assert len(S.g) == 4 and np.all(S.origin[:, 0] < 4)


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    "A, H, h, message",
    [
        (np.ones((2, 3)), BOX2, np.ones(4), "square"),
        (np.eye(2) * 0.5, np.ones((4, 3)), np.ones(4), "columns"),
        (np.eye(2) * 0.5, BOX2, np.ones(3), "rows but h has 3"),
        (np.array([[0.5, np.nan], [0, 0.5]]), BOX2, np.ones(4), "non-finite"),
        (np.eye(2) * 0.5, BOX2, [1, 1, np.inf, 1], "non-finite"),
        (np.eye(2) * 0.5, BOX2, [1, -1, 1, 1], "origin is not in the interior"),
        (np.eye(2) * 0.5, BOX2, [1, 0, 1, 1], "origin is not in the interior"),
        (np.diag([1.2, 0.5]), BOX2, np.ones(4), "spectral radius is 1.2"),
        (np.array([[0, 1], [-1, 0]]), BOX2, np.ones(4), "A - B K"),
        (np.diag([0.5, 0.4]), np.array([[1.0, 0], [-1, 0]]), np.ones(2), "unobservable"),
        (np.eye(2) * 0.5, np.zeros((2, 2)), np.ones(2), "every row of H is zero"),
    ],
)
def test_bad_input_raises(A, H, h, message):
    with pytest.raises(ValueError, match=message):
        dl.maximal_admissible_set(A, H, h)


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (("abc", BOX2, np.ones(4)), {}, "A must be a numeric array"),
        ((np.eye(2) * 0.5, BOX2, [1, 1, "x", 1]), {}, "h must be a numeric array"),
        ((np.eye(2) * 0.5, BOX2, np.ones(4)), {"max_iterations": 2.0}, "integer"),
        ((np.eye(2) * 0.5, BOX2, np.ones(4)), {"max_iterations": True}, "integer"),
        ((np.eye(2) * 0.5, BOX2, np.ones(4)), {"tol": "small"}, "tol must be a number"),
    ],
)
def test_wrong_types_raise_type_error(args, kwargs, message):
    with pytest.raises(TypeError, match=message):
        dl.maximal_admissible_set(*args, **kwargs)


def test_negative_tolerance_raises():
    with pytest.raises(ValueError, match="tol must be a finite number >= 0"):
        dl.maximal_admissible_set(np.eye(2) * 0.5, BOX2, np.ones(4), tol=-1.0)


def test_iteration_limit_raises_with_the_number():
    c = 0.9 / np.sqrt(2)
    A = np.array([[c, -c], [c, c]])  # needs k* = 1, i.e. two steps of the loop
    with pytest.raises(ValueError, match="max_iterations = 1 .*raise max_iterations"):
        dl.maximal_admissible_set(A, BOX2, np.ones(4), max_iterations=1)
    with pytest.raises(ValueError, match="max_iterations"):
        dl.maximal_admissible_set(A, BOX2, np.ones(4), max_iterations=0)


def test_lp_failure_reports_highs_status(monkeypatch):
    import deltalib.mpc.terminal_set as ts

    class Failed:
        status, message, fun = 4, "numerical difficulties", None

    monkeypatch.setattr(ts, "linprog", lambda *a, **k: Failed())
    with pytest.raises(ValueError, match="HiGHS status 4: numerical difficulties"):
        dl.maximal_admissible_set(np.eye(2) * 0.5, BOX2, np.ones(4))


# ------------------------------------------------------------------ helpers
def test_remove_redundant_rows_keeps_one_of_equal_rows():
    G = np.vstack([BOX2, BOX2[0], [1.0, 1.0], [0.0, 0.0]])
    g = np.r_[np.ones(4), 1.0, 5.0, 1.0]
    G2, g2, kept = remove_redundant_rows(G, g)
    assert len(g2) == 4 and set(kept.tolist()) <= {0, 1, 2, 3, 4}
    assert np.allclose(G2, G[kept]) and np.allclose(g2, g[kept])
    with pytest.raises(ValueError, match="empty"):
        remove_redundant_rows([[0.0, 0.0]], [-1.0])


def test_chebyshev_center():
    c, r = chebyshev_center(BOX2, [3, 1, -1, 1])  # x in [1, 3], y in [-1, 1]
    assert np.allclose(c, [2, 0]) and np.isclose(r, 1)
    assert chebyshev_center(BOX2, [1, 1, -2, 1])[1] < 0  # empty
    assert chebyshev_center(BOX2[:2], [1, 1])[1] == np.inf


def test_polytope_vertices_square_counter_clockwise():
    V = dl.polytope_vertices(BOX2, np.ones(4))
    assert len(V) == 4
    assert {tuple(v) for v in np.round(V, 9)} == {(1, 1), (-1, 1), (-1, -1), (1, -1)}
    signed_area = 0.5 * np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1])
    assert np.isclose(signed_area, 4.0)


@pytest.mark.parametrize(
    "G, g, message",
    [
        (BOX2[:3], np.ones(3), "unbounded"),
        (BOX2, [1, 1, -2, 1], "empty or has no interior"),
        (np.array([[1.0], [-1.0]]), np.ones(2), "at least 2 dimensions"),
        (BOX2, np.ones(3), "one bound per row"),
    ],
)
def test_polytope_vertices_errors(G, g, message):
    with pytest.raises(ValueError, match=message):
        dl.polytope_vertices(G, g)


@settings(max_examples=20, deadline=None)
@given(st.integers(3, 5), st.integers(0, 2**32 - 1))
def test_project_2d_is_the_hull_of_the_projected_vertices(n, seed):
    rng = np.random.default_rng(seed)
    G = np.vstack([rng.normal(size=(10, n)), np.eye(n), -np.eye(n)])
    g = np.r_[rng.uniform(0.5, 2.0, 10), np.full(2 * n, 3.0)]
    dims = rng.choice(n, size=2, replace=False)
    shadow = dl.polytope_vertices(G, g)[:, dims]
    hull = ConvexHull(shadow)
    G2, g2 = dl.project_2d(G, g, dims)
    V2 = dl.polytope_vertices(G2, g2)
    assert len(V2) == len(hull.vertices) == len(g2)
    assert np.allclose(np.sort(V2, axis=0), np.sort(shadow[hull.vertices], axis=0), atol=1e-7)


def test_slice_2d_of_a_box_and_errors():
    H, h = box(3, -np.ones(3), np.array([1.0, 2.0, 3.0]))
    G2, g2 = dl.slice_2d(H, h, (2, 0), fixed=[0, 0.5, 0])
    V = dl.polytope_vertices(G2, g2)
    assert np.allclose(V.min(axis=0), [-1, -1]) and np.allclose(V.max(axis=0), [3, 1])
    with pytest.raises(ValueError, match="empty"):
        dl.slice_2d(H, h, (0, 2), fixed=[0, 5.0, 0])
    with pytest.raises(ValueError, match="two distinct"):
        dl.slice_2d(H, h, (0, 0))
    with pytest.raises(ValueError, match="fixed must have shape"):
        dl.slice_2d(H, h, (0, 1), fixed=[0, 0])
    with pytest.raises(ValueError, match="two distinct"):
        dl.project_2d(H, h, (0, 3))
    with pytest.raises(ValueError, match="unbounded"):
        dl.project_2d(H[:5], h[:5], (0, 2))


# ------------------------------------------------------------------ the MPC's terminal set
def plant_with_previous_input(dt=0.1):
    """A discretised unstable plant (x_ddot = x + u) with xi = [x; x_dot; u(k-1)]."""
    sysd = ct.c2d(ct.ss([[0, 1], [1, 0]], [[0], [1]], [[1, 0]], 0), dt)
    A, B, C = (np.asarray(m) for m in (sysd.A, sysd.B, sysd.C))
    Axi = np.block([[A, B], [np.zeros((1, 2)), np.eye(1)]])
    Bxi = np.vstack([B, np.eye(1)])
    Q = np.zeros((3, 3))
    Q[:2, :2] = C.T @ C
    K, _, _ = ct.dlqr(Axi, Bxi, Q, 0.1 * np.eye(1))
    return Axi, Bxi, C, K


def test_lqr_terminal_set_keeps_the_lqr_law_within_the_limits():
    Axi, Bxi, C, K = plant_with_previous_input()
    limits = dict(du_max=0.5, u_min=-1.0, u_max=2.0)
    S = dl.lqr_terminal_set(Axi, Bxi, K, **limits)
    Acl = Axi - Bxi @ K
    rng = np.random.default_rng(3)
    X = inside_points(S, rng, count=100) if Axi.shape[0] == 2 else None
    # 3-D: sample by rejection in the bounding box of the vertices
    V = dl.polytope_vertices(S.G, S.g)
    cand = rng.uniform(V.min(axis=0), V.max(axis=0), size=(4000, 3))
    X = np.vstack([V, cand[S.contains(cand)]])
    assert len(X) > 100
    for _ in range(60):
        du = -X @ K.T
        u = X[:, 2:] + du
        assert np.all(np.abs(du) <= 0.5 + 1e-6)
        assert np.all((u >= -1 - 1e-6) & (u <= 2 + 1e-6))
        assert np.all((X[:, 2] >= -1 - 1e-6) & (X[:, 2] <= 2 + 1e-6))
        X = X @ Acl.T
    # the same as maximal_admissible_set on the rows written out by hand
    E = np.array([[0.0, 0.0, 1.0]])
    H = np.vstack([-K, K, E - K, -(E - K), E, -E])
    h = np.array([0.5, 0.5, 2.0, 1.0, 2.0, 1.0])
    G2, g2 = dl.maximal_admissible_set(Acl, H, h)
    assert len(g2) == len(S.g)
    assert np.allclose(np.sort(S.g), np.sort(g2))


def test_lqr_terminal_set_output_limits_shrink_it():
    Axi, Bxi, C, K = plant_with_previous_input()
    loose = dl.lqr_terminal_set(Axi, Bxi, K, du_max=0.5, u_min=-1, u_max=1)
    tight = dl.lqr_terminal_set(Axi, Bxi, K, du_max=0.5, u_min=-1, u_max=1, C=C,
                                y_min=-0.05, y_max=0.05)
    V = dl.polytope_vertices(tight.G, tight.g)
    assert np.all(loose.contains(V, tol=1e-6))
    assert np.all(np.abs(V[:, 0]) <= 0.05 + 1e-9)
    assert not np.all(tight.contains(dl.polytope_vertices(loose.G, loose.g)))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(), "no finite limit"),
        (dict(du_max=0.0), "du_max must be > 0"),
        (dict(du_max=1.0, u_min=0.5, u_max=1.0), "strictly inside the limits"),
        (dict(du_max=1.0, y_max=1.0), "need the output matrix C"),
        (dict(du_max=1.0, C=np.ones((1, 5)), y_max=1.0, y_min=-1.0), "C must have"),
        (dict(du_max=1.0, u_min=np.nan), "NaN"),
        (dict(du_max=[1.0, 2.0]), "one value per channel"),
    ],
)
def test_lqr_terminal_set_errors(kwargs, message):
    Axi, Bxi, _, K = plant_with_previous_input()
    with pytest.raises(ValueError, match=message):
        dl.lqr_terminal_set(Axi, Bxi, K, **kwargs)


def test_lqr_terminal_set_wrong_type():
    Axi, Bxi, _, K = plant_with_previous_input()
    with pytest.raises(TypeError, match="u_max must be a number"):
        dl.lqr_terminal_set(Axi, Bxi, K, du_max=1.0, u_max="big")


def test_lqr_terminal_set_shape_and_stability_errors():
    Axi, Bxi, _, K = plant_with_previous_input()
    with pytest.raises(ValueError, match="K must have shape"):
        dl.lqr_terminal_set(Axi, Bxi, K.T, du_max=1.0)
    with pytest.raises(ValueError, match="B_xi must have shape"):
        dl.lqr_terminal_set(Axi, Bxi.T, K, du_max=1.0)
    with pytest.raises(ValueError, match="not \\(Schur\\) stable"):
        dl.lqr_terminal_set(Axi, Bxi, np.zeros_like(K), du_max=1.0, u_min=-1, u_max=1)


def test_paper_model_terminal_set():
    """The paper's joint model under its LQR: bounded, invariant, with a small k*."""
    sysd = ct.c2d(dl.paper.paper_model(coordinates="joint"), dl.paper.DT)
    Ap, Bp, Cp = (np.asarray(m) for m in (sysd.A, sysd.B, sysd.C))
    nx, nu = Bp.shape
    Axi = np.block([[Ap, Bp], [np.zeros((nu, nx)), np.eye(nu)]])
    Bxi = np.vstack([Bp, np.eye(nu)])
    Q = np.zeros((nx + nu, nx + nu))
    Q[:nx, :nx] = Cp.T @ Cp
    K, _, _ = ct.dlqr(Axi, Bxi, Q, 0.01 * np.eye(nu))
    S = dl.lqr_terminal_set(Axi, Bxi, K, du_max=dl.paper.TORQUE_RATE_LIMIT,
                            u_min=-dl.paper.TORQUE_LIMIT, u_max=dl.paper.TORQUE_LIMIT)
    assert S.G.shape[1] == 9 and S.iterations >= 1
    V = dl.polytope_vertices(*dl.project_2d(S.G, S.g, (0, 3)))
    assert len(V) >= 4
    Acl = Axi - Bxi @ K
    rng = np.random.default_rng(0)
    # points on the boundary along random rays, mapped one step: still inside
    D = rng.normal(size=(200, 9))
    t = np.min(np.where(D @ S.G.T > 0, S.g / np.maximum(D @ S.G.T, 1e-300), np.inf), axis=1)
    X = D * t[:, None]
    assert np.all(S.contains(X @ Acl.T, tol=1e-6))
