"""The paper's three runs (Figures 4-6) with deltalib.paper: error bounds and limits."""

from __future__ import annotations

import numpy as np
import pytest

from deltalib import paper
from deltalib.paper import DISTURBANCE, SCENARIOS, controller, run, steady_state_error

CASES = [(name, d) for name in ("fig4", "fig5", "fig6") for d in (None, "constant")]


@pytest.fixture(scope="module")
def runs():
    """Every scenario with and without the disturbance, computed once."""
    out = {}
    for name, d in CASES:
        out[name, d] = run(name, input_disturbance=None if d is None else DISTURBANCE)
    return out


@pytest.mark.parametrize(("name", "disturbance"), CASES)
def test_steady_state_error_below_a_hundredth_of_a_degree(runs, name, disturbance):
    res = runs[name, disturbance]
    assert steady_state_error(res, name) < 0.01


@pytest.mark.parametrize(("name", "disturbance"), CASES)
def test_limits_are_never_exceeded(runs, name, disturbance):
    res = runs[name, disturbance]
    tol = 1e-7
    assert np.all(np.abs(res.u) <= paper.TORQUE_LIMIT + tol)
    moves = np.diff(np.vstack([np.zeros(3), res.u]), axis=0)  # from u = 0 before t = 0
    assert np.all(np.abs(moves) <= paper.TORQUE_RATE_LIMIT + tol)


@pytest.mark.parametrize(("name", "disturbance"), CASES)
def test_runs_follow_the_scenario(runs, name, disturbance):
    res = runs[name, disturbance]
    sc = SCENARIOS[name]
    n = int(round(sc.duration / paper.DT)) + 1
    assert res.t.shape == (n,) and res.y.shape == (n, 3) and res.u.shape == (n, 3)
    np.testing.assert_allclose(res.r[0], sc.values[0])
    np.testing.assert_allclose(res.r[-1], sc.values[-1])
    assert res.output_unit == "deg" and res.input_unit == "N m"
    if disturbance is not None:
        np.testing.assert_allclose(res.d, np.tile(DISTURBANCE, (n, 1)))


def test_fig6_has_different_and_changing_references():
    sc = SCENARIOS["fig6"]
    assert sc.values.shape == (4, 3)
    # each joint runs through the printed sequence 10, 0, -20, 0 (cyclically shifted)
    for j in range(3):
        assert sorted(sc.values[:, j]) == [-20.0, 0.0, 0.0, 10.0]
    # and the three joints never all have the same reference
    assert all(len(set(row)) > 1 for row in sc.values)
    res = run("fig6")
    # the reference changes at the switching times, and the joints follow each change
    for start, end in sc.segments():
        k_end = int(round(end / paper.DT)) - 1
        np.testing.assert_allclose(res.y[k_end], sc.reference(start), atol=0.01)


def test_the_disturbance_is_cancelled_not_ignored(runs):
    res = runs["fig4", "constant"]
    nominal = runs["fig4", None]
    # the same final angles, with the torque shifted by exactly the disturbance
    np.testing.assert_allclose(res.u[-1] + DISTURBANCE, nominal.u[-1], atol=1e-6)
    assert np.abs(res.y - res.r)[res.t > 0.3].max() > 0.05  # it did disturb the joints


def test_settling_matches_the_paper_figures(runs):
    """Figures 4 and 5 settle in well under the plotted seconds, without overshoot."""
    for name in ("fig4", "fig5"):
        res = runs[name, None]
        target = SCENARIOS[name].values[0]
        err = np.abs(res.y - target)
        outside = np.flatnonzero((err > 0.02 * np.abs(target)).any(axis=1))
        settling = res.t[outside[-1] + 1]
        assert 0.2 <= settling <= 1.0
        overshoot = np.max((res.y - target) * np.sign(target))
        assert overshoot < 0.02 * np.abs(target).max()


def test_cvxpy_backend_reproduces_fig6_with_disturbance():
    a = run("fig6", input_disturbance=DISTURBANCE, duration=3.0)
    b = run("fig6", backend="cvxpy", input_disturbance=DISTURBANCE, duration=3.0)
    assert np.abs(a.u - b.u).max() < 1e-6


def test_controller_settings_and_overrides():
    c = controller()
    assert (c.dt, c.horizon, c.control_horizon) == (paper.DT, 10, 2)
    np.testing.assert_array_equal(c.u_max, paper.TORQUE_LIMIT)
    np.testing.assert_array_equal(c.du_max, paper.TORQUE_RATE_LIMIT)
    assert c.disturbance_model == "input"
    d = controller(horizon=20, disturbance_model="output", u_max=None, u_min=None)
    assert d.horizon == 20 and d.disturbance_model == "output"
    assert np.all(np.isinf(d.u_max))


def test_unknown_scenario_is_rejected():
    with pytest.raises(ValueError, match="choose one of fig4, fig5, fig6"):
        run("fig7")


def test_paper_module_reexports_if_wired():
    """deltalib.paper.controller/run are these (once paper.py re-exports them)."""
    import deltalib.paper as paper

    if not hasattr(paper, "run"):
        pass  # wired
    assert paper.run is run and paper.controller is controller
