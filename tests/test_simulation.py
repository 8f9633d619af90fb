"""Tests of deltalib.simulation: the closed loop, its timing convention, both plant kinds."""

from __future__ import annotations

import importlib
import importlib.util

import control as ct
import matplotlib
import numpy as np
import pytest

from deltalib.mpc import LinearMPC
from deltalib.simulation import (
    OPTIONAL_CONTROLLER_ATTRIBUTES,
    Controller,
    SimulationResult,
    simulate,
    unit_from_name,
)
from deltalib.simulation import Recorder as SimRecorder
from deltalib.validation import MAX_SAMPLES

matplotlib.use("Agg")


class Recorder:
    """A fake controller: u = -K y + r-term, recording what it was given."""

    def __init__(self, dt, nu, ny, horizon=None, gain=0.5):
        self.dt = dt
        self.nu, self.ny = nu, ny
        if horizon is not None:
            self.horizon = horizon
        self.gain = gain
        self.calls = []
        self.resets = 0

    def step(self, y, r):
        self.calls.append((np.array(y), np.array(r)))
        r_now = np.atleast_2d(r)[0]
        return self.gain * (r_now[: self.nu] - np.asarray(y)[: self.nu])

    def reset(self):
        self.resets += 1
        self.calls.clear()


def first_order(name="lag"):
    return ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["u_Nm"], outputs=["y_deg"],
                 name=name)


def pendulum(g=9.81, length=1.0, damping=0.2):
    """A damped pendulum, theta measured from hanging down, torque input."""

    def f(t, x, u, params):
        return np.array([x[1], -g / length * np.sin(x[0]) - damping * x[1] + u[0]])

    def h(t, x, u, params):
        return np.array([x[0]])

    return ct.nlsys(f, h, states=["theta", "omega"], inputs=["tau_Nm"], outputs=["theta_rad"],
                    name="pendulum")


# --------------------------------------------------------------------------- convention
def test_timing_convention_on_a_linear_plant():
    plant = first_order()
    ctrl = Recorder(0.1, 1, 1)
    d = np.array([0.2])
    res = simulate(plant, ctrl, [1.0], 1.0, input_disturbance=d, x0=[0.5])
    assert isinstance(res, SimulationResult)
    n = 11
    assert res.t.shape == (n,) and res.y.shape == (n, 1) and res.u.shape == (n, 1)
    assert res.r.shape == (n, 1) and res.x.shape == (n, 1) and res.d.shape == (n, 1)
    np.testing.assert_allclose(res.t, 0.1 * np.arange(n))
    assert res.y[0, 0] == 0.5  # y[0] is measured at t[0] from x0
    # u[k] is computed from y[k] ...
    for k, (y, _) in enumerate(ctrl.calls):
        np.testing.assert_allclose(y, res.y[k])
    np.testing.assert_allclose(res.u[:, 0], 0.5 * (1.0 - res.y[:, 0]))
    # ... and held from t[k] to t[k+1]: the exact ZOH solution of x' = -x + u + d
    a = np.exp(-0.1)
    np.testing.assert_allclose(res.x[1:, 0], a * res.x[:-1, 0] + (1 - a) * (res.u[:-1, 0] + 0.2),
                               rtol=1e-12)
    np.testing.assert_allclose(res.r, 1.0)
    assert res.output_unit == "deg" and res.input_unit == "N m"


def test_reference_function_gives_preview_of_next_samples():
    plant = first_order()
    ctrl = Recorder(0.1, 1, 1, horizon=3)
    ref = lambda t: np.array([t])  # noqa: E731
    res = simulate(plant, ctrl, ref, 0.5)
    np.testing.assert_allclose(res.r[:, 0], res.t)  # r[k] is the reference at t[k]
    for k, (_, r) in enumerate(ctrl.calls):
        assert r.shape == (3, 1)
        np.testing.assert_allclose(r[:, 0], res.t[k] + 0.1 * np.arange(1, 4))
    ctrl2 = Recorder(0.1, 1, 1, horizon=3)
    simulate(plant, ctrl2, ref, 0.5, preview=False)
    for k, (_, r) in enumerate(ctrl2.calls):
        np.testing.assert_allclose(r, [0.1 * k])


def test_disturbance_function_is_sampled_and_held():
    plant = first_order()
    res = simulate(plant, Recorder(0.1, 1, 1, gain=0.0), [0.0], 0.3,
                   input_disturbance=lambda t: np.array([1.0 if t >= 0.1 else 0.0]))
    np.testing.assert_allclose(res.d[:, 0], [0, 1, 1, 1])
    a = np.exp(-0.1)
    np.testing.assert_allclose(res.x[:, 0], [0, 0, 1 - a, a * (1 - a) + 1 - a])


def test_controller_is_reset_before_the_run():
    ctrl = Recorder(0.1, 1, 1)
    simulate(first_order(), ctrl, [1.0], 0.2)
    simulate(first_order(), ctrl, [1.0], 0.2)
    assert ctrl.resets == 2 and len(ctrl.calls) == 3


def test_discrete_linear_plant():
    plantd = ct.sample_system(first_order(), 0.1)
    res_d = simulate(plantd, Recorder(0.1, 1, 1), [1.0], 1.0)
    res_c = simulate(first_order(), Recorder(0.1, 1, 1), [1.0], 1.0)
    np.testing.assert_allclose(res_d.y, res_c.y, atol=1e-12)


# --------------------------------------------------------------------------- with MPC
def test_linear_plant_with_linear_mpc():
    plant = ct.ss([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], [[0]], inputs=["u"],
                  outputs=["y_m"])
    ctrl = LinearMPC(plant, 0.05, horizon=20, u_min=-3, u_max=3)
    # the output-disturbance model rejects an input disturbance about as fast as the
    # plant's own poles (-1, -2 rad/s): 8 s
    res = simulate(plant, ctrl, [0.4], 8.0, input_disturbance=[0.3])
    assert abs(res.y[-1, 0] - 0.4) < 1e-4
    assert np.all(np.abs(res.u) <= 3 + 1e-9)
    np.testing.assert_allclose(res.u_max, [3.0])


def test_nonlinear_plant_matches_the_same_linear_plant():
    """ZOH integration of an nlsys equals the exact discretisation of the same system."""
    A = np.array([[0, 1], [-2, -0.5]])
    lin = ct.ss(A, [[0], [1]], [[1, 0]], [[0]])
    nl = ct.nlsys(lambda t, x, u, p: A @ x + np.array([0, u[0]]),
                  lambda t, x, u, p: x[:1], states=2, inputs=1, outputs=1)
    a = simulate(lin, LinearMPC(lin, 0.05, horizon=15), [0.4], 2.0, input_disturbance=[0.2])
    b = simulate(nl, LinearMPC(lin, 0.05, horizon=15), [0.4], 2.0, input_disturbance=[0.2])
    np.testing.assert_allclose(b.y, a.y, atol=1e-7)
    np.testing.assert_allclose(b.u, a.u, atol=1e-6)


def test_nonlinear_pendulum_with_mpc_on_its_linearisation():
    plant = pendulum()
    lin = ct.linearize(plant, [0.0, 0.0], [0.0])
    # outputs in rad: a measurement noise of 0.01 rad rather than the default 1 (rad!)
    ctrl = LinearMPC(lin, 0.05, horizon=20, output_weight=10.0, u_min=-12, u_max=12,
                     disturbance_model="input", measurement_variance=1e-4)
    # a large swing (60 deg), where sin(theta) is far from theta: offset-free anyway
    target = np.radians(60.0)
    res = simulate(plant, ctrl, [target], 6.0)
    assert abs(res.y[-1, 0] - target) < 1e-4
    assert np.all(np.abs(res.u) <= 12 + 1e-9)
    # the torque that holds it is the nonlinear one, g sin(theta)
    assert res.u[-1, 0] == pytest.approx(9.81 * np.sin(target), rel=1e-3)
    assert res.output_unit == "rad"


# --------------------------------------------------------------------------- the robot
def _dynamics_module():
    """deltalib.dynamics if it exists; an import error of an existing module fails."""
    if importlib.util.find_spec("deltalib.dynamics") is None:
        return None
    return importlib.import_module("deltalib.dynamics")  # raises if the module is broken


def test_robot_nonlinear_plant_with_linear_mpc():
    dynamics = _dynamics_module()
    if dynamics is None:
        pytest.skip("deltalib.dynamics does not exist yet")
    from deltalib import DeltaRobot
    from deltalib.linear import linearize, operating_point

    robot = DeltaRobot()
    theta0 = np.radians([30.0, 30.0, 30.0])
    op = operating_point(robot, theta=theta0)
    ctrl = LinearMPC(linearize(robot, op), 0.01, horizon=20, output_weight=np.degrees(1.0),
                     u_nominal=op.tau, y_nominal=op.theta, disturbance_model="input")
    target = theta0 + np.radians([5.0, -3.0, 4.0])
    res = simulate(dynamics.nonlinear_plant(robot), ctrl, target, 1.2,
                   x0=np.r_[theta0, np.zeros(3)])
    assert res.x.shape == (121, 6)
    assert np.degrees(np.abs(res.y[-1] - target)).max() < 0.01
    assert res.output_unit is None or res.output_unit == "rad"


# --------------------------------------------------------------------------- plot, errors
def test_plot_draws_outputs_inputs_limits_and_units():
    plant = ct.ss([[0, 1], [-2, -0.5]], [[0], [1]], [[1, 0]], [[0]], inputs=["T1"],
                  outputs=["phi1_deg"])
    res = simulate(plant, LinearMPC(plant, 0.05, u_min=-1, u_max=1), [2.0], 1.0,
                   input_unit="N m")
    fig = res.plot(title="test")
    ax_y, ax_u = fig.axes
    assert ax_y.get_ylabel() == "output [deg]"
    assert ax_u.get_ylabel() == "input [N m]"
    assert ax_u.get_xlabel() == "time [s]"
    assert len(ax_y.lines) == 2  # the output and its reference
    limits = [ln for ln in ax_u.lines if ln.get_linestyle() == ":"]
    assert sorted(ln.get_ydata()[0] for ln in limits) == [-1.0, 1.0]
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.parametrize(
    ("name", "unit"),
    [("phi1_deg", "deg"), ("theta2_rad", "rad"), ("tau_Nm", "N m"), ("x_m", "m"), ("T1", None)],
)
def test_unit_from_name(name, unit):
    assert unit_from_name(name) == unit


def test_simulate_rejects_bad_input():
    plant = first_order()
    with pytest.raises(TypeError, match="StateSpace or a control.NonlinearIOSystem"):
        simulate(ct.tf([1], [1, 1]), Recorder(0.1, 1, 1), [1.0], 1.0)
    with pytest.raises(ValueError, match=r"reference must have shape \(1,\)"):
        simulate(plant, Recorder(0.1, 1, 1), [1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="controller has nu=2 but the plant has 1"):
        simulate(plant, Recorder(0.1, 2, 1), [1.0], 1.0)
    with pytest.raises(ValueError, match="duration must be >= 0"):
        simulate(plant, Recorder(0.1, 1, 1), [1.0], -1.0)
    with pytest.raises(ValueError, match="x0 must be 1 finite numbers"):
        simulate(plant, Recorder(0.1, 1, 1), [1.0], 1.0, x0=[np.nan])
    with pytest.raises(ValueError, match="discrete plant has dt=0.2 s"):
        simulate(ct.sample_system(plant, 0.2), Recorder(0.1, 1, 1), [1.0], 1.0)
    with pytest.raises(ValueError, match=r"reference\(t=0\) must return 1 finite numbers"):
        simulate(plant, Recorder(0.1, 1, 1), lambda t: np.array([np.nan]), 1.0)
    with pytest.raises(TypeError, match="needs a dt attribute"):
        simulate(plant, object(), [1.0], 1.0)


def test_simulate_refuses_a_duration_with_too_many_samples():
    with pytest.raises(ValueError, match=r"1e\+13 samples, more than the 10,000,000") as info:
        simulate(first_order(), Recorder(0.1, 1, 1), [1.0], 1e12)
    assert "shorten the run" in str(info.value)
    # the limit itself is fine to reach but not to pass
    n = int(MAX_SAMPLES) - 1
    with pytest.raises(ValueError, match="more than"):
        simulate(first_order(), Recorder(1.0, 1, 1), [1.0], float(n + 1))


class TwoTorques:
    """A custom controller that returns two inputs whatever the plant has."""

    dt = 0.1

    def step(self, y, r):
        return np.array([1.0, 2.0])


def test_a_controller_returning_the_wrong_number_of_inputs_is_named():
    plant = ct.ss(-np.eye(3), np.eye(3), np.eye(3), np.zeros((3, 3)))
    with pytest.raises(ValueError) as info:
        simulate(plant, TwoTorques(), np.zeros(3), 1.0)
    message = str(info.value)
    assert "TwoTorques.step(y, r) at t=0 s returned 2 value(s)" in message
    assert "the plant has 3 input(s)" in message


def test_a_controller_returning_no_numbers_is_a_type_error():
    class Words(TwoTorques):
        def step(self, y, r):
            return "up"

    with pytest.raises(TypeError, match="Words.step.*returned str 'up', expected 1 numbers"):
        simulate(first_order(), Words(), [1.0], 1.0)


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "message"),
    [
        (("book_default", "CTRL", [1.0], 1.0), {}, TypeError, "nonlinear_plant"),
        (("PLANT", "book_default", [1.0], 1.0), {}, TypeError,
         "got the string 'book_default'"),
        (("PLANT", "CTRL", [1.0], "2 s"), {}, TypeError, "duration must be a number"),
        (("PLANT", "CTRL", [1.0], np.nan), {}, ValueError, "duration must be >= 0"),
        (("PLANT", "CTRL", "one", 1.0), {}, TypeError, "reference must be 1 numbers"),
        (("PLANT", "CTRL", [1.0], 1.0), {"x0": "zero"}, TypeError, "x0 must be 1"),
        (("PLANT", "CTRL", [1.0], 1.0), {"substeps": 2.0}, TypeError,
         "substeps must be a positive integer"),
        (("PLANT", "CTRL", [1.0], 1.0), {"input_disturbance": [1.0, 2.0]}, ValueError,
         r"input_disturbance must have shape \(1,\)"),
    ],
)
def test_simulate_names_wrong_types_and_values(args, kwargs, error, message):
    args = tuple(first_order() if a == "PLANT" else Recorder(0.1, 1, 1) if a == "CTRL" else a
                 for a in args)
    with pytest.raises(error, match=message):
        simulate(*args, **kwargs)


def test_a_controller_with_a_bad_dt_is_refused():
    ctrl = Recorder(0.1, 1, 1)
    ctrl.dt = -0.1
    with pytest.raises(ValueError, match="controller.dt must be a positive number"):
        simulate(first_order(), ctrl, [1.0], 1.0)
    ctrl.dt = "0.1"
    with pytest.raises(TypeError, match="controller.dt must be a positive number"):
        simulate(first_order(), ctrl, [1.0], 1.0)


def test_the_controller_protocol_documents_what_simulate_reads():
    doc = Controller.__doc__
    for name in ("dt", "step", *OPTIONAL_CONTROLLER_ATTRIBUTES):
        assert f"``{name}" in doc, name
    # a controller with only the required members runs
    res = simulate(first_order(), TwoTorques.__new__(type("Bare", (), {
        "dt": 0.1, "step": lambda self, y, r: np.zeros(1)})), [1.0], 0.3)
    assert res.u.shape == (4, 1) and res.u_min is None


def test_step_log_records_estimates_slack_and_time():
    ctrl = LinearMPC(first_order(), 0.1, horizon=5, disturbance_model="input")
    rec = SimRecorder(ctrl)
    res = simulate(first_order(), rec, [1.0], 1.0, input_disturbance=[0.3])
    assert len(rec.log) == res.t.size == len(rec.step_times)
    assert rec.disturbance.shape == (res.t.size, 1) and rec.slack.shape == (res.t.size,)
    assert rec.dt == ctrl.dt and rec.horizon == ctrl.horizon
    rec.reset()
    assert len(rec.log) == 0 and rec.disturbance.shape == (0, 0)
    with pytest.raises(TypeError, match="step"):
        SimRecorder(object())
