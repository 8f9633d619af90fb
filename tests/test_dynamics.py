"""The dynamic model (equation 14) is one consistent mechanical system."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import deltalib.dynamics as dyn
import deltalib.kinematics as kin
from deltalib import DeltaRobot, UnreachableError, fk, ik, jacobian, sample_workspace
from deltalib.dynamics import (
    arm_inertia,
    coriolis,
    elbow_mass,
    forward_dynamics,
    gravity_stiffness,
    gravity_torque,
    inverse_dynamics,
    jacobian_derivative,
    kinetic_energy,
    mass_matrix,
    nonlinear_plant,
    platform_hessian,
    platform_mass,
    potential_energy,
    total_energy,
)

PRESETS = ("book_default", "abb_irb360")


@functools.cache
def _robot(name: str) -> DeltaRobot:
    return DeltaRobot.preset(name)


@functools.cache
def _poses(name: str) -> np.ndarray:
    return sample_workspace(_robot(name), 500, seed=3)[1]


rates = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array)


@st.composite
def poses(draw):
    name = draw(st.sampled_from(PRESETS))
    k = draw(st.integers(0, 499))
    return _robot(name), _poses(name)[k]


def _unit(i: int) -> np.ndarray:
    e = np.zeros(3)
    e[i] = 1.0
    return e


def test_lumped_masses():
    r = DeltaRobot()
    assert elbow_mass(r) == pytest.approx(0.05 + 0.5 * 0.10)
    assert platform_mass(r) == pytest.approx(0.30 + 3 * 0.5 * 0.10)
    assert platform_mass(r.with_payload(1.0)) == pytest.approx(platform_mass(r) + 1.0)
    assert arm_inertia(r) == pytest.approx(0.4 * 0.25**2 / 3 + 2e-3 + 0.10 * 0.25**2)


@settings(max_examples=100, deadline=None)
@given(poses())
def test_mass_matrix_symmetric_positive_definite(case):
    robot, theta = case
    m = mass_matrix(robot, theta)
    assert np.allclose(m, m.T, rtol=0, atol=1e-14)
    eig = np.linalg.eigvalsh(m)
    # at least the arms' own inertia in every direction
    assert eig.min() >= arm_inertia(robot) * (1 - 1e-12)


@settings(max_examples=100, deadline=None)
@given(poses())
def test_gravity_is_gradient_of_potential(case):
    robot, theta = case
    h = 1e-6
    grad = np.array([(potential_energy(robot, theta + h * _unit(i))
                      - potential_energy(robot, theta - h * _unit(i))) / (2 * h)
                     for i in range(3)])
    gam = gravity_torque(robot, theta)
    scale = max(1.0, np.abs(gam).max())
    assert np.allclose(grad, gam, rtol=0, atol=1e-7 * scale)


@settings(max_examples=100, deadline=None)
@given(poses())
def test_gravity_stiffness_is_jacobian_of_gravity(case):
    robot, theta = case
    h = 1e-6
    fd = np.column_stack([(gravity_torque(robot, theta + h * _unit(i))
                           - gravity_torque(robot, theta - h * _unit(i))) / (2 * h)
                          for i in range(3)])
    k = gravity_stiffness(robot, theta)
    assert np.allclose(k, k.T, rtol=0, atol=1e-10 * max(1.0, np.abs(k).max()))
    assert np.allclose(fd, k, rtol=0, atol=1e-6 * max(1.0, np.abs(k).max()))


@settings(max_examples=100, deadline=None)
@given(poses(), rates)
def test_kinetic_energy_is_quadratic_form_of_mass_matrix(case, thd):
    robot, theta = case
    t = kinetic_energy(robot, theta, thd)
    assert t == pytest.approx(0.5 * thd @ mass_matrix(robot, theta) @ thd, rel=1e-12, abs=1e-15)
    assert t >= 0


@settings(max_examples=100, deadline=None)
@given(poses(), rates, rates)
def test_forward_and_inverse_dynamics_are_inverses(case, thd, x):
    robot, theta = case
    tau = robot.torque_limit * x / 3
    thdd = forward_dynamics(robot, theta, thd, tau)
    assert np.allclose(inverse_dynamics(robot, theta, thd, thdd), tau, rtol=1e-10, atol=1e-9)
    back = forward_dynamics(robot, theta, thd, inverse_dynamics(robot, theta, thd, 10 * x))
    assert np.allclose(back, 10 * x, rtol=1e-9, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(poses(), rates, rates)
def test_inverse_dynamics_is_equation_14(case, thd, thdd):
    robot, theta = case
    tau = (mass_matrix(robot, theta) @ thdd + coriolis(robot, theta, thd) @ thd
           + gravity_torque(robot, theta))
    assert np.allclose(inverse_dynamics(robot, theta, thd, thdd), tau, rtol=1e-12, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(poses(), rates, rates)
def test_coriolis_is_lagrange_term(case, thd, thdd):
    """P thd = d/dt(M thd) - dT/dtheta - M thdd, by finite differences along a path."""
    robot, theta = case
    h = 1e-5

    def path(t):
        return theta + thd * t + 0.5 * thdd * t**2, thd + thdd * t

    (q1, v1), (q0, v0) = path(h), path(-h)
    ddt_mv = (mass_matrix(robot, q1) @ v1 - mass_matrix(robot, q0) @ v0) / (2 * h)
    dt_dq = np.array([(kinetic_energy(robot, theta + h * _unit(i), thd)
                       - kinetic_energy(robot, theta - h * _unit(i), thd)) / (2 * h)
                      for i in range(3)])
    expected = ddt_mv - dt_dq - mass_matrix(robot, theta) @ thdd
    got = coriolis(robot, theta, thd) @ thd
    scale = max(1e-3, np.abs(expected).max(), np.abs(ddt_mv).max())
    assert np.allclose(got, expected, rtol=0, atol=1e-6 * scale)


@settings(max_examples=60, deadline=None)
@given(poses(), rates)
def test_coriolis_factorisation_is_skew(case, thd):
    """With P = m_p J^T Jdot, Mdot - 2 P is skew-symmetric, and P is linear in thd."""
    robot, theta = case
    h = 1e-6
    speed = float(np.linalg.norm(thd))
    largest = float(np.abs(thd).max())  # no underflow, unlike the norm of tiny rates
    if largest > 1e-9:
        # Mdot along thd is linear in thd: difference along the unit direction, then
        # scale, so the quotient's round-off (about eps |M| / h) scales with the speed too
        d = thd / speed
        mdot = speed * (mass_matrix(robot, theta + h * d)
                        - mass_matrix(robot, theta - h * d)) / (2 * h)
        s = mdot - 2 * coriolis(robot, theta, thd)
        scale = max(np.abs(mdot).max(), 1e-3 * speed * np.abs(mass_matrix(robot, theta)).max())
        assert np.allclose(s, -s.T, rtol=0, atol=1e-6 * scale)
    else:  # P is linear in thd: at (nearly) zero speed it is (nearly) zero
        assert np.abs(coriolis(robot, theta, thd)).max() <= 1e3 * largest
    assert np.allclose(coriolis(robot, theta, 2 * thd), 2 * coriolis(robot, theta, thd),
                       rtol=1e-12, atol=1e-14)


@settings(max_examples=60, deadline=None)
@given(poses(), rates)
def test_jacobian_derivative_exact(case, thd):
    robot, theta = case
    h = 1e-6
    fd = (jacobian(robot, theta + h * thd) - jacobian(robot, theta - h * thd)) / (2 * h)
    jd = jacobian_derivative(robot, theta, thd)
    hess = platform_hessian(robot, theta)
    # roundoff of the difference quotient is about eps |J| / h = 1e-10
    scale = np.abs(hess).max() * np.abs(thd).max()
    assert np.allclose(jd, fd, rtol=0, atol=1e-8 + 1e-6 * scale)
    assert np.allclose(hess, np.swapaxes(hess, 1, 2), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", PRESETS)
def test_energy_conserved_in_free_motion(name):
    robot = _robot(name)
    theta0 = _poses(name)[11]
    x0 = np.concatenate([theta0, [0.5, -0.3, 0.2]])

    def rhs(t, x):
        return np.concatenate([x[3:], forward_dynamics(robot, x[:3], x[3:], np.zeros(3))])

    sol = solve_ivp(rhs, (0.0, 0.3), x0, rtol=1e-10, atol=1e-12)
    assert sol.success
    th, thd = sol.y[:3].T, sol.y[3:].T
    energy = total_energy(robot, th, thd)
    kinetic = kinetic_energy(robot, th, thd)
    # the robot really moves: energy is exchanged between T and V
    assert kinetic.max() - kinetic.min() > 0.5 * kinetic.max() > 0
    drift = (energy.max() - energy.min()) / kinetic.max()
    assert drift < 1e-8, f"relative energy drift {drift:.2e}"


@settings(max_examples=50, deadline=None)
@given(poses(), rates, rates)
def test_nonlinear_plant_rhs_is_forward_dynamics(case, thd, x):
    robot, theta = case
    sys = nonlinear_plant(robot)
    tau = x * robot.torque_limit / 3
    state = np.concatenate([theta, thd])
    dx = sys.dynamics(0.0, state, tau)
    assert np.allclose(dx[:3], thd, rtol=0, atol=0)
    assert np.allclose(dx[3:], forward_dynamics(robot, theta, thd, tau), rtol=1e-14, atol=1e-12)
    assert np.allclose(sys.output(0.0, state, tau), theta)


def test_nonlinear_plant_signals():
    sys = nonlinear_plant(DeltaRobot(), name="robot")
    assert sys.name == "robot"
    assert sys.state_labels == ["theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3"]
    assert sys.input_labels == ["tau1", "tau2", "tau3"]
    assert sys.output_labels == ["theta1", "theta2", "theta3"]


def test_batches_agree_with_single_poses():
    robot = _robot("book_default")
    th = _poses("book_default")[:4]
    thd = np.linspace(-1, 1, 12).reshape(4, 3)
    tau = np.ones((4, 3))
    for i in range(4):
        assert np.allclose(mass_matrix(robot, th)[i], mass_matrix(robot, th[i]))
        assert np.allclose(gravity_torque(robot, th)[i], gravity_torque(robot, th[i]))
        assert np.allclose(coriolis(robot, th, thd)[i], coriolis(robot, th[i], thd[i]))
        assert np.allclose(forward_dynamics(robot, th, thd, tau)[i],
                           forward_dynamics(robot, th[i], thd[i], tau[i]))
        assert kinetic_energy(robot, th, thd)[i] == pytest.approx(
            kinetic_energy(robot, th[i], thd[i]))
        assert potential_energy(robot, th)[i] == pytest.approx(potential_energy(robot, th[i]))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda r: mass_matrix(r, [0.1, 0.2]), "shape"),
        (lambda r: gravity_torque(r, [0.1, np.nan, 0.2]), "finite"),
        (lambda r: coriolis(r, [0.1, 0.2, 0.3], [0.0, 0.0]), "shape"),
        (lambda r: forward_dynamics(r, [0.1, 0.2, 0.3], [0.0] * 3, [np.inf, 0, 0]), "finite"),
        (lambda r: kinetic_energy(r, np.zeros((2, 3)), np.zeros(3)), "same shape"),
        (lambda r: potential_energy(r, np.zeros((3, 3, 3))), "shape"),
        (lambda r: nonlinear_plant("robot"), "unknown robot preset"),
    ],
)
def test_bad_inputs_raise_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call(DeltaRobot())


@pytest.mark.parametrize("call", [
    lambda r: inverse_dynamics(r, [0.1, 0.2, 0.3], [0.0] * 3, "abc"),
    lambda r: gravity_torque(r, None),
    lambda r: mass_matrix(r, [0.1, "x", 0.2]),
])
def test_not_numbers_raise_type_error(call):
    """The library's policy (deltalib.validation): a wrong type is a TypeError."""
    with pytest.raises(TypeError, match="numbers"):
        call(DeltaRobot())


def test_static_holding_torque_signs():
    """Horizontal arms, platform centred: every motor must push its arm up (tau < 0)."""
    robot = DeltaRobot()
    gam = gravity_torque(robot, np.zeros(3))
    assert np.all(gam < 0)
    assert np.allclose(gam, gam[0])



def test_parallel_singularity_is_a_clear_value_error(monkeypatch):
    """Where J_x is singular (jacobian raises LinAlgError) we raise a ValueError that says so."""
    import deltalib.dynamics as dyn

    robot = DeltaRobot()
    theta = np.array([2.02639499, 1.30326403, 2.026395])  # reached by a free fall
    assert np.abs(jacobian(robot, theta)).max() > 1e6  # J is nearly unbounded there

    def singular(robot, th):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(dyn, "jacobian", singular)
    monkeypatch.setattr(dyn, "_jacobian_at", lambda robot, th, p: singular(robot, th))
    for call in (lambda: dyn.mass_matrix(robot, theta),
                 lambda: dyn.forward_dynamics(robot, theta, np.zeros(3), np.zeros(3)),
                 lambda: dyn.gravity_torque(robot, np.stack([theta, theta]))):
        with pytest.raises(ValueError, match="singularity"):
            call()


# ------------------------------------------------------------ the one-pose path
# One pose of shape (3,) takes a hand-written path on Python floats; a batch (n, 3) takes
# the NumPy code. The same pose as a batch of one, theta[None], is the reference.
@st.composite
def reachable_poses(draw):
    """A robot (a preset, maybe carrying a payload) and random joint angles it can take:
    uniform within the joint limits, kept when fk has a solution on the knee-out branch."""
    robot = _robot(draw(st.sampled_from(PRESETS)))
    payload = draw(st.sampled_from([0.0, 0.0, 0.7, 2.5]))
    if payload:
        robot = robot.with_payload(payload)
    theta = np.array(draw(st.lists(st.floats(robot.theta_min, robot.theta_max),
                                   min_size=3, max_size=3)))
    try:
        back = ik(robot, fk(robot, theta[None])[0])
    except UnreachableError:
        back = np.full(3, np.nan)
    assume(np.allclose(back, theta, rtol=0, atol=1e-6))
    return robot, theta


fast_rates = st.lists(st.floats(-6.0, 6.0), min_size=3, max_size=3).map(np.array)


def _same(one, batch):
    """The one-pose result equals the batch-of-one result to 1e-12 of its size."""
    batch = batch[0]
    scale = max(float(np.abs(batch).max()), 1e-300)
    assert one.shape == batch.shape
    np.testing.assert_allclose(one, batch, rtol=1e-12, atol=1e-12 * scale)


@settings(max_examples=300, deadline=None)
@given(reachable_poses(), fast_rates, fast_rates, fast_rates)
def test_one_pose_path_agrees_with_the_batched_path(case, thd, x, thdd):
    robot, theta = case
    tau = robot.torque_limit * x / 6
    assert kin._kinematics_one(robot, *theta) is not None  # the hand-written path is taken
    b = (theta[None], thd[None], tau[None], thdd[None])
    _same(fk(robot, theta), fk(robot, b[0]))
    _same(jacobian(robot, theta), jacobian(robot, b[0]))
    _same(mass_matrix(robot, theta), mass_matrix(robot, b[0]))
    _same(gravity_torque(robot, theta), gravity_torque(robot, b[0]))
    _same(coriolis(robot, theta, thd), coriolis(robot, b[0], b[1]))
    _same(forward_dynamics(robot, theta, thd, tau), forward_dynamics(robot, *b[:3]))
    _same(inverse_dynamics(robot, theta, thd, thdd), inverse_dynamics(robot, b[0], b[1], b[3]))
    plant = nonlinear_plant(robot)
    _same(plant.dynamics(0.0, np.r_[theta, thd], tau),
          np.c_[b[1], forward_dynamics(robot, *b[:3])])


def test_one_pose_path_accepts_what_the_batched_path_accepts():
    """Lists, tuples, integer arrays and numeric strings are numbers of shape (3,) too."""
    robot = DeltaRobot()
    for theta in ([0.5, 0.4, 0.6], (0.5, 0.4, 0.6), np.array([1, 0, 1]), ["0.5", "0.4", "0.6"]):
        ref = np.asarray(theta, dtype=float)[None]
        _same(mass_matrix(robot, theta), mass_matrix(robot, ref))
        _same(forward_dynamics(robot, theta, [0.1, 0, 0], (1, 2, 3)),
              forward_dynamics(robot, ref, [[0.1, 0, 0]], [[1, 2, 3]]))


def _error(call):
    try:
        call()
    except Exception as exc:  # noqa: BLE001 - the error itself is what is compared
        return type(exc), str(exc)
    return None


_SHORT = DeltaRobot(base_radius=0.15, platform_radius=0.04, upper_arm=0.25, forearm=0.37)
_NEAR_SINGULAR = np.array([2.02639499, 1.30326403, 2.026395])  # J of order 1e7 there
_BAD_CALLS = {
    "short theta": lambda: mass_matrix(DeltaRobot(), [0.1, 0.2]),
    "NaN": lambda: gravity_torque(DeltaRobot(), [0.1, np.nan, 0.2]),
    "inf torque": lambda: forward_dynamics(DeltaRobot(), [0.1, 0.2, 0.3], [0.0] * 3,
                                           [np.inf, 0, 0]),
    "short rates": lambda: coriolis(DeltaRobot(), [0.1, 0.2, 0.3], [0.0, 0.0]),
    "text": lambda: inverse_dynamics(DeltaRobot(), [0.1, 0.2, 0.3], [0.0] * 3, "abc"),
    "complex": lambda: mass_matrix(DeltaRobot(), [1j, 0, 0]),
    "batch rates": lambda: coriolis(DeltaRobot(), [0.1, 0.2, 0.3], np.zeros((1, 3))),
    "forearms cannot meet": lambda: forward_dynamics(
        _SHORT, np.radians([49.3, -82.9, -165.2]), np.zeros(3), np.zeros(3)),
    "nearly in line": lambda: gravity_torque(_SHORT, [0.72498604, -0.73087548, 3.12406216]),
    "above the base": lambda: inverse_dynamics(
        _SHORT, np.radians([-72.1, -27.8, -169.8]), np.zeros(3), np.zeros(3)),
    "fk above the base": lambda: fk(_SHORT, np.radians([-72.1, -27.8, -169.8])),
    "jacobian cannot meet": lambda: jacobian(_SHORT, np.radians([49.3, -82.9, -165.2])),
    "fk joint limit": lambda: fk(DeltaRobot(), np.radians([95.0, 40.0, 40.0]),
                                 check_limits=True),
    "plant out of reach": lambda: nonlinear_plant(_SHORT).dynamics(
        0.0, np.r_[np.radians([49.3, -82.9, -165.2]), np.zeros(3)], np.zeros(3)),
    # not errors: at the edge of the hand-written path the batched one answers
    "near a singularity": lambda: forward_dynamics(DeltaRobot(), _NEAR_SINGULAR, np.zeros(3),
                                                   np.zeros(3)),
    "at the joint limit": lambda: fk(DeltaRobot(), np.radians([90.0, 40.0, 40.0]),
                                     check_limits=True),
}


@pytest.mark.parametrize("name", sorted(_BAD_CALLS))
def test_one_pose_errors_are_the_batched_errors(name, monkeypatch):
    """Each call gives the same outcome (the same error type and message, or the same
    result) with the hand-written path and with every pose sent to the batched code."""
    call = _BAD_CALLS[name]
    outcome = _error(call)
    try:
        result = call()
    except Exception:  # noqa: BLE001
        result = None
    monkeypatch.setattr(kin, "_one_pose", lambda x: None)
    monkeypatch.setattr(dyn, "_one_pose", lambda x: None)
    monkeypatch.setattr(dyn, "_kinematics_one", lambda *a: None)
    assert _error(call) == outcome
    if outcome is None:
        np.testing.assert_array_equal(result, call())
    else:  # not numbers are a TypeError (deltalib.validation's policy), the rest ValueError
        assert issubclass(outcome[0], TypeError if name in ("text", "complex") else ValueError)


def test_one_pose_path_steps_aside_near_a_parallel_singularity():
    """Where J_x is nearly singular the batched path (LAPACK) decides: same numbers."""
    robot = DeltaRobot()
    assert kin._kinematics_one(robot, *_NEAR_SINGULAR) is None
    np.testing.assert_array_equal(mass_matrix(robot, _NEAR_SINGULAR),
                                  mass_matrix(robot, _NEAR_SINGULAR[None])[0])


@settings(max_examples=60, deadline=None)
@given(reachable_poses(), fast_rates, fast_rates, st.sampled_from(["rk4", "rk2"]),
       st.integers(1, 3))
def test_plant_fixed_step_is_simulates_runge_kutta_to_the_bit(case, thd, x, method, n):
    """The plant's float integrator does simulate's arithmetic on its dynamics exactly."""
    from deltalib.simulation import _fixed_step

    robot, theta = case
    plant = nonlinear_plant(robot)
    x0, u = np.r_[theta, thd], robot.torque_limit * x / 6
    fast = plant.fixed_step(method, 0.0, x0, u, 1e-3, n)
    del plant.fixed_step  # simulate's own NumPy integrator on plant.dynamics
    np.testing.assert_array_equal(fast, _fixed_step(plant, method, 0.0, x0, u, 1e-3, n))


def test_plant_fixed_step_declines_what_it_cannot_do():
    plant = nonlinear_plant(DeltaRobot())
    x0, u = np.r_[_NEAR_SINGULAR, np.zeros(3)], np.zeros(3)
    assert plant.fixed_step("rk4", 0.0, x0, u, 1e-3, 1) is None  # near a singularity
    x1 = np.r_[np.radians([30.0, 30.0, 30.0]), np.zeros(3)]
    assert plant.fixed_step("euler", 0.0, x1, u, 1e-3, 1) is None
    assert plant.fixed_step("rk4", 0.0, x1.astype(np.float32), u, 1e-3, 1) is None
    assert plant.fixed_step("rk4", 0.0, x1, np.array([np.nan, 0, 0]), 1e-3, 1) is None


def test_a_preset_name_stands_for_its_robot_in_the_dynamics():
    import deltalib as dl

    th = np.radians([20.0, 25.0, 30.0])
    robot = dl.DeltaRobot.preset("abb_irb360")
    for func in (dl.mass_matrix, dl.gravity_torque):
        np.testing.assert_array_equal(func("abb_irb360", th), func(robot, th))
    np.testing.assert_array_equal(
        dl.forward_dynamics("abb_irb360", th, np.ones(3), np.zeros(3)),
        dl.forward_dynamics(robot, th, np.ones(3), np.zeros(3)))
    with pytest.raises(TypeError, match="preset name"):
        dl.mass_matrix(3.0, th)
    with pytest.raises(TypeError, match="preset name"):
        dl.nonlinear_plant(None)
