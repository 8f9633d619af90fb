"""The benchmark measures what it says: every method solves the same QP.

Correctness only; nothing here asserts a time (the machine is shared and noisy).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from deltalib import realtime as bench
from deltalib.dynamics import nonlinear_plant
from deltalib.mpc import LinearMPC
from deltalib.paper import paper_model
from deltalib.simulation import simulate


@pytest.fixture(scope="module")
def rec():
    return bench.record_closed_loop(bench.HORIZON, 40)


def test_the_limits_bind_in_the_benchmark_run(rec):
    assert np.isclose(np.abs(rec.u).max(), bench.TORQUE_LIMIT)  # torque limit active
    assert np.isclose(np.abs(np.diff(rec.u, axis=0)).max(), 1.5)  # rate limit active


def test_fast_path_qp_data_is_the_readable_qp(rec):
    ctrl = bench.make_controller()
    for k in range(10):
        buf = ctrl.fast_path.buf  # the buffers this step uses
        ctrl.step(rec.y[k], rec.r[k])
        f, lo, hi = bench.qp_data(ctrl, rec.x_hat[k], rec.u_prev[k], rec.rvec[k])
        np.testing.assert_allclose(buf.f, f, rtol=1e-10, atol=1e-8)
        np.testing.assert_array_equal(np.isinf(buf.lo), np.isinf(lo))
        np.testing.assert_allclose(buf.lo, lo, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(buf.hi, hi, rtol=1e-10, atol=1e-10)


def test_floor_and_fast_path_give_the_same_first_input(rec):
    ctrl = bench.make_controller()
    qp = bench.BareQP(ctrl, rec.f[0], rec.lo[0], rec.hi[0])
    u = np.array([bench.first_input(ctrl, qp.solve(rec.f[k], rec.lo[k], rec.hi[k]),
                                    rec.x_hat[k], rec.u_prev[k])
                  for k in range(len(rec.y))])
    np.testing.assert_allclose(u, rec.u, atol=1e-6)


def test_fast_and_cvxpy_paths_agree_on_the_benchmark_run(rec):
    ccv = bench.make_controller(backend="cvxpy")
    u = np.array([ccv.step(y, r) for y, r in zip(rec.y, rec.r, strict=True)])
    np.testing.assert_allclose(u, rec.u, atol=1e-6)


def test_cvxpy_parameter_rebuilt_and_sparse_problems_agree(rec):
    ctrl = bench.make_controller()
    par = bench.CvxpyParameterProblem(ctrl)
    sparse = bench.sparse_cvxpy_problem(ctrl)
    assert par.problem.is_dpp() and sparse.problem.is_dpp()
    for k in (0, 1, 31):
        args = (rec.x_hat[k], rec.u_prev[k], rec.rvec[k])
        np.testing.assert_allclose(par.step(*args), rec.u[k], atol=1e-6)
        np.testing.assert_allclose(sparse.step(*args), rec.u[k], atol=1e-6)
        np.testing.assert_allclose(bench.cvxpy_rebuilt_step(ctrl, *args), rec.u[k], atol=1e-6)


def test_python_control_solves_the_same_problem():
    rec3 = bench.record_closed_loop(3, 2)
    ctrl = bench.make_controller(3)
    u = bench.python_control_step(ctrl, rec3.x_hat[0], rec3.u_prev[0], rec3.r[0])
    np.testing.assert_allclose(u, rec3.u[0], atol=1e-3)  # SLSQP's tolerance


def test_table_stages_and_scaling_run_and_agree():
    result = bench.benchmark_table(5, n_steps=8, repeats=2, cvxpy_repeats=1, rebuilt_steps=2,
                                   python_control_steps=0)
    assert max(result["max_u0_difference"].values()) < 1e-6
    text = bench.format_table(result)
    assert "floor" in text and "fast path / floor" in text
    stages = bench.step_stages(5, n_steps=6, repeats=2)
    assert stages["readable vs fast max |du0|"] < 1e-6
    assert all(v > 0 for k, v in stages.items() if "max" not in k)
    sc = bench.horizon_scaling([3, 5], n_steps=4, repeats=1)
    assert sc["horizons"] == [3, 5]
    assert sc["condensed failure"] == ["", ""]
    assert all(len(v) == 2 and min(v) > 0 for k, v in sc.items()
               if k not in ("horizons", "condensed failure"))
    assert max(sc["max |du0| qp vs cvxpy"]) < 1e-6


def test_scaling_works_at_long_horizons_and_times_the_sparse_problem():
    """Pre-stabilised condensing: at p = 60 (where the plain condensed Hessian is
    numerically singular) the fast path runs, agrees with cvxpy and is well conditioned."""
    sc = bench.horizon_scaling([60], n_steps=3, repeats=1)
    assert np.isfinite(sc["fast path (qp)"][0]) and sc["condensed failure"][0] == ""
    assert sc["max |du0| qp vs cvxpy"][0] < 1e-6
    assert sc["Hessian condition number"][0] < 100
    assert np.isnan(sc["plain Hessian condition number"][0])
    assert sc["cvxpy sparse (states as variables)"][0] > 0


def test_condensed_flops():
    fl = bench.condensed_flops(20)
    assert fl["n"] == 60
    assert fl["linear_term"] == 2 * 60 * (9 + 3 + 60)
    assert fl["solve"] == 2 * 60 * 60


def test_last_solution_survives_later_steps(rec):
    ctrl = bench.make_controller()
    ctrl.step(rec.y[0], rec.r[0])
    sol = ctrl.last_solution
    kept = {k: np.array(getattr(sol, k)) for k in ("du", "u", "y", "reference", "x_hat")}
    ctrl.step(rec.y[1], rec.r[1])
    ctrl.step(rec.y[2], rec.r[2])
    for k, v in kept.items():
        np.testing.assert_array_equal(getattr(sol, k), v)
    np.testing.assert_allclose(sol.x_hat, rec.x_hat[0], atol=1e-9)
    assert ctrl.last_solution is not sol
    np.testing.assert_allclose(ctrl.last_solution.u[0], rec.u[2], atol=1e-12)


@pytest.mark.parametrize("nominal", [False, True])
def test_fast_path_with_soft_and_partial_limits_matches_the_readable_step(nominal):
    """The general rows of the fast path: soft one-sided output limits, an input with no
    limit, a terminal cost and a reference preview. The fast path is the readable step
    to round-off; Clarabel (cvxpy) agrees to its own accuracy."""
    kw = dict(horizon=8, control_horizon=4, u_min=[-1.0, -np.inf, -1.0],
              u_max=[1.0, np.inf, 0.8], du_max=[0.5, np.inf, 0.5], y_min=[-np.inf, -3.0, -5.0],
              y_max=[4.0, np.inf, 5.0], terminal_cost="dare", disturbance_model="input")
    if nominal:  # the model in deviations about an operating point, limits absolute
        kw.update(u_nominal=[0.2, -0.1, 0.3], y_nominal=[1.0, -2.0, 0.5],
                  u_min=[-0.8, -np.inf, -0.7], u_max=[1.2, np.inf, 1.1])
    qp = LinearMPC(paper_model(), 0.05, **kw)
    cv = LinearMPC(paper_model(), 0.05, backend="cvxpy", **kw)
    rd = bench.ReadableMPC(LinearMPC(paper_model(), 0.05, **kw))
    sysd = ct.sample_system(paper_model(), 0.05)
    x = np.zeros(sysd.nstates)
    for k in range(25):
        y = np.asarray(sysd.C @ x).ravel()
        r = np.array([[6.0, -4.0, 2.0]] * 3 + [[0.0, 0.0, 0.0]] * 2) if k % 10 < 5 else [1, 2, 3]
        u1, u2, u3 = qp.step(y, r), cv.step(y, r), rd.step(y, r)
        np.testing.assert_allclose(u1, u3, atol=1e-9)
        np.testing.assert_allclose(u1, u2, atol=2e-5)
        s1, s3 = qp.last_solution, rd.last_solution
        assert s1.slack == pytest.approx(s3.slack, abs=1e-9)
        assert s1.cost == pytest.approx(s3.cost, rel=1e-9, abs=1e-9)
        np.testing.assert_allclose(s1.reference, s3.reference)
        np.testing.assert_allclose(s1.y, s3.y, atol=1e-8)
        x = np.asarray(sysd.A @ x + sysd.B @ u1).ravel()


@pytest.mark.parametrize(("y", "r", "message"), [
    (np.array([0.0, np.nan, 0.0]), np.zeros(4), "y must be finite"),
    (np.array([0.0, 1e200, 0.0]), np.array([1e200, 0.0, 0.0]), None),  # overflow, not NaN
])
def test_fast_path_checks_in_the_readable_order(y, r, message):
    ctrl = LinearMPC(paper_model(), 0.05)
    if message is None:
        with np.errstate(all="ignore"):
            try:
                ctrl.step(y, r)
            except Exception as exc:  # noqa: BLE001 - only a ValueError about y/r is wrong
                assert not isinstance(exc, ValueError), exc
    else:
        with pytest.raises(ValueError, match=message):
            ctrl.step(y, r)


# --------------------------------------------------------------------- fixed-step integrators
@pytest.fixture(scope="module")
def robot_loop():
    from deltalib import DeltaRobot
    from deltalib.linear import linearize, operating_point

    robot = DeltaRobot.preset("book_default")
    theta0 = np.radians([30.0, 30.0, 30.0])
    op = operating_point(robot, theta=theta0)

    def run(**kw):
        ctrl = LinearMPC(linearize(robot, op), 0.001, horizon=10, output_weight=np.degrees(1.0),
                         u_nominal=op.tau, y_nominal=op.theta, disturbance_model="input",
                         measurement_variance=1e-4)
        return simulate(nonlinear_plant(robot), ctrl, theta0 + np.radians([3.0, -2.0, 1.0]),
                        0.04, x0=np.r_[theta0, np.zeros(3)], **kw)

    return run


def test_rk4_matches_the_adaptive_default_on_the_robot(robot_loop):
    ref = robot_loop()
    rk4 = robot_loop(integrator="rk4")
    assert np.degrees(np.abs(ref.y).max()) > 25  # the robot moved
    assert np.abs(ref.y - ref.y[0]).max() > 1e-3
    assert np.degrees(np.abs(rk4.x - ref.x)[:, :3].max()) < 1e-5
    assert np.abs(rk4.u - ref.u).max() < 1e-4
    rk4_2 = robot_loop(integrator="rk4", substeps=2)
    assert np.degrees(np.abs(rk4_2.x - ref.x)[:, :3].max()) < 1e-5
    rk2 = robot_loop(integrator="rk2")  # second order: cheaper, less accurate
    err2 = np.degrees(np.abs(rk2.x - ref.x)[:, :3].max())
    assert 1e-6 < err2 < 1e-2
    rk2_4 = robot_loop(integrator="rk2", substeps=4)  # error shrinks like h^2
    assert np.degrees(np.abs(rk2_4.x - ref.x)[:, :3].max()) < err2 / 8


def test_integrator_options_are_checked_and_ignored_for_linear_plants():
    plant = ct.ss([[0.0, 1.0], [-2.0, -0.5]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    ctrl = LinearMPC(plant, 0.1, horizon=5)
    a = simulate(plant, ctrl, [1.0], 1.0)
    b = simulate(plant, ctrl, [1.0], 1.0, integrator="rk4", substeps=3)
    np.testing.assert_array_equal(a.y, b.y)
    with pytest.raises(ValueError, match="integrator must be"):
        simulate(plant, ctrl, [1.0], 1.0, integrator="rk45")
    np.testing.assert_array_equal(simulate(plant, ctrl, [1.0], 1.0, integrator="rk2").y, a.y)
    with pytest.raises(ValueError, match="substeps must be a positive integer"):
        simulate(plant, ctrl, [1.0], 1.0, integrator="rk4", substeps=0)


@pytest.mark.parametrize("kind", ["gravity", None])
def test_nonlinear_loop_reports_its_factors(kind):
    loop = bench.nonlinear_loop(0.01, integrator="rk4", horizon=5, kind=kind)
    for key in ("real_time_factor", "controller_factor", "plant_factor", "mpc_factor"):
        assert np.isfinite(loop[key]) and loop[key] > 0
    assert loop["plant_calls"] == 40  # 10 intervals, 4 evaluations each
    assert loop["controller_step"] >= loop["mpc_step"] > 0
    assert loop["max_error_deg"] < 1.0
    assert loop["result"].t.shape == (11,)


def test_one_pose_table_and_batched_only_measure_the_same_functions():
    from deltalib.dynamics import mass_matrix

    th = np.radians([20.0, 25.0, 30.0])
    with bench.batched_only():
        slow = mass_matrix("book_default", th)
    np.testing.assert_allclose(mass_matrix("book_default", th), slow, rtol=1e-12, atol=1e-15)
    table = bench.one_pose_table(repeats=2, number=2, batch=4)
    assert {"public", "bare", "old", "batch"} <= set(table["mass_matrix"])
    assert all(v > 0 for v in table["forward_dynamics"]["public"])
    assert bench.spread_text([1.0, 2.0, 3.0], ".1f") == "2.0 [1.0-3.0]"


def test_loop_factors_compare_the_one_pose_and_batched_loops():
    out = bench.loop_factors(runs=1, duration=0.01)
    assert out["max_difference_deg"] < 1e-9
    for key in ("lean", "old"):
        assert out[key]["cpu_rtf"][0] > 0 and np.isfinite(out[key]["cpu_rtf"][0])
