"""Tests of deltalib.tuning: the clipped LQR, the recorder, step metrics and the grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib.mpc import LinearMPC
from deltalib.paper import DISTURBANCE, paper_model
from deltalib.simulation import SimulationResult, simulate
from deltalib.tuning import ClippedLQR, Recorder, run_step, summarize_run, tuning_grid

DT = 0.05


def test_clipped_lqr_without_limits_is_the_infinite_horizon_mpc():
    """With m = p and the Riccati terminal cost, an unconstrained MPC is the LQR."""
    plant = paper_model()
    r = np.array([5.0, -3.0, 2.0])
    lqr = simulate(plant, ClippedLQR(plant, DT, rate_weight=3.0), r, 1.0)
    mpc = LinearMPC(plant, DT, horizon=4, control_horizon=4, rate_weight=3.0,
                    terminal_cost="dare", disturbance_model=None)
    res = simulate(plant, mpc, r, 1.0)
    assert np.allclose(lqr.u, res.u, atol=1e-6)
    assert np.allclose(lqr.y[-1], r, atol=1e-3)


@settings(max_examples=20, deadline=None)
@given(limit=st.floats(0.2, 2.0), rate=st.floats(0.05, 1.0), step=st.floats(-30, 30))
def test_clipped_lqr_keeps_its_limits(limit, rate, step):
    plant = paper_model()
    ctrl = ClippedLQR(plant, DT, rate_weight=3.0, u_min=-limit, u_max=limit, du_max=rate)
    with np.errstate(all="ignore"):
        res = simulate(plant, ctrl, np.full(3, step), 0.5)
    moves = np.diff(np.vstack([np.zeros(3), res.u]), axis=0)
    assert np.all(np.abs(res.u) <= limit + 1e-12)
    assert np.all(np.abs(moves) <= rate + 1e-12)


def test_clipped_lqr_rejects_bad_arguments():
    plant = paper_model()
    with pytest.raises(ValueError, match="continuous"):
        ClippedLQR(plant.sample(DT), DT)
    with pytest.raises(ValueError, match="dt"):
        ClippedLQR(plant, -1.0)
    with pytest.raises(ValueError, match="rate_weight"):
        ClippedLQR(plant, DT, rate_weight=0.0)
    with pytest.raises(ValueError, match="u_max"):
        ClippedLQR(plant, DT, u_max=[1.0, 2.0])
    with pytest.raises(ValueError, match="u_min <= u_max"):
        ClippedLQR(plant, DT, u_min=1.0, u_max=0.0)
    with pytest.raises(TypeError, match="ClippedLQR: model must be a continuous-time"):
        ClippedLQR("book_default", DT)
    with pytest.raises(TypeError, match="ClippedLQR: dt must be a positive number"):
        ClippedLQR(plant, "0.05")
    with pytest.raises(TypeError, match="ClippedLQR: u_max must be a number or 3 numbers"):
        ClippedLQR(plant, DT, u_max="high")
    with pytest.raises(ValueError, match="ClippedLQR: output_weight must be >= 0"):
        ClippedLQR(plant, DT, output_weight=-1.0)


def test_clipped_lqr_uses_the_mpc_estimator_and_lqr():
    """The clipped LQR's parts are the MPC's: the Kalman filter and the stage-cost LQR."""
    import control as ct

    from deltalib.mpc import KalmanFilter, augmented_model
    from deltalib.mpc.formulation import QPWeights, lqr_move_gain

    plant = paper_model()
    ctrl = ClippedLQR(plant, DT, rate_weight=3.0)
    assert isinstance(ctrl.estimator, KalmanFilter)
    sysd = ct.c2d(plant, DT, method="zoh")
    A, B, C = (np.asarray(M) for M in (sysd.A, sysd.B, sysd.C))
    # the filter of control.dlqe with unit noise on the inputs and the outputs
    _, P, _ = ct.dlqe(A, np.eye(A.shape[0]), C, B @ B.T, np.eye(3))
    np.testing.assert_allclose(ctrl.estimator.covariance, P, rtol=1e-8, atol=1e-10)
    K, _ = lqr_move_gain(augmented_model(A, B, C, None),
                         QPWeights(np.ones(3), np.full(3, 3.0), np.zeros(3), np.zeros(3)))
    np.testing.assert_allclose(ctrl.gain, K)


def test_recorder_is_the_simulation_recorder():
    from deltalib import simulation

    assert Recorder is simulation.Recorder
    with pytest.raises(TypeError, match="step_deg must be one angle"):
        run_step(None)


def test_recorder_records_estimate_and_slack():
    res, rec = run_step(10.0, 2.0, input_disturbance=DISTURBANCE, record=True,
                        disturbance_model="input", y_max=[8.0, np.inf, np.inf])
    n = res.t.size
    assert rec.disturbance.shape == (n, 3)
    assert rec.slack.shape == (n,)
    assert np.all(rec.slack >= 0)
    # the input-disturbance estimate converges to the true torque
    assert np.allclose(rec.disturbance[-1], DISTURBANCE, atol=1e-3)
    # the wrapper forwards what simulate needs
    assert rec.dt == rec.controller.dt and rec.horizon == rec.controller.horizon
    assert np.all(rec.u_max == rec.controller.u_max)
    with pytest.raises(AttributeError):
        _ = rec.not_an_attribute
    rec.reset()
    assert rec.slack.size == 0 and rec.disturbance.shape == (0, 0)


def test_recorder_without_disturbance_model_records_empty_estimates():
    _, rec = run_step(5.0, 0.5, record=True, disturbance_model=None)
    assert rec.disturbance.shape[1] == 0
    with pytest.raises(TypeError, match="step"):
        Recorder(object())


def _result(y, u, r):
    y, u, r = (np.asarray(a, dtype=float).reshape(len(a), -1) for a in (y, u, r))
    n = y.shape[0]
    return SimulationResult(t=np.arange(n) * 0.1, y=y, u=u, r=r, x=np.zeros((n, 1)),
                            d=np.zeros_like(u), dt=0.1)


def test_step_metrics_on_a_known_response():
    y = [0, 5, 9, 10.5, 10.1, 9.95, 10.0, 10.0]
    u = [1.0, 0.5, -0.2, -0.1, 0.0, 0.0, 0.0, 0.0]
    m = summarize_run(_result(y, u, [10.0] * 8))
    assert m.settling_time == pytest.approx(0.4)  # within 0.2 from index 4 on
    assert m.overshoot == pytest.approx(0.5)
    assert m.peak_input == pytest.approx(1.0)
    assert m.peak_rate == pytest.approx(1.0)  # the first move, from 0
    assert m.steady_state_error == pytest.approx(0.0)
    assert m.settled


def test_step_metrics_negative_step_and_no_settling():
    y = [0, -5, -12, -15, -18, -21]
    m = summarize_run(_result(y, [0.0] * 6, [-10.0] * 6))
    assert m.overshoot == pytest.approx(11.0)
    assert math.isinf(m.settling_time) and not m.settled
    with pytest.raises(ValueError, match="tol"):
        summarize_run(_result(y, [0.0] * 6, [-10.0] * 6), tol=2.0)


def test_tuning_grid_shapes_and_metrics():
    grid = tuning_grid([5, 10], [0.1, 10.0, 100.0], step_deg=10.0, duration=1.0,
                       u_min=-0.6, u_max=0.6, du_max=0.4)
    assert len(grid) == 2 and all(len(row) == 3 for row in grid)
    for row, p in zip(grid, [5, 10], strict=True):
        for run, w in zip(row, [0.1, 10.0, 100.0], strict=True):
            assert run.horizon == p and run.rate_weight == w
            assert run.metrics.peak_input <= 0.6 + 1e-9
            assert run.result.y.shape == (21, 3)
    with pytest.raises(ValueError, match="grid"):
        tuning_grid([5], [0.1], horizon=3)


def test_run_step_rejects_a_bad_step():
    with pytest.raises(ValueError, match="three angles"):
        run_step([1.0, 2.0])
    with pytest.raises(ValueError, match="three angles"):
        run_step(float("nan"))
