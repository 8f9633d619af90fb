"""Tests of deltalib.mpc.stability: closed-loop runs, regions of attraction, multipliers."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from deltalib.mpc import LinearMPC
from deltalib.mpc.stability import (
    OUTCOMES,
    feasible,
    grid_states,
    nominal_run,
    region_of_attraction,
    soft_limit_multiplier,
)

# an unstable two-state plant (an inverted pendulum, linearised): poles at +-1 rad/s
PLANT = ct.ss([[0.0, 1.0], [1.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
DT = 0.1


def _mpc(**kw) -> LinearMPC:
    settings_ = dict(horizon=5, control_horizon=5, rate_weight=0.1, u_min=-1.0, u_max=1.0,
                     disturbance_model=None)
    settings_.update(kw)
    return LinearMPC(PLANT, DT, **settings_)


@pytest.fixture(scope="module")
def with_set() -> LinearMPC:
    return _mpc(terminal_cost="dare", terminal_constraint=True)


@pytest.fixture(scope="module")
def plain() -> LinearMPC:
    return _mpc()


def test_small_start_converges_with_decreasing_cost(with_set):
    run = nominal_run(with_set, [0.05, 0.0], 150)
    assert run.outcome == "converged" and run.converged
    assert run.infeasible_at is None and run.message is None
    assert run.x.shape == (151, 2) and run.u.shape == (150, 1) and run.cost.shape == (150,)
    assert np.all(np.diff(run.cost) <= 1e-9 * max(1.0, run.cost[0]))
    assert np.all(np.abs(run.u) <= 1.0 + 1e-9)


def test_far_start_is_infeasible_with_terminal_constraint(with_set):
    run = nominal_run(with_set, [5.0, 5.0], 50)
    assert run.outcome == "infeasible" and run.infeasible_at == 0
    assert "infeasible" in run.message.lower()
    assert run.x.shape == (1, 2) and run.u.shape == (0, 1)
    assert not feasible(with_set, [5.0, 5.0])
    assert feasible(with_set, [0.05, 0.0])


def test_without_terminal_constraint_the_qp_is_always_feasible_but_the_loop_diverges(plain):
    # beyond the null-controllable bound |x1 + x2| < u_max / 1 of the unstable mode
    run = nominal_run(plain, [3.0, 3.0], 300, bound=100.0)
    assert run.outcome == "diverged"
    assert np.abs(run.x[-1]).max() > 100.0
    assert feasible(plain, [3.0, 3.0])


def test_not_converged_when_the_run_is_too_short(with_set):
    assert nominal_run(with_set, [0.2, 0.0], 1, record_cost=False).outcome == "not converged"


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(x1=st.floats(-1.5, 1.5), x2=st.floats(-1.5, 1.5))
def test_recursive_feasibility_on_the_nominal_model(with_set, x1, x2):
    """Feasible at the start => feasible at every later step, and the cost decreases."""
    run = nominal_run(with_set, [x1, x2], 60)
    assert run.outcome != "lost feasibility"
    if run.outcome != "infeasible":
        assert np.all(np.diff(run.cost) <= 1e-7 * max(1.0, run.cost[0]))


def test_region_of_attraction_contains_the_terminal_region_and_counts(with_set):
    pts = grid_states(2, (0, 1), np.linspace(-1.0, 1.0, 5), np.linspace(-1.0, 1.0, 4))
    roa = region_of_attraction(with_set, pts, 150)
    assert roa.states.shape == (20, 2) and roa.outcomes.shape == (20,)
    assert sum(roa.counts.values()) == 20 and list(roa.counts) == list(OUTCOMES)
    assert roa.fraction == pytest.approx(np.mean(roa.converged))
    assert np.all(roa.converged <= roa.feasible)
    assert np.all((roa.infeasible_at >= 0) == np.isin(roa.outcomes,
                                                      ["infeasible", "lost feasibility"]))
    assert 0 < roa.fraction < 1  # the corners are too far, the centre is fine
    assert roa.converged.reshape(5, 4)[2, 1] or roa.converged.reshape(5, 4)[2, 2]


def test_plant_mismatch_is_used(plain):
    A, B, _ = plain.plant_discrete
    run = nominal_run(plain, [0.1, 0.0], 5, plant=(A, 0.0 * B))  # no actuator
    free = [np.array([0.1, 0.0])]
    for _ in range(5):
        free.append(A @ free[-1])
    np.testing.assert_allclose(run.x, np.array(free))


def test_grid_states_order_and_fixed():
    pts = grid_states(3, (2, 0), [1.0, 2.0], [10.0, 20.0, 30.0], fixed=[7.0, 8.0, 9.0])
    assert pts.shape == (6, 3)
    np.testing.assert_array_equal(pts[1], [20.0, 8.0, 1.0])
    np.testing.assert_array_equal(pts[:, 1], 8.0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(dims=(0, 0)), "distinct"), (dict(dims=(0, 3)), "distinct"),
    (dict(first=[]), "empty"), (dict(fixed=[1.0]), "fixed"),
])
def test_grid_states_bad_input(kwargs, match):
    args = dict(n_states=3, dims=(0, 1), first=[0.0], second=[1.0])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        grid_states(**args)


def test_bad_input_raises(plain):
    with pytest.raises(ValueError, match="x0"):
        nominal_run(plain, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="finite"):
        nominal_run(plain, [np.nan, 0.0])
    with pytest.raises(ValueError, match="steps"):
        nominal_run(plain, [0.0, 0.0], 0)
    with pytest.raises(ValueError, match="tol"):
        nominal_run(plain, [0.0, 0.0], tol=-1.0)
    with pytest.raises(ValueError, match="shapes"):
        nominal_run(plain, [0.0, 0.0], plant=(np.eye(3), np.ones((3, 1))))
    with pytest.raises(TypeError, match="pair"):
        nominal_run(plain, [0.0, 0.0], plant=3)
    with pytest.raises(ValueError, match="shape"):
        region_of_attraction(plain, np.zeros((4, 3)))


def _soft(backend: str, rho: float) -> LinearMPC:
    return _mpc(backend=backend, y_max=0.5, slack_weight=rho, disturbance_model="output",
                u_min=-5.0, u_max=5.0)


def test_soft_limit_multiplier_is_the_exact_penalty_threshold():
    """Above the multipliers' sum the soft limit holds; below it, it is relaxed."""
    ref = _soft("cvxpy", 1e5)
    ref.step([0.0], [1.0])  # a reference beyond y_max: the limit binds
    lam = soft_limit_multiplier(ref)
    assert lam > 0 and ref.last_solution.slack <= 1e-8
    for backend in ("qp", "cvxpy"):
        above = _soft(backend, 1.5 * lam)
        above.step([0.0], [1.0])
        assert above.last_solution.slack <= 1e-7
        below = _soft(backend, 0.5 * lam)
        below.step([0.0], [1.0])
        assert below.last_solution.slack > 1e-4


def test_soft_limit_multiplier_errors(plain):
    with pytest.raises(ValueError, match="cvxpy"):
        soft_limit_multiplier(plain)
    with pytest.raises(ValueError, match="no output limits"):
        soft_limit_multiplier(_mpc(backend="cvxpy"))
    with pytest.raises(ValueError, match="step"):
        soft_limit_multiplier(_soft("cvxpy", 1e5))
