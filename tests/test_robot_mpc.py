"""Tests of deltalib.robot_mpc: MPC controllers for the nonlinear robot."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from deltalib import DeltaRobot, fk, jacobian, simulate
from deltalib.dynamics import gravity_torque, nonlinear_plant
from deltalib.linear import linearize
from deltalib.robot_mpc import (
    KINDS,
    MPC_DEFAULTS,
    JointTrajectory,
    RobotMPC,
    design_pose,
    gravity_budget,
    joint_trajectory,
    mpc_defaults,
    robot_controller,
    zoh,
)
from deltalib.trajectory import (
    joint_reference,
    joint_reference_function,
    pick_and_place,
    quintic,
)

DT = 0.01
ROBOT = DeltaRobot()
PLANT = nonlinear_plant(ROBOT)
THETA0 = design_pose(ROBOT)
#: A pose far from the design pose (the platform off-centre, arms spread).
FAR = np.radians([60.0, 20.0, 50.0])


def smooth_move(a, b, duration):
    """A joint reference from a to b with the quintic timing law (rad)."""
    a, b = np.asarray(a, float), np.asarray(b, float)

    def r(t):
        s, _, _ = quintic(t / duration)
        return a + s * (b - a)

    return r


def run(ctrl, reference, duration, start, plant=PLANT):
    # a looser integration tolerance than simulate's default keeps the tests fast; the
    # errors asserted (0.01 deg) are far above it
    return simulate(plant, ctrl, reference, duration, x0=np.r_[start, np.zeros(3)],
                    rtol=1e-6, atol=1e-9)


# --------------------------------------------------------------------------- each kind
@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_tracks_a_small_step_offset_free(kind):
    target = THETA0 + np.radians([3.0, -2.0, 2.5])
    ref = smooth_move(THETA0, target, 0.15) if kind == "feedforward" else target
    options = {"trajectory": ref} if kind == "feedforward" else {}
    ctrl = robot_controller(ROBOT, kind, dt=DT, horizon=20, **options)
    res = run(ctrl, ref, 0.6, THETA0)
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01
    assert np.all(np.abs(res.u) <= ROBOT.torque_limit + 1e-9)
    np.testing.assert_allclose(res.u_max, ROBOT.torque_limit)
    # at rest the torque is the one that holds the target
    np.testing.assert_allclose(res.u[-1], gravity_torque(ROBOT, target), atol=1e-3)


@pytest.mark.parametrize("kind", ["linear", "gravity", "ltv"])
def test_torque_limits_hold_at_every_step_when_they_bind(kind):
    target = THETA0 + np.radians([25.0, -15.0, 20.0])
    ctrl = robot_controller(ROBOT, kind, dt=DT, torque_limit=3.0)
    res = run(ctrl, target, 0.5, THETA0)
    assert np.all(np.abs(res.u) <= 3.0 + 1e-9)
    if kind == "gravity":  # the MPC's share |u - Gamma(y)| <= 3 - budget binds
        share = np.abs(res.u - gravity_torque(ROBOT, res.y)).max()
        assert share == pytest.approx(ctrl.mpc_limit, abs=1e-6)
    else:
        assert np.abs(res.u).max() > 3.0 - 1e-6  # the limit was reached
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.5  # and the move went on


def test_gravity_compensation_mpc_share_leaves_room_for_gravity():
    ctrl = robot_controller(ROBOT, "gravity")
    budget = gravity_budget(ROBOT)
    assert ctrl.mpc_limit == pytest.approx(ROBOT.torque_limit - budget)
    np.testing.assert_allclose(ctrl.mpc.u_max, ctrl.mpc_limit)
    assert budget > 1.0 * np.abs(gravity_torque(ROBOT, FAR)).max()


# --------------------------------------------------------------------------- away from theta0
def test_gravity_compensation_is_offset_free_far_from_the_design_point_without_integrators():
    """Without a disturbance model the linear MPC keeps the gravity-model error as an
    offset far from theta0; with gravity compensation there is none to keep."""
    target = FAR + np.radians(2.0)
    errors = {}
    for kind in ("linear", "gravity"):
        ctrl = robot_controller(ROBOT, kind, dt=DT, disturbance_model=None)
        res = run(ctrl, target, 0.5, FAR)
        errors[kind] = np.degrees(np.abs(res.y[-1] - target)).max()
    assert errors["linear"] > 0.2  # deg (0.9 deg measured)
    assert errors["gravity"] < 0.01
    assert errors["linear"] > 20 * errors["gravity"]


def test_the_linear_mpc_learns_the_gravity_error_as_a_disturbance():
    target = FAR + np.radians(2.0)
    est = {}
    for kind in ("linear", "gravity"):
        ctrl = robot_controller(ROBOT, kind, dt=DT)
        res = run(ctrl, target, 0.5, FAR)
        assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01  # both offset-free
        est[kind] = np.abs(ctrl.disturbance_estimate).max()
    # the linear model's holding torque is wrong by about 1 N m here; the gravity-
    # compensated MPC has nothing left to estimate
    assert est["linear"] > 0.5
    assert est["gravity"] < 0.05


def test_gravity_compensation_helps_with_a_slow_estimator():
    """With a slow disturbance estimate the linear MPC far from theta0 is still far from
    its target after 0.2 s; the gravity-compensated one has arrived."""
    target = FAR + np.radians(2.0)
    err = {}
    for kind in ("linear", "gravity"):
        ctrl = robot_controller(ROBOT, kind, dt=DT, disturbance_variance=1e-3)
        res = run(ctrl, target, 0.2, FAR)
        err[kind] = np.degrees(np.abs(res.y[-1] - target)).max()
    assert err["linear"] > 0.1  # deg (0.41 measured)
    assert err["linear"] > 10 * err["gravity"]  # (0.004 deg measured)


def test_ltv_relinearises_as_asked_and_tracks_far_away():
    target = FAR + np.radians(2.0)
    ctrl = robot_controller(ROBOT, "ltv", dt=DT, relinearize_every=5)
    res = run(ctrl, target, 0.3, FAR)
    assert ctrl.linearizations == 7  # steps 0, 5, ..., 30 of 31
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01
    ref_ctrl = robot_controller(ROBOT, "ltv", dt=DT, linearize_at="reference")
    res = run(ref_ctrl, target, 0.3, FAR)
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01


def test_estimator_starts_at_the_measured_pose_without_a_kick():
    """At rest at a pose away from theta0, asked to stay, the gravity-compensated and the
    LTV MPC apply exactly the holding torque (the linear one's model of it is wrong)."""
    for kind in ("gravity", "ltv"):
        ctrl = robot_controller(ROBOT, kind, dt=DT)
        u = ctrl.step(FAR, FAR)
        np.testing.assert_allclose(u, gravity_torque(ROBOT, FAR), atol=1e-6, err_msg=kind)
        ctrl.reset()
        assert ctrl.time == 0.0 and ctrl.step_times == []


# --------------------------------------------------------------------------- payload
@pytest.mark.parametrize("payload", [0.5])
def test_unknown_payload_is_rejected_offset_free(payload):
    plant = nonlinear_plant(ROBOT.with_payload(payload))
    target = THETA0 + np.radians([2.0, -1.0, 1.5])
    ctrl = robot_controller(ROBOT, "gravity", dt=DT)
    res = run(ctrl, target, 0.8, THETA0, plant=plant)
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01
    # the estimate is the payload's weight mapped to the joints, J^T m g e_z
    extra = payload * ROBOT.gravity * jacobian(ROBOT, target)[2]
    # (the disturbance acts on the joints: it is minus the extra holding torque)
    np.testing.assert_allclose(ctrl.disturbance_estimate, -extra, rtol=0.02)


# --------------------------------------------------------------------------- feedforward
def test_feedforward_tracks_a_pick_and_place_path_within_1_mm():
    path = pick_and_place(fk(ROBOT, THETA0) + [-0.15, 0.0, 0.0], move_time=0.5,
                          return_trip=False)
    ctrl = robot_controller(ROBOT, "feedforward", dt=DT, trajectory=path)
    ref = joint_reference_function(ROBOT, path)
    res = run(ctrl, ref, path.duration + 0.1, ref(0.0))
    err_mm = 1e3 * np.linalg.norm(fk(ROBOT, res.y) - path.position(res.t), axis=1)
    assert err_mm.max() < 1.0
    assert np.all(np.abs(res.u) <= ROBOT.torque_limit)
    assert ctrl.saturated_steps == 0
    # the feedforward does most of the work: the MPC's share is small
    assert np.abs(ctrl.last_feedforward - res.u[-1]).max() < 0.1


def test_joint_trajectory_from_a_path_has_exact_derivatives():
    path = pick_and_place(fk(ROBOT, THETA0), move_time=0.4, return_trip=False)
    traj = joint_trajectory(ROBOT, path)
    assert isinstance(traj, JointTrajectory) and traj.source == "exact"
    assert traj.duration == pytest.approx(0.4)
    h, t = 1e-5, 0.13
    th_m, thd_m, _ = traj(t - h)
    th, thd, thdd = traj(t)
    th_p, thd_p, _ = traj(t + h)
    np.testing.assert_allclose(thd, (th_p - th_m) / (2 * h), rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(thdd, (thd_p - thd_m) / (2 * h), rtol=1e-5, atol=1e-6)
    # the angles and rates are those of the one joint-reference builder
    th_j, thd_j = joint_reference(ROBOT, path, [t], derivatives=True)
    np.testing.assert_array_equal(th, th_j[0])
    np.testing.assert_array_equal(thd, thd_j[0])
    # a function of time: central differences agree with the exact derivatives
    fd = joint_trajectory(ROBOT, lambda s: traj(s)[0])
    assert fd.source == "central differences"
    for got, want in zip(fd(t), traj(t), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-3, atol=1e-4)
    # an array of samples
    t_s, th_s, thd_s, thdd_s = traj.samples(0.005)
    arr = joint_trajectory(ROBOT, th_s, dt=0.005)
    assert arr.source == "sampled" and arr.duration == pytest.approx(0.4)
    np.testing.assert_allclose(arr(0.2)[1], traj(0.2)[1], rtol=1e-2, atol=1e-3)
    np.testing.assert_allclose(arr(1.0)[1], 0.0)


def test_feedforward_accepts_an_array_trajectory():
    target = THETA0 + np.radians([4.0, 2.0, -3.0])
    move = smooth_move(THETA0, target, 0.2)
    samples = np.array([move(k * DT) for k in range(21)])
    ctrl = robot_controller(ROBOT, "feedforward", dt=DT, trajectory=samples)
    res = run(ctrl, move, 0.4, THETA0)
    assert np.degrees(np.abs(res.y - res.r)).max() < 0.1
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01


# --------------------------------------------------------------------------- helpers
def test_zoh_matches_scipy_expm():
    lin = linearize(ROBOT, FAR)
    for dt in (0.001, 0.01, 0.2):
        Ad, Bd = zoh(lin.A, lin.B, dt)
        M = np.zeros((9, 9))
        M[:6, :6], M[:6, 6:] = lin.A, lin.B
        E = scipy.linalg.expm(M * dt)
        np.testing.assert_allclose(Ad, E[:6, :6], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Bd, E[:6, 6:], rtol=1e-12, atol=1e-14)


def test_design_pose_is_symmetric_and_in_the_workspace():
    th = design_pose(ROBOT)
    assert th.shape == (3,) and np.ptp(th) < 1e-9
    assert ROBOT.theta_min < th[0] < ROBOT.theta_max


def test_defaults_scale_with_the_torque_limit():
    assert mpc_defaults(10.0) == MPC_DEFAULTS
    big = mpc_defaults(150.0)
    assert big["rate_weight"] == pytest.approx(MPC_DEFAULTS["rate_weight"] / 15)
    assert big["disturbance_variance"] == pytest.approx(MPC_DEFAULTS["disturbance_variance"] * 225)
    ctrl = robot_controller(DeltaRobot.abb_irb360(), "linear", rate_weight=1.0)
    np.testing.assert_allclose(ctrl.mpc.rate_weight, 1.0)  # an explicit value wins


def test_abb_preset_works():
    robot = DeltaRobot.abb_irb360()
    ctrl = robot_controller(robot, "gravity", dt=DT)
    target = ctrl.theta0 + np.radians(2.0)
    res = run(ctrl, target, 0.5, ctrl.theta0, plant=nonlinear_plant(robot))
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01
    assert np.all(np.abs(res.u) <= robot.torque_limit)


# --------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((ROBOT, "nonlinear"), {}, "kind must be one of"),
        (("robot", "gravity"), {}, "robot must be a DeltaRobot"),
        ((ROBOT, "feedforward"), {}, "needs the reference trajectory"),
        ((ROBOT, "gravity"), {"dt": -0.01}, "dt must be a positive"),
        ((ROBOT, "gravity"), {"horizon": 0}, "horizon must be a positive integer"),
        ((ROBOT, "gravity"), {"torque_limit": 0.0}, "torque_limit must be a positive"),
        ((ROBOT, "gravity"), {"u_max": 3.0}, "u_max is set by RobotMPC"),
        ((ROBOT, "gravity"), {"theta0": [0.1, 0.2]}, r"theta0 must have shape \(3,\)"),
        ((ROBOT, "gravity"), {"theta0": [0.1, np.nan, 0.2]}, "finite"),
        ((ROBOT, "gravity"), {"torque_limit": 2.0}, "leaving the MPC almost nothing"),
        ((ROBOT, "ltv"), {"relinearize_every": 0}, "relinearize_every must be a positive"),
        ((ROBOT, "ltv"), {"linearize_at": "path"}, "linearize_at must be"),
        ((ROBOT, "ltv"), {"terminal_cost": "dare"}, "does not take"),
        ((ROBOT, "feedforward"), {"trajectory": np.zeros((5, 2))}, r"shape \(n, 3\)"),
        ((ROBOT, "feedforward"), {"trajectory": "path"}, "must be a CartesianPath"),
        ((ROBOT, "feedforward"), {"trajectory": np.zeros((5, 3)), "dt": 0.0},
         "dt must be a positive number"),
    ],
)
def test_constructor_rejects_bad_input(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        RobotMPC(*args, **kwargs)


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((42, "gravity"), {}, "RobotMPC: robot must be a DeltaRobot"),
        ((ROBOT, "gravity"), {"dt": "0.01"}, "RobotMPC: dt must be a positive number"),
        ((ROBOT, "gravity"), {"horizon": 20.0}, "RobotMPC: horizon must be a positive integer"),
        ((ROBOT, "gravity"), {"torque_limit": "10"}, "RobotMPC: torque_limit must be"),
        ((ROBOT, "ltv"), {"relinearize_every": 1.5}, "relinearize_every must be a positive"),
        ((ROBOT, "gravity"), {"theta0": "zero"}, "RobotMPC: theta0 must be numbers"),
        ((ROBOT, "ltv"), {"control_horizon": 2.5}, "control_horizon must be a positive integer"),
    ],
)
def test_constructor_rejects_wrong_types_with_type_error(args, kwargs, message):
    with pytest.raises(TypeError, match=message):
        RobotMPC(*args, **kwargs)


def test_a_preset_name_stands_for_its_robot():
    by_name = robot_controller("book_default", "gravity", dt=DT, horizon=5)
    by_robot = robot_controller(DeltaRobot.preset("book_default"), "gravity", dt=DT, horizon=5)
    np.testing.assert_allclose(by_name.theta0, by_robot.theta0)
    np.testing.assert_allclose(by_name.step(FAR, FAR), by_robot.step(FAR, FAR))
    np.testing.assert_allclose(design_pose("book_default"), THETA0)
    assert gravity_budget("book_default") == gravity_budget(ROBOT)
    with pytest.raises(ValueError, match="abb_irb360"):
        design_pose("irb")


def test_ltv_core_starts_from_the_design_kalman_filter():
    """The LTV filter's start is KalmanFilter's covariance on the augmented model."""
    import control as ct

    from deltalib.mpc import KalmanFilter, augmented_model

    ctrl = robot_controller(ROBOT, "ltv", dt=DT, horizon=5)
    core = ctrl._ltv
    assert isinstance(core.design_filter, KalmanFilter)
    lin = linearize(ROBOT, ctrl.theta0)
    Ad, Bd = zoh(lin.A, lin.B, DT)
    model = augmented_model(Ad, Bd, lin.C, "input")
    np.testing.assert_array_equal(core.A, model.A)
    _, P, _ = ct.dlqe(model.A, np.eye(9), model.C, core._process_noise(), core.Rn)
    np.testing.assert_allclose(core.P0, P, rtol=1e-7, atol=1e-12)


def test_robot_mpc_records_each_step_in_its_step_log():
    ctrl = robot_controller(ROBOT, "gravity", dt=DT, horizon=5)
    for _ in range(3):
        ctrl.step(THETA0, THETA0)
    assert len(ctrl.log) == 3 and len(ctrl.step_times) == 3
    np.testing.assert_array_equal(ctrl.disturbance_history[-1], ctrl.disturbance_estimate)
    assert ctrl.log.disturbance.shape == (3, 3)
    ctrl.reset()
    assert len(ctrl.log) == 0 and ctrl.disturbance_history == []


def test_feedforward_that_needs_more_than_the_torque_limit_is_rejected():
    fast = smooth_move(THETA0, THETA0 + np.radians(40.0), 0.05)
    samples = np.array([fast(k * DT) for k in range(11)])
    with pytest.raises(ValueError, match="slow the trajectory down"):
        robot_controller(ROBOT, "feedforward", trajectory=samples)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(
    ("y", "r", "message"),
    [
        ([0.1, 0.1], [0.1, 0.1, 0.1], r"y must have shape \(3,\)"),
        ([0.1, np.nan, 0.1], [0.1, 0.1, 0.1], "finite"),
        ([0.1, 0.1, 0.1], [[0.1, 0.1]], r"r must have shape \(3,\) or \(k, 3\)"),
        ([0.1, 0.1, 0.1], [0.1, np.inf, 0.1], "finite"),
    ],
)
def test_step_rejects_bad_signals(kind, y, r, message):
    options = {"trajectory": lambda t: THETA0} if kind == "feedforward" else {}
    ctrl = robot_controller(ROBOT, kind, **options)
    with pytest.raises(ValueError, match=message):
        ctrl.step(y, r)


def test_plainly_finite_is_the_fast_paths_cheap_test():
    """True only for a float64 array of the exact shape with finite entries."""
    from deltalib.validation import plainly_finite

    good = np.ones((20, 3))
    assert plainly_finite(good, (20, 3)) and plainly_finite(np.zeros(3), (3,))
    assert not plainly_finite(good, (3, 20))
    assert not plainly_finite(good.astype(np.float32), (20, 3))
    assert not plainly_finite(good.tolist(), (20, 3))
    bad = good.copy()
    bad[7, 1] = np.nan
    assert not plainly_finite(bad, (20, 3))
    bad[7, 1] = np.inf
    assert not plainly_finite(bad, (20, 3))
    assert not plainly_finite(np.full(3, 1e200), (3,))  # overflow: the full check decides
