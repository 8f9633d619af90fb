"""Tests of deltalib.mpc.estimator: the steady-state Kalman filter and the PBH test."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib.mpc import KalmanFilter, LinearMPC, pbh_unobservable_modes


def random_system(seed: int, n: int, ny: int, nw: int, nu: int):
    """A random discrete system with noise matrices (generically detectable)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.3, 1.5) / max(np.abs(np.linalg.eigvals(A)).max(), 1e-3)
    C = rng.normal(size=(ny, n))
    B = rng.normal(size=(n, nu))
    G = rng.normal(size=(n, nw))
    Wq = rng.normal(size=(nw, nw))
    Q = Wq @ Wq.T + 0.1 * np.eye(nw)
    Wr = rng.normal(size=(ny, ny))
    R = Wr @ Wr.T + 0.1 * np.eye(ny)
    return A, B, C, G, Q, R


systems = st.builds(
    random_system,
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 6),
    ny=st.integers(1, 3),
    nw=st.integers(1, 4),
    nu=st.integers(0, 2),
)


@settings(max_examples=60, deadline=None)
@given(systems)
def test_predictor_gain_equals_dlqe(system):
    A, B, C, G, Q, R = system
    try:
        L, P, E = ct.dlqe(A, G, C, Q, R)
    except Exception:  # a random draw dlqe cannot design either: nothing to compare
        return
    kf = KalmanFilter(A, C, Q, R, B=B, noise_input=G)
    L = np.asarray(L)
    assert np.abs(kf.predictor_gain - L).max() <= 1e-9 * max(1.0, np.abs(L).max())
    assert np.allclose(kf.covariance, np.asarray(P), atol=1e-9 * max(1.0, np.abs(P).max()))
    assert np.allclose(np.sort_complex(kf.poles), np.sort_complex(E), atol=1e-8)
    # the estimator is stable and P solves the filter Riccati equation
    assert np.abs(kf.poles).max() < 1.0
    P = kf.covariance
    S = C @ P @ C.T + R
    residual = A @ P @ A.T - A @ P @ C.T @ np.linalg.solve(S, C @ P @ A.T) + G @ Q @ G.T - P
    assert np.abs(residual).max() <= 1e-7 * max(1.0, np.abs(P).max())
    # the two gains and the two forms of the filter agree
    assert np.allclose(kf.predictor_gain, A @ kf.gain)
    assert np.allclose(kf.gain, P @ C.T @ np.linalg.inv(S))


@settings(max_examples=30, deadline=None)
@given(systems, st.integers(0, 2**32 - 1))
def test_update_predict_is_the_one_step_predictor(system, seed):
    A, B, C, G, Q, R = system
    kf = KalmanFilter(A, C, Q, R, B=B, noise_input=G)
    rng = np.random.default_rng(seed)
    x, y, u = rng.normal(size=A.shape[0]), rng.normal(size=C.shape[0]), rng.normal(size=B.shape[1])
    nxt = kf.predict(kf.update(x, y), u if B.shape[1] else None)
    expected = A @ x + B @ u + kf.predictor_gain @ (y - C @ x)
    assert np.allclose(nxt, expected)
    assert np.allclose(kf.innovation(x, y), y - C @ x)


def test_matches_the_mpc_estimator_for_each_disturbance_model():
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-1.0, 0, -0.8, 0], [0, -2.0, 0, -1.0]])
    B = np.array([[0, 0], [0, 0], [1.0, 0.3], [0.2, 1.0]])
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    plant = ct.ss(A, B, C, 0)
    for model in ("output", "input", None):
        mpc = LinearMPC(plant, 0.1, disturbance_model=model)
        noise = mpc.noise_covariances
        kf = KalmanFilter(mpc.A, mpc.C, noise["process"], noise["measurement"], B=mpc.B,
                          noise_input=noise["G"])
        assert np.allclose(kf.gain, mpc.kalman_gain, atol=1e-10)
        assert np.allclose(kf.predictor_gain, mpc.predictor_gain, atol=1e-10)


def test_error_covariance_of_a_simulated_noisy_system_approaches_P():
    A, B, C, G, Q, R = random_system(3, 3, 2, 2, 1)
    kf = KalmanFilter(A, C, Q, R, B=B, noise_input=G)
    rng = np.random.default_rng(0)
    N = 20000
    x = rng.normal(size=3) * 5
    xhat = np.zeros(3)
    errors, innovations = [], []
    for _ in range(N):
        u = rng.normal(size=1)
        y = C @ x + rng.multivariate_normal(np.zeros(2), R)
        errors.append(x - xhat)
        innovations.append(kf.innovation(xhat, y))
        xhat = kf.predict(kf.update(xhat, y), u)
        x = A @ x + B @ u + G @ rng.multivariate_normal(np.zeros(2), Q)
    e = np.array(errors[200:])
    assert np.abs(e[:10]).max() > 0  # it did start wrong
    cov = e.T @ e / len(e)
    assert np.allclose(cov, kf.covariance, rtol=0.1, atol=0.1 * np.abs(kf.covariance).max())
    # innovations are white: lag-1 correlation small
    nu = np.array(innovations[200:])
    lag1 = nu[1:].T @ nu[:-1] / len(nu)
    assert np.abs(lag1).max() < 0.05 * np.abs(kf.innovation_covariance).max()


def test_noiseless_estimate_converges_from_a_wrong_start():
    A, B, C, G, Q, R = random_system(7, 4, 1, 2, 1)
    kf = KalmanFilter(A, C, Q, R, B=B, noise_input=G)
    x = np.array([1.0, -2.0, 0.5, 3.0])
    xs, ys, us = [], [], []
    for k in range(300):
        u = np.array([np.sin(0.1 * k)])
        xs.append(x)
        ys.append(C @ x)
        us.append(u)
        x = A @ x + B @ u
    x_pred, x_filt = kf.run(np.array(ys), np.array(us))
    err = np.abs(np.array(xs) - x_pred).max(axis=1)
    assert err[0] > 1.0
    assert err[-1] < 1e-6 * err[0]


def test_as_statespace_reproduces_run():
    A, B, C, G, Q, R = random_system(11, 3, 2, 3, 2)
    kf = KalmanFilter(A, C, Q, R, B=B, noise_input=G)
    rng = np.random.default_rng(1)
    Y, U = rng.normal(size=(40, 2)), rng.normal(size=(40, 2))
    _, x_filt = kf.run(Y, U)
    sys = kf.as_statespace(0.1)
    resp = ct.forced_response(sys, T=np.arange(40) * 0.1, U=np.hstack([Y, U]).T)
    assert np.allclose(resp.outputs.T, x_filt)
    assert sys.input_labels[:2] == ["y[0]", "y[1]"]
    assert np.allclose(np.sort_complex(sys.poles()), np.sort_complex(kf.poles))


def test_scalar_riccati_has_the_closed_form():
    kf = KalmanFilter([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    assert kf.covariance[0, 0] == pytest.approx((1 + 5**0.5) / 2)
    assert kf.gain[0, 0] == pytest.approx(kf.covariance[0, 0] / (kf.covariance[0, 0] + 1))
    assert kf.B.shape == (1, 0)
    assert "KalmanFilter(nx=1" in repr(kf)


# --- the PBH test ---------------------------------------------------------------------


def test_pbh_finds_the_hidden_mode():
    A = np.diag([0.5, 2.0, -0.3])
    C = np.array([[0.0, 1.0, 1.0]])
    assert np.allclose(pbh_unobservable_modes(A, C), [0.5])
    assert pbh_unobservable_modes(A, np.ones((1, 3))).size == 0


def test_pbh_counts_repeated_unobservable_eigenvalues():
    # three integrators seen through one output: two of them are hidden
    modes = pbh_unobservable_modes(np.eye(3), [[1.0, 1.0, 0.0]])
    assert np.allclose(modes, [1.0, 1.0])
    # a Jordan block is observable from its last... first state only
    J = np.array([[1.0, 1.0], [0.0, 1.0]])
    assert pbh_unobservable_modes(J, [[1.0, 0.0]]).size == 0
    assert np.allclose(pbh_unobservable_modes(J, [[0.0, 1.0]]), [1.0])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.integers(1, 3))
def test_pbh_hidden_block_is_found(seed, n1, n2):
    rng = np.random.default_rng(seed)
    A1, A2 = rng.normal(size=(n1, n1)), np.diag(rng.uniform(-2, 2, size=n2))
    A = np.block([[A1, np.zeros((n1, n2))], [rng.normal(size=(n2, n1)), A2]])
    C = np.hstack([rng.normal(size=(1, n1)), np.zeros((1, n2))])
    T = rng.normal(size=(n1 + n2, n1 + n2)) + 3 * np.eye(n1 + n2)  # change of coordinates
    if np.linalg.cond(T) > 100:
        return  # an ill-conditioned change of coordinates blurs every rank test
    At, Ct = np.linalg.solve(T, A @ T), C @ T
    found = np.sort_complex(pbh_unobservable_modes(At, Ct, tol=1e-7))
    hidden = np.sort_complex(np.diag(A2).astype(complex))
    if np.min(np.abs(np.subtract.outer(np.diag(A2), np.linalg.eigvals(A1)))) < 1e-3:
        return  # a hidden eigenvalue coinciding with a visible one: ill-conditioned draw
    if np.min(np.abs(np.subtract.outer(np.diag(A2), np.diag(A2))) + np.eye(n2)) < 1e-3:
        return
    C1 = C[:, :n1]
    weakest = min(np.linalg.svd(np.vstack([lam * np.eye(n1) - A1, C1]), compute_uv=False).min()
                  for lam in np.linalg.eigvals(A1))
    if weakest < 1e-4:
        return  # a visible mode that is nearly hidden: no clear answer at this tolerance
    assert found.shape == hidden.shape
    assert np.allclose(found, hidden, atol=1e-5)


# --- bad input --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(A=np.ones((2, 3))), "A must be square"),
        (dict(C=np.ones((1, 3))), "C must have shape"),
        (dict(B=np.ones((3, 1))), "B must have 2 rows"),
        (dict(noise_input=np.ones((3, 2))), "noise_input must have 2 rows"),
        (dict(process_covariance=np.eye(3)), "process_covariance must have shape"),
        (dict(process_covariance=[[1.0, 0.5], [0.0, 1.0]]), "must be symmetric"),
        (dict(process_covariance=-np.eye(2)), "positive semidefinite"),
        (dict(measurement_covariance=[[0.0]]), "positive definite"),
        (dict(measurement_covariance=[[np.nan]]), "inf or nan"),
        (dict(A=np.zeros((2, 2, 2))), "2-D matrix"),
    ],
)
def test_bad_input_raises_a_clear_value_error(kwargs, message):
    args = dict(A=np.diag([0.5, 0.9]), C=[[1.0, 1.0]], process_covariance=np.eye(2),
                measurement_covariance=[[1.0]])
    args.update(kwargs)
    extra = {k: args.pop(k) for k in ("B", "noise_input") if k in args}
    with pytest.raises(ValueError, match=message):
        KalmanFilter(args["A"], args["C"], args["process_covariance"],
                     args["measurement_covariance"], **extra)


def test_not_numbers_raise_type_error():
    with pytest.raises(TypeError, match="A must be a real matrix"):
        KalmanFilter("abc", [[1.0]], [[1.0]], [[1.0]])
    with pytest.raises(TypeError, match="C must be a real matrix"):
        pbh_unobservable_modes(np.eye(1), [[object()]])


def test_undetectable_pair_names_the_mode():
    A = np.diag([0.5, 1.2])
    with pytest.raises(ValueError, match=r"not detectable.*1\.2"):
        KalmanFilter(A, [[1.0, 0.0]], np.eye(2), [[1.0]])
    # a hidden *stable* mode is fine: detectable
    kf = KalmanFilter(np.diag([1.2, 0.5]), [[1.0, 0.0]], np.eye(2), [[1.0]])
    assert np.abs(kf.poles).max() < 1


def test_unexcited_undamped_mode_raises():
    # an undamped oscillator that no process noise reaches: no stabilising solution
    th = 0.3
    A = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    with pytest.raises(ValueError, match="Riccati"):
        KalmanFilter(A, [[1.0, 0.0]], np.zeros((2, 2)), [[1.0]])


def test_step_methods_check_shapes():
    kf = KalmanFilter(np.diag([0.5, 0.9]), [[1.0, 1.0]], np.eye(2), [[1.0]])
    with pytest.raises(ValueError, match="x_pred must have shape"):
        kf.update(np.zeros(3), [0.0])
    with pytest.raises(ValueError, match="y must have shape"):
        kf.innovation(np.zeros(2), [0.0, 1.0])
    with pytest.raises(ValueError, match="u must have shape"):
        kf.predict(np.zeros(2), [1.0])
    with pytest.raises(ValueError, match="y must have shape"):
        kf.run(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="A must be square"):
        pbh_unobservable_modes(np.ones((2, 3)), np.ones((1, 3)))
    with pytest.raises(ValueError, match="tol must be positive"):
        pbh_unobservable_modes(np.eye(2), np.ones((1, 2)), tol=0.0)


# ------------------------------------------------------------------ time-varying steps
@settings(max_examples=40, deadline=None)
@given(systems)
def test_the_covariance_recursion_converges_to_the_steady_state_filter(system):
    from deltalib.mpc import covariance_predict, covariance_update

    A, B, C, G, Q, R = system
    try:
        kf = KalmanFilter(A, C, Q, R, B=B, noise_input=G)
    except ValueError:  # a draw without a stabilising filter: nothing to converge to
        return
    if np.abs(kf.poles).max() > 0.98:  # too slow to converge in a few hundred steps
        return
    W = G @ Q @ G.T
    P = 10.0 * np.eye(A.shape[0])
    for _ in range(600):
        P_post, M = covariance_update(P, C, R)
        P = covariance_predict(P_post, A, W)
    scale = max(1.0, np.abs(kf.covariance).max())
    assert np.abs(P - kf.covariance).max() <= 1e-7 * scale
    assert np.allclose(M, kf.gain, atol=1e-7 * max(1.0, np.abs(kf.gain).max()))


@settings(max_examples=40, deadline=None)
@given(systems)
def test_joseph_form_equals_the_short_form_and_stays_symmetric(system):
    from deltalib.mpc import covariance_update

    A, _, C, G, Q, R = system
    P = G @ Q @ G.T + np.eye(A.shape[0])
    post, M = covariance_update(P, C, R)
    short = (np.eye(A.shape[0]) - M @ C) @ P
    assert np.allclose(post, short, atol=1e-9 * np.abs(P).max())
    assert np.array_equal(post, post.T)
    assert np.linalg.eigvalsh(post).min() >= -1e-9 * np.abs(P).max()


def test_covariance_steps_name_themselves_in_their_errors():
    from deltalib.mpc import covariance_predict, covariance_update

    with pytest.raises(ValueError, match="covariance_update: P must be"):
        covariance_update(np.eye(2), np.ones((1, 3)), np.eye(1))
    with pytest.raises(ValueError, match="covariance_predict"):
        covariance_predict(np.eye(2), np.eye(3), np.eye(2))
    with pytest.raises(TypeError, match="covariance_predict: A"):
        covariance_predict(np.eye(2), "A", np.eye(2))
