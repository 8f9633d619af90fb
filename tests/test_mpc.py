"""Tests of deltalib.mpc: the Toolbox-style LinearMPC and its two backends."""

from __future__ import annotations

import math
from unittest import mock

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib.mpc import LinearMPC, MPCSolverError, prediction_matrices
from deltalib.paper import DISTURBANCE, controller, paper_model

DT = 0.05


def closed_loop(ctrl, plant, reference, n, disturbance=0.0, x0=None):
    """Run ctrl on a continuous StateSpace plant, ZOH; return (Y, U) of n samples."""
    sysd = ct.sample_system(plant, ctrl.dt, method="zoh")
    x = np.zeros(plant.nstates) if x0 is None else np.asarray(x0, float)
    Y, U = [], []
    for k in range(n):
        y = sysd.C @ x
        r = reference(k) if callable(reference) else reference
        u = ctrl.step(y, r)
        Y.append(y)
        U.append(u)
        x = sysd.A @ x + sysd.B @ (u + disturbance)
    return np.array(Y), np.array(U)


def mass_spring_2x2():
    """Two damped mass-spring systems with coupled inputs (stable, finite DC gain)."""
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-1.0, 0, -0.8, 0], [0, -2.0, 0, -1.0]])
    B = np.array([[0, 0], [0, 0], [1.0, 0.3], [0.2, 1.0]])
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    return ct.ss(A, B, C, np.zeros((2, 2)), inputs=["u1", "u2"], outputs=["y1_m", "y2_m"])


# --------------------------------------------------------------------------- structure
def test_cvxpy_problem_is_dpp_with_every_feature():
    ctrl = LinearMPC(
        paper_model(), DT, horizon=8, control_horizon=3, input_weight=0.01,
        u_min=-2, u_max=2, du_max=1, y_min=-30, y_max=[30, 25, 30],
        terminal_cost="dare", backend="cvxpy",
    )
    assert ctrl.problem.is_dpp()
    # the parameters are the estimate, the last input and the reference trajectory
    names = sorted(p.name() for p in ctrl.problem.parameters())
    assert names == ["ref", "u_prev", "x_hat"]
    assert ctrl.problem.is_qp()


def test_cvxpy_problem_only_for_cvxpy_backend():
    ctrl = LinearMPC(paper_model(), DT)
    with pytest.raises(AttributeError, match="cvxpy"):
        _ = ctrl.problem


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1), p=st.integers(1, 6), m_frac=st.floats(0.01, 1.0),
)
def test_prediction_matrices_match_simulation(seed, p, m_frac):
    rng = np.random.default_rng(seed)
    nx, nu, ny = 3, 2, 2
    A = rng.normal(size=(nx, nx)) * 0.6
    B = rng.normal(size=(nx, nu))
    C = rng.normal(size=(ny, nx))
    m = max(1, math.ceil(m_frac * p))
    pm = prediction_matrices(A, B, C, p, m)
    x0 = rng.normal(size=nx)
    u_prev = rng.normal(size=nu)
    dU = rng.normal(size=m * nu)
    # simulate the model step by step with moves held after m
    x, u, ys, us = x0, u_prev.copy(), [], []
    for i in range(p):
        if i < m:
            u = u + dU[i * nu:(i + 1) * nu]
        us.append(u.copy())
        x = A @ x + B @ u
        ys.append(C @ x)
    Y = pm.Sx @ x0 + pm.Su @ u_prev + pm.Theta @ dU
    U = pm.Iu @ u_prev + pm.T @ dU
    np.testing.assert_allclose(Y, np.concatenate(ys), atol=1e-9, rtol=1e-9)
    np.testing.assert_allclose(U, np.concatenate(us), atol=1e-12)
    np.testing.assert_allclose(pm.Ap @ x0 + pm.Bp @ U, x, atol=1e-9, rtol=1e-9)


def test_continuous_model_is_discretised_with_zoh():
    ctrl = LinearMPC(paper_model(), DT, disturbance_model=None)
    sysd = ct.sample_system(paper_model(), DT, method="zoh")
    np.testing.assert_allclose(ctrl.A, sysd.A)
    np.testing.assert_allclose(ctrl.B, sysd.B)
    assert ctrl.dt == DT and ctrl.horizon == 10 and ctrl.control_horizon == 2


def test_discrete_model_with_same_dt_is_used_as_is():
    sysd = ct.sample_system(paper_model(), DT, method="zoh")
    a = LinearMPC(sysd, DT)
    b = LinearMPC(paper_model(), DT)
    np.testing.assert_allclose(a.A, b.A)
    np.testing.assert_allclose(a.kalman_gain, b.kalman_gain)


def test_augmented_model_is_equation_17():
    sysd = ct.sample_system(paper_model(), DT, method="zoh")
    out = LinearMPC(paper_model(), DT, disturbance_model="output")
    np.testing.assert_array_equal(out.A[6:, 6:], np.eye(3))  # Z = I
    np.testing.assert_array_equal(out.C[:, 6:], np.eye(3))  # added to the outputs
    np.testing.assert_array_equal(out.A[:6, 6:], 0)
    inp = LinearMPC(paper_model(), DT, disturbance_model="input")
    np.testing.assert_allclose(inp.A[:6, 6:], sysd.B)  # B_d = B_U
    np.testing.assert_array_equal(inp.C[:, 6:], 0)
    none = LinearMPC(paper_model(), DT, disturbance_model=None)
    assert none.nx == 6


def test_kalman_filter_is_stable_and_uses_dlqe():
    ctrl = LinearMPC(paper_model(), DT)
    Ae = ctrl.A @ (np.eye(ctrl.nx) - ctrl.kalman_gain @ ctrl.C)
    assert np.abs(np.linalg.eigvals(Ae)).max() < 1
    # the predictor gain of dlqe is A M
    np.testing.assert_allclose(ctrl.predictor_gain, ctrl.A @ ctrl.kalman_gain, atol=1e-8)


# --------------------------------------------------------------------------- backends
def _fig6_reference(k):
    t = k * DT
    seq = np.array([10.0, 0.0, -20.0, 0.0])
    i = min(int(t // 1.5), 3)
    return np.array([seq[i], seq[(i + 1) % 4], seq[(i + 2) % 4]])


@pytest.mark.parametrize("disturbance_model", ["input", "output"])
def test_backends_agree_on_a_closed_loop_run(disturbance_model):
    kwargs = dict(disturbance_model=disturbance_model, y_min=-25, y_max=25)
    qp = controller(backend="qp", **kwargs)
    cv = controller(backend="cvxpy", **kwargs)
    plant = paper_model()
    n = 70  # 3.5 s: steps at 0 and 1.5 s and 3 s, rate limit binding
    Yq, Uq = closed_loop(qp, plant, _fig6_reference, n, DISTURBANCE)
    Yc, Uc = closed_loop(cv, plant, _fig6_reference, n, DISTURBANCE)
    assert np.abs(Uq - Uc).max() < 1e-6
    assert np.abs(Yq - Yc).max() < 1e-6
    # the run exercises the rate limit, so the comparison covers active constraints
    du = np.abs(np.diff(np.vstack([np.zeros(3), Uq]), axis=0))
    assert du.max() == pytest.approx(qp.du_max[0], abs=1e-7)


def test_backends_agree_with_input_weight_terminal_cost_and_preview():
    plant = mass_spring_2x2()
    kw = dict(horizon=12, control_horizon=3, input_weight=[0.05, 0.02], u_target=[0.1, 0],
              u_min=-1.0, u_max=1.0, du_max=0.4, y_max=[0.9, 2.0], terminal_cost="dare")
    qp = LinearMPC(plant, 0.1, **kw)
    clar = LinearMPC(plant, 0.1, backend="cvxpy", **kw)
    kw.pop("y_max")  # OSQP (first-order) does not reach 1e-9 with the exact-penalty slack
    qp_hard = LinearMPC(plant, 0.1, **kw)
    osqp = LinearMPC(plant, 0.1, backend="cvxpy", cvxpy_solver="OSQP", **kw)

    def ref(k):  # a preview with a step 5 samples ahead
        rows = np.arange(k + 1, k + 13)
        return np.column_stack([np.where(rows >= 5, 1.0, 0.0), np.where(rows >= 20, -0.5, 0.2)])

    Yq, Uq = closed_loop(qp, plant, ref, 40, 0.05)
    _, Uc = closed_loop(clar, plant, ref, 40, 0.05)
    _, Uh = closed_loop(qp_hard, plant, ref, 40, 0.05)
    _, Uo = closed_loop(osqp, plant, ref, 40, 0.05)
    assert np.abs(Uq - Uc).max() < 1e-6
    assert np.abs(Uh - Uo).max() < 1e-6
    assert Yq[:, 0].max() > 0.9 - 1e-3  # the soft limit was reached (active)
    assert qp.last_solution.cost == pytest.approx(clar.last_solution.cost, rel=1e-6, abs=1e-9)


# --------------------------------------------------------------------------- behaviour
@pytest.mark.parametrize("backend", ["qp", "cvxpy"])
def test_offset_free_on_paper_model_under_input_disturbance(backend):
    ctrl = controller(backend=backend)
    r = np.array([10.0, -5.0, 15.0])
    Y, U = closed_loop(ctrl, paper_model(), r, 60, DISTURBANCE)  # 3 s
    assert np.abs(Y[-10:] - r).max() < 0.01
    # the controller cancels the unknown torque: u + d is the holding torque
    u_hold = np.linalg.solve(ct.dcgain(paper_model()), r)
    np.testing.assert_allclose(U[-1] + DISTURBANCE, u_hold, atol=1e-6)
    np.testing.assert_allclose(ctrl.disturbance_estimate, DISTURBANCE, atol=1e-6)


def test_output_disturbance_model_is_offset_free_on_a_stable_plant():
    plant = mass_spring_2x2()
    ctrl = LinearMPC(plant, 0.1, horizon=20, control_horizon=3, disturbance_model="output")
    r = np.array([0.5, -0.3])
    Y, _ = closed_loop(ctrl, plant, r, 400, np.array([0.05, -0.08]))
    assert np.abs(Y[-5:] - r).max() < 1e-4


def test_without_disturbance_model_there_is_an_offset():
    ctrl = controller(disturbance_model=None)
    r = np.array([10.0, 10.0, 10.0])
    Y, _ = closed_loop(ctrl, paper_model(), r, 60, DISTURBANCE)
    assert np.abs(Y[-1] - r).max() > 0.1  # the disturbance model is what removes it


@pytest.mark.parametrize("backend", ["qp", "cvxpy"])
def test_limits_hold_at_every_step_when_they_bind(backend):
    ctrl = controller(backend=backend, u_min=-1.0, u_max=[1.0, 0.8, 1.0], du_max=0.3)
    r = np.array([60.0, -60.0, 60.0])  # far beyond what the limits allow quickly
    _, U = closed_loop(ctrl, paper_model(), r, 60)
    dU = np.diff(np.vstack([np.zeros(3), U]), axis=0)  # the first move starts from 0
    tol = 1e-7
    assert np.all(U >= ctrl.u_min - tol) and np.all(U <= ctrl.u_max + tol)
    assert np.all(np.abs(dU) <= ctrl.du_max + tol)
    # they do bind
    assert np.isclose(np.abs(dU), 0.3, atol=1e-6).sum() >= 3
    assert np.isclose(U, ctrl.u_max, atol=1e-6).any() or np.isclose(U, ctrl.u_min, atol=1e-6).any()


@pytest.mark.parametrize("backend", ["qp", "cvxpy"])
def test_soft_output_limits_keep_problem_feasible(backend):
    plant = mass_spring_2x2()
    ctrl = LinearMPC(plant, 0.1, horizon=15, control_horizon=3, y_max=[0.5, 0.5],
                     u_min=-1.0, u_max=1.0, du_max=0.2, backend=backend)
    # start far above the soft limit: it cannot be met at once, the slack takes it
    x0 = [1.5, 0.0, 0.5, 0.0]
    Y, _ = closed_loop(ctrl, plant, np.array([1.0, 0.0]), 250, x0=x0)
    # the reference 1.0 is above y_max = 0.5: the output settles at the limit, not at 1
    assert Y[-1, 0] == pytest.approx(0.5, abs=1e-3)
    assert Y.max() > 1.0  # it did start far beyond the limit
    # and while the limit was violated the slack was positive
    ctrl.reset()
    ctrl.step(np.array([1.5, 0.0]), np.array([1.0, 0.0]))
    assert ctrl.last_solution.slack > 0


def test_slack_is_zero_when_limits_are_met():
    ctrl = LinearMPC(paper_model(), DT, y_min=-50, y_max=50)
    ctrl.step(np.zeros(3), np.array([5.0, 5.0, 5.0]))
    assert ctrl.last_solution.slack == pytest.approx(0.0, abs=1e-9)


def test_reference_preview_changes_first_move_before_a_step():
    plant = mass_spring_2x2()
    base = dict(horizon=15, control_horizon=3)
    constant = LinearMPC(plant, 0.1, **base)
    seeing = LinearMPC(plant, 0.1, **base)
    preview = np.zeros((15, 2))
    preview[4:, 0] = 1.0  # the reference steps up 5 samples from now
    u_const = constant.step(np.zeros(2), np.zeros(2))
    u_prev = seeing.step(np.zeros(2), preview)
    np.testing.assert_allclose(u_const, 0.0, atol=1e-12)  # nothing to do yet
    assert u_prev[0] > 1e-3  # it sees the step coming and starts moving
    np.testing.assert_allclose(seeing.last_solution.reference, preview)


def test_reference_preview_is_padded_and_truncated():
    ctrl = LinearMPC(paper_model(), DT, horizon=5)
    short = ctrl.reference_preview([[1, 2, 3], [4, 5, 6]])
    assert short.shape == (5, 3)
    np.testing.assert_array_equal(short[2:], np.tile([4, 5, 6], (3, 1)))
    long = ctrl.reference_preview(np.arange(30.0).reshape(10, 3))
    np.testing.assert_array_equal(long, np.arange(15.0).reshape(5, 3))
    np.testing.assert_array_equal(ctrl.reference_preview([1, 2, 3]), np.tile([1, 2, 3], (5, 1)))


def test_terminal_cost_dare_stabilises_a_short_sluggish_horizon():
    kw = dict(horizon=2, control_horizon=1, rate_weight=10.0, u_min=None, u_max=None,
              du_max=None)
    r = np.array([10.0, 10.0, 10.0])
    with np.errstate(all="ignore"):
        Y0, _ = closed_loop(controller(**kw), paper_model(), r, 100)
    Yt, _ = closed_loop(controller(terminal_cost="dare", **kw), paper_model(), r, 100)
    assert np.abs(Y0[-1] - r).max() > 1e3  # without it the unstable plant runs away
    assert np.abs(Yt[-10:] - r).max() < 1e-6  # with it the loop is stable and offset-free


def test_step_returns_first_planned_input_and_keeps_state():
    ctrl = LinearMPC(paper_model(), DT, u_min=-2, u_max=2)
    u = ctrl.step(np.zeros(3), [10, 10, 10])
    sol = ctrl.last_solution
    np.testing.assert_allclose(sol.u[0], u)
    assert sol.u.shape == (10, 3) and sol.y.shape == (10, 3) and sol.du.shape == (2, 3)
    np.testing.assert_allclose(ctrl.last_input, u)
    np.testing.assert_allclose(sol.u[2:], np.tile(sol.u[1], (8, 1)))  # held after m = 2
    ctrl.reset()
    assert ctrl.last_solution is None
    np.testing.assert_array_equal(ctrl.last_input, 0)
    np.testing.assert_allclose(ctrl.step(np.zeros(3), [10, 10, 10]), u)  # same again


def test_nominal_values_shift_signals_consistently():
    plant = mass_spring_2x2()
    u0, y0 = np.array([0.3, -0.1]), np.array([2.0, 1.0])
    dev = LinearMPC(plant, 0.1, horizon=10, u_min=-0.5, u_max=0.5)
    absl = LinearMPC(plant, 0.1, horizon=10, u_min=u0 - 0.5, u_max=u0 + 0.5, u_nominal=u0,
                     y_nominal=y0)
    for y in ([0.0, 0.0], [0.1, -0.2], [0.2, 0.1]):
        a = dev.step(np.array(y), np.array([0.4, -0.4]))
        b = absl.step(np.array(y) + y0, np.array([0.4, -0.4]) + y0)
        np.testing.assert_allclose(b, a + u0, atol=1e-9)


# --------------------------------------------------------------------------- bad input
P = paper_model()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(dt=0.0), "dt must be a positive"),
        (dict(dt=-0.1), "dt must be a positive"),
        (dict(dt=float("nan")), "dt must be a positive"),
        (dict(horizon=0), "horizon must be a positive integer"),
        (dict(control_horizon=11), r"control_horizon \(11\) must not exceed horizon \(10\)"),
        (dict(output_weight=-1), "output_weight must be >= 0"),
        (dict(rate_weight=[0.1, 0.1]), r"rate_weight must be a scalar or have shape \(3,\)"),
        (dict(input_weight=float("nan")), "input_weight must not contain NaN"),
        (dict(output_weight=np.inf), "output_weight must be finite"),
        (dict(u_min=1.0, u_max=-1.0), r"u_min\[0\] = 1.0 is above u_max\[0\] = -1.0"),
        (dict(y_min=[0, 5, 0], y_max=[1, 1, 1]), r"y_min\[1\] = 5.0 is above y_max\[1\]"),
        (dict(du_max=0.0), "du_max must be > 0"),
        (dict(du_max=[1, -1, 1]), "du_max must be > 0"),
        (dict(u_max=[1, np.nan, 1]), "u_max must not contain NaN"),
        (dict(disturbance_model="state"), "disturbance_model must be"),
        (dict(terminal_cost="lqr"), 'terminal_cost must be "dare" or None'),
        (dict(backend="quadprog"), 'backend must be "qp" or "cvxpy"'),
        (dict(cvxpy_solver="ECOS"), "cvxpy_solver must be"),
        (dict(slack_weight=0), "slack_weight must be a positive number"),
        (dict(measurement_variance=-1), "measurement_variance must be a positive number"),
        (dict(rate_weight=0.0, output_weight=0.0), "Hessian is singular"),
        (dict(terminal_cost="dare", rate_weight=[0.1, 0.0, 0.1]), "needs rate_weight > 0"),
    ],
)
def test_constructor_rejects_bad_settings(kwargs, message):
    kwargs = dict(kwargs)
    dt = kwargs.pop("dt", DT)
    with pytest.raises(ValueError, match=message):
        LinearMPC(P, dt, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(horizon=2.5), "horizon must be a positive integer, got 2.5"),
        (dict(control_horizon="2"), "control_horizon must be a positive integer"),
        (dict(dt="0.05"), "dt must be a positive number"),
        (dict(slack_weight=None), "slack_weight must be a positive number"),
    ],
)
def test_constructor_rejects_wrong_types_with_type_error(kwargs, message):
    kwargs = dict(kwargs)
    dt = kwargs.pop("dt", DT)
    with pytest.raises(TypeError, match=message):
        LinearMPC(P, dt, **kwargs)


@pytest.mark.parametrize("backend", ["qp", "cvxpy"])
def test_unknown_solver_option_is_named_with_the_valid_ones(backend):
    with pytest.raises(ValueError, match=r"unknown solver option\(s\) 'bogus'.*valid options"):
        LinearMPC(P, DT, backend=backend, solver_options={"bogus": 1})


def test_constructor_rejects_bad_models():
    with pytest.raises(TypeError, match="control.StateSpace"):
        LinearMPC(ct.tf([1], [1, 1]), DT)
    with pytest.raises(ValueError, match=r"discrete model has dt=0.1 s but dt=0.05 s"):
        LinearMPC(ct.sample_system(P, 0.1), DT)
    with pytest.raises(ValueError, match="direct feedthrough"):
        LinearMPC(ct.ss(P.A, P.B, P.C, np.eye(3)), DT)


@pytest.mark.parametrize(
    ("y", "r", "message"),
    [
        (np.zeros(2), np.zeros(3), r"y must have shape \(3,\)"),
        (np.zeros((3, 1)), np.zeros(3), r"y must have shape \(3,\)"),
        ([0, np.nan, 0], np.zeros(3), "y must be finite"),
        (np.zeros(3), np.zeros(4), r"r must have shape \(3,\) .* or \(k, 3\)"),
        (np.zeros(3), np.zeros((0, 3)), r"r must have shape"),
        (np.zeros(3), np.zeros((4, 2)), r"r must have shape"),
        (np.zeros(3), [0, 0, np.inf], "r must be finite"),
        (np.zeros(3), [[0, 0, 0], [0, np.nan, 0]], "r must be finite"),
        ("abc", np.zeros(3), "y must be 3 numbers"),
    ],
)
def test_step_rejects_bad_signals(y, r, message):
    ctrl = LinearMPC(P, DT)
    with pytest.raises(ValueError, match=message):
        ctrl.step(y, r)


# --------------------------------------------------------------------------- failure
@pytest.mark.parametrize(("backend", "solver"), [("qp", "DAQP"), ("cvxpy", "CLARABEL"),
                                                   ("cvxpy", "OSQP")])
def test_infeasible_limits_raise_solver_error_naming_the_status(backend, solver):
    # from u(k-1) = 0 the rate limit cannot reach the input window [1, 2] in m = 2 moves
    kwargs = {"cvxpy_solver": solver} if backend == "cvxpy" else {}
    ctrl = LinearMPC(P, DT, u_min=1.0, u_max=2.0, du_max=0.1, backend=backend, **kwargs)
    with pytest.raises(MPCSolverError, match="infeasible") as info:
        ctrl.step(np.zeros(3), np.zeros(3))
    assert isinstance(info.value, RuntimeError)
    assert info.value.solver == solver
    assert "infeasible" in info.value.status
    assert solver in str(info.value)


def test_daqp_failure_status_is_reported():
    ctrl = LinearMPC(P, DT)
    ctrl.step(np.zeros(3), np.zeros(3))  # sets the DAQP model up
    failing = mock.Mock()
    failing.solve.return_value = (np.zeros(6), 0.0, -4, {})
    with mock.patch.object(ctrl.fast_path.solver, "model", failing):
        with pytest.raises(MPCSolverError, match="iteration limit") as info:
            ctrl.step(np.zeros(3), np.zeros(3))
    assert info.value.status == "iteration limit"
    # the controller recovers on the next step (cold start)
    ctrl.step(np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("backend", ["qp", "cvxpy"])
def test_reset_can_start_from_a_known_state(backend):
    from deltalib.paper import controller

    a = controller(backend=backend)
    x0 = np.linspace(0.1, 0.6, a.nx_plant)
    a.reset(x_pred=x0, u_prev=[0.2, -0.1, 0.3])
    np.testing.assert_allclose(a.predicted_state[: a.nx_plant], x0)
    np.testing.assert_allclose(a.disturbance_estimate, 0.0)
    np.testing.assert_allclose(a.last_input, [0.2, -0.1, 0.3])
    u1 = a.step(np.zeros(3), np.zeros(3))
    # the same start, reached by the other backend, gives the same first input
    b = controller(backend="cvxpy" if backend == "qp" else "qp")
    b.reset(x_pred=x0, u_prev=[0.2, -0.1, 0.3])
    np.testing.assert_allclose(u1, b.step(np.zeros(3), np.zeros(3)), atol=1e-6)
    # and a plain reset forgets it
    a.reset()
    np.testing.assert_allclose(a.predicted_state, 0.0)
    with pytest.raises(ValueError, match="x_pred must be"):
        a.reset(x_pred=np.zeros(2))
    with pytest.raises(ValueError, match="u_prev must be"):
        a.reset(u_prev=[np.nan, 0, 0])


# at p = 200 each cvxpy step takes 10-15 s: Clarabel factors a KKT matrix with the dense
# pre-stabilised rows (this is the case chapter 15 times only up to p = 40)
@pytest.mark.parametrize("p", [5, 20, 60, pytest.param(200, marks=pytest.mark.long)])
def test_prestabilised_condensing_matches_cvxpy_at_every_horizon(p):
    """Pre-stabilised condensing (the default when m = p) stays well conditioned and
    gives the same inputs as the cvxpy problem, with binding limits, up to p = 200."""
    fast = controller(horizon=p, control_horizon=p)
    slow = controller(horizon=p, control_horizon=p, backend="cvxpy")
    assert fast.condensing == "prestabilised"
    assert np.linalg.cond(fast.hessian) < 100
    for k in range(6):
        y = np.array([0.3 * k, 0.0, -0.2 * k])
        r = np.array([10.0, -5.0, 3.0])
        np.testing.assert_allclose(fast.step(y, r), slow.step(y, r), atol=1e-6)
    np.testing.assert_allclose(fast.last_solution.u, slow.last_solution.u, atol=1e-6)
    assert fast.last_solution.cost == pytest.approx(slow.last_solution.cost, rel=1e-6)


@pytest.mark.parametrize("terminal", [None, "dare"])
def test_prestabilised_and_plain_condensing_give_the_same_optimum(terminal):
    kw = dict(horizon=12, control_horizon=12, terminal_cost=terminal, y_max=8.0)
    a = controller(condensing="prestabilised", **kw)
    b = controller(condensing="plain", **kw)
    rng = np.random.default_rng(3)
    for _ in range(8):
        y, r = rng.normal(size=3), rng.normal(scale=10, size=3)
        np.testing.assert_allclose(a.step(y, r), b.step(y, r), atol=1e-6)
    assert a.last_solution.slack == pytest.approx(b.last_solution.slack, abs=1e-6)


def test_long_plain_horizon_names_conditioning_not_weights():
    with pytest.raises(ValueError, match="numerically singular.*unstable.*prestabilised"):
        controller(horizon=100, control_horizon=100, condensing="plain")


def _nominal_run(ctrl, x0, r, n):
    """The controller on its own (discrete) model, estimator started at the true state."""
    A, B, C = ctrl.plant_discrete
    ctrl.reset(x_pred=x0)
    x, costs, us = np.array(x0, dtype=float), [], []
    for _ in range(n):
        u = ctrl.step(C @ x, r)
        costs.append(ctrl.last_solution.cost)
        us.append(u)
        x = A @ x + B @ u
    return np.array(costs), np.array(us), x


@pytest.mark.parametrize("backend", ["qp", "cvxpy"])
def test_terminal_constraint_backends_agree_and_the_set_holds(backend):
    kw = dict(horizon=8, control_horizon=8, terminal_cost="dare", terminal_constraint=True)
    a = controller(**kw)
    b = controller(backend="cvxpy", **kw) if backend == "qp" else controller(**kw)
    assert a.qp.terminal_set is not None and a.qp.n_upper >= len(a.qp.terminal_set[1])
    rng = np.random.default_rng(5)
    for _ in range(6):
        y, r = rng.normal(size=3), rng.normal(scale=8, size=3)
        np.testing.assert_allclose(a.step(y, r), b.step(y, r), atol=1e-6)
    # the planned terminal state lies in the set (deviation from the target)
    qp, sol = a.qp, a.last_solution
    X0 = np.concatenate([sol.x_hat, sol.u[0] - sol.du[0] - a.u_nominal])
    lo, hi = qp.bounds(np.concatenate([X0, (sol.reference - a.y_nominal).ravel(), [1.0]]))
    z = np.linalg.lstsq(qp.prediction.D_z, sol.du.ravel() - qp.prediction.D_x @ X0,
                        rcond=None)[0]
    rows = qp.A_con[:, : z.size] @ z
    assert np.all(rows <= hi + 1e-6)


def test_terminal_constraint_nominal_cost_decreases_and_stays_feasible():
    """Recursive feasibility and the value function as a Lyapunov function, on the
    nominal model from a feasible start with tight torque limits."""
    ctrl = controller(horizon=12, control_horizon=12, terminal_cost="dare",
                      terminal_constraint=True, u_min=-1.0, u_max=1.0, disturbance_model=None)
    x0 = np.zeros(ctrl.nx_plant)
    x0[:3] = [0.02, -0.01, 0.015]
    costs, us, x = _nominal_run(ctrl, x0, np.zeros(3), 40)
    assert np.all(np.diff(costs) <= 1e-7 * max(1.0, costs[0]))
    assert np.abs(us).max() <= 1.0 + 1e-9
    assert np.abs(x).max() < 1e-3 * np.abs(x0).max() + 1e-9


def test_terminal_constraint_needs_its_settings():
    with pytest.raises(ValueError, match='needs terminal_cost="dare"'):
        controller(horizon=6, control_horizon=6, terminal_constraint=True)
    with pytest.raises(ValueError, match="control_horizon = horizon"):
        controller(terminal_cost="dare", terminal_constraint=True)
    with pytest.raises(ValueError, match="cannot be computed"):
        controller(horizon=6, control_horizon=6, terminal_cost="dare", terminal_constraint=True,
                   u_min=None, u_max=None, du_max=None)
    with pytest.raises(ValueError, match="smaller terminal_margin"):
        controller(horizon=6, control_horizon=6, terminal_cost="dare", terminal_constraint=True,
                   terminal_margin=3.0)


def test_a_badly_scaled_reference_is_named_as_such_not_as_rate_limits():
    ctrl = controller(du_max=None, backend="cvxpy")
    try:
        ctrl.step(np.zeros(3), np.full(3, 1e6))
    except MPCSolverError as exc:
        assert "rate limits" not in str(exc) and "badly scaled" in str(exc)
    fast = controller(du_max=None)
    np.testing.assert_allclose(fast.step(np.zeros(3), np.full(3, 1e6)), 2.5)


def test_auto_condensing_gives_cvxpy_the_plain_form_while_it_is_well_conditioned():
    """cvxpy solves the plain form about twice as fast; long horizons stay pre-stabilised."""
    from deltalib.mpc.controller import PLAIN_CONDITION_LIMIT

    short = controller(horizon=10, control_horizon=10, backend="cvxpy")
    long = controller(horizon=60, control_horizon=60, backend="cvxpy")
    fast = controller(horizon=10, control_horizon=10)
    assert short.condensing == "plain" and fast.condensing == "prestabilised"
    eig = np.linalg.eigvalsh(short.qp.H)
    assert eig[-1] / eig[0] < PLAIN_CONDITION_LIMIT
    assert long.condensing == "prestabilised"
    y, r = np.array([5.0, 10.0, 0.0]), np.array([20.0, -10.0, 15.0])
    for _ in range(5):
        a, b = short.step(y, r), fast.step(y, r)
        assert np.allclose(a, b, atol=1e-6)
