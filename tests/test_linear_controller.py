"""The MPC without active limits is the linear controller of unconstrained_controller()."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import deltalib as dl
from deltalib.mpc import closed_loop, input_loop, unconstrained_controller
from deltalib.paper import controller


def _mpc_inputs(mpc, y, r):
    mpc.reset()
    return np.array([mpc.step(y[k], r[k]) for k in range(len(y))])


def _ss_inputs(K, dt, y, r):
    res = ct.forced_response(K, T=np.arange(len(y)) * dt, U=np.hstack([y, r]).T)
    return np.atleast_2d(res.outputs).T


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    backend=st.sampled_from(["qp", "cvxpy"]),
    disturbance=st.sampled_from(["input", "output", None]),
    terminal=st.sampled_from([None, "dare"]),
    p=st.integers(3, 14),
    m_frac=st.floats(0.1, 1.0),
    seed=st.integers(0, 2**16),
)
def test_state_space_reproduces_step_without_active_limits(backend, disturbance, terminal,
                                                            p, m_frac, seed):
    m = max(1, int(round(m_frac * p)))
    mpc = controller(horizon=p, control_horizon=m, u_min=None, u_max=None, du_max=None,
                     disturbance_model=disturbance, terminal_cost=terminal, backend=backend)
    K = mpc.unconstrained_controller()
    assert K.dt == mpc.dt and K.ninputs == 6 and K.noutputs == 3
    assert K.nstates == mpc.nx + mpc.nu
    rng = np.random.default_rng(seed)
    n = 25
    y = rng.normal(scale=2.0, size=(n, 3))
    r = np.repeat(rng.normal(scale=5.0, size=(1, 3)), n, axis=0)
    r[n // 2:] = rng.normal(scale=5.0, size=3)  # a reference step half-way
    np.testing.assert_allclose(_mpc_inputs(mpc, y, r), _ss_inputs(K, mpc.dt, y, r),
                               atol=1e-6, rtol=1e-6)


def test_signals_are_named_and_the_function_equals_the_method():
    mpc = controller()
    K = unconstrained_controller(mpc)
    assert K.input_labels == [*mpc.output_names, *(f"r_{y}" for y in mpc.output_names)]
    assert K.output_labels == list(mpc.input_names)
    np.testing.assert_array_equal(K.A, mpc.unconstrained_controller().A)


def test_the_nominal_loop_is_stable_and_tracks_without_offset():
    mpc = controller()
    cl = closed_loop(mpc)
    assert np.abs(cl.poles()).max() < 1
    dc = ct.dcgain(cl)  # r -> [y; u]
    np.testing.assert_allclose(dc[:3], np.eye(3), atol=1e-6)  # offset-free
    # the loop transfer at the plant input: S + T = I at every frequency
    L = input_loop(mpc)
    z = np.exp(1j * 0.3)
    Lz = L(z)
    S = np.linalg.inv(np.eye(3) + Lz)
    np.testing.assert_allclose(S + Lz @ S, np.eye(3), atol=1e-9)


def test_closed_loop_matches_simulating_the_mpc_while_no_limit_binds():
    mpc = controller(u_min=None, u_max=None, du_max=None)
    cl = closed_loop(mpc)
    n = 40
    t = np.arange(n) * mpc.dt
    r = np.tile([2.0, -1.0, 0.5], (n, 1))
    resp = ct.forced_response(cl, T=t, U=r.T)
    sim = dl.simulate(dl.paper.paper_model(), mpc, r[0], t[-1])
    np.testing.assert_allclose(sim.y, resp.outputs[:3].T, atol=1e-6)
    np.testing.assert_allclose(sim.u, resp.outputs[3:].T, atol=1e-6)


def test_an_affine_law_is_refused_with_what_to_change():
    mpc = controller(input_weight=0.1, u_target=0.5)
    with pytest.raises(ValueError, match="u_target = u_nominal or input_weight = 0"):
        mpc.unconstrained_controller()


def test_closed_loop_checks_the_plant():
    mpc = controller()
    with pytest.raises(TypeError, match="control.StateSpace"):
        closed_loop(mpc, "paper")
    with pytest.raises(ValueError, match="same size"):
        closed_loop(mpc, ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(ValueError, match="sampled at"):
        closed_loop(mpc, ct.sample_system(dl.paper.paper_model(), 0.1))
