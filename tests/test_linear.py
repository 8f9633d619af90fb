"""The linearised robot (equation 15) and its operating points."""

from __future__ import annotations

import functools

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deltalib import DeltaRobot, fk, ik, sample_workspace
from deltalib.dynamics import forward_dynamics, gravity_torque, mass_matrix, nonlinear_plant
from deltalib.linear import OperatingPoint, holding_torque, linearize, operating_point

PRESETS = ("book_default", "abb_irb360")


@functools.cache
def _robot(name: str) -> DeltaRobot:
    return DeltaRobot.preset(name)


@functools.cache
def _poses(name: str) -> np.ndarray:
    return sample_workspace(_robot(name), 500, seed=5)[1]


@st.composite
def poses(draw):
    name = draw(st.sampled_from(PRESETS))
    return _robot(name), _poses(name)[draw(st.integers(0, 499))]


def _fd_jacobians(robot, theta0, tau0, h=1e-6):
    """Central finite differences of the state equation f(x, u) at (x0, u0)."""
    x0 = np.concatenate([theta0, np.zeros(3)])

    def f(x, u):
        return np.concatenate([x[3:], forward_dynamics(robot, x[:3], x[3:], u)])

    a = np.column_stack([(f(x0 + h * e, tau0) - f(x0 - h * e, tau0)) / (2 * h)
                         for e in np.eye(6)])
    b = np.column_stack([(f(x0, tau0 + h * e) - f(x0, tau0 - h * e)) / (2 * h)
                         for e in np.eye(3)])
    return a, b


@settings(max_examples=60, deadline=None)
@given(poses())
def test_linearize_equals_finite_differences(case):
    robot, theta0 = case
    sys = linearize(robot, theta0)
    a, b = _fd_jacobians(robot, theta0, holding_torque(robot, theta0))
    assert np.allclose(sys.A, a, rtol=0, atol=1e-6 * max(1.0, np.abs(a).max()))
    assert np.allclose(sys.B, b, rtol=0, atol=1e-6 * max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("k", [0, 17, 250])
def test_linearize_equals_ct_linearize(name, k):
    robot = _robot(name)
    op = operating_point(robot, theta=_poses(name)[k])
    ours = linearize(robot, op)
    theirs = ct.linearize(nonlinear_plant(robot), op.x, op.u, copy_names=True)
    # ct.linearize uses one-sided differences with eps = 1e-6: about 1e-6 relative
    for m in "ABCD":
        x, y = getattr(ours, m), getattr(theirs, m)
        assert np.allclose(x, y, rtol=0, atol=1e-5 * max(1.0, np.abs(y).max())), m
    assert ours.state_labels == theirs.state_labels
    assert ours.input_labels == theirs.input_labels
    assert ours.output_labels == theirs.output_labels


@settings(max_examples=60, deadline=None)
@given(poses())
def test_structure(case):
    robot, theta0 = case
    sys = linearize(robot, theta0)
    z, eye = np.zeros((3, 3)), np.eye(3)
    minv = np.linalg.inv(mass_matrix(robot, theta0))
    assert np.array_equal(sys.A[:3, :3], z) and np.array_equal(sys.A[:3, 3:], eye)
    assert np.array_equal(sys.A[3:, 3:], z)
    assert np.array_equal(sys.B[:3], z)
    assert np.allclose(sys.B[3:], minv, rtol=1e-12, atol=0)
    assert np.array_equal(sys.C, np.hstack([eye, z]))
    assert np.array_equal(sys.D, z)
    # K = -M^-1 dGamma/dtheta: M K is symmetric (a conservative system)
    mk = mass_matrix(robot, theta0) @ sys.A[3:, :3]
    assert np.allclose(mk, mk.T, rtol=0, atol=1e-9 * max(1.0, np.abs(mk).max()))
    # so K has real eigenvalues k, and the poles are the pairs +-sqrt(k)
    k = np.linalg.eigvals(sys.A[3:, :3])
    assert np.abs(k.imag).max() <= 1e-9 * np.abs(k).max()
    squares = np.sort(np.real(sys.poles() ** 2))
    assert np.allclose(squares, np.sort(np.repeat(k.real, 2)), rtol=1e-8,
                       atol=1e-9 * np.abs(k).max())


def test_named_signals_and_timebase():
    sys = linearize(DeltaRobot(), np.radians([20.0, 30.0, 40.0]), name="lin")
    assert sys.name == "lin"
    assert sys.isctime()
    assert sys.state_labels == ["theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3"]
    assert sys.input_labels == ["tau1", "tau2", "tau3"]
    assert sys.output_labels == ["theta1", "theta2", "theta3"]


@pytest.mark.parametrize("name", PRESETS)
def test_rest_with_holding_torque_does_not_move(name):
    robot = _robot(name)
    op = operating_point(robot, theta=_poses(name)[42])
    assert np.allclose(forward_dynamics(robot, op.theta, np.zeros(3), op.tau), 0, atol=1e-12)
    t = np.linspace(0, 0.5, 11)
    u = np.tile(op.tau[:, None], (1, t.size))
    resp = ct.input_output_response(nonlinear_plant(robot), t, u, op.x,
                                    solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    assert np.abs(resp.states - op.x[:, None]).max() < 1e-9


def test_operating_point_from_position_and_from_angles():
    robot = DeltaRobot()
    p = np.array([0.05, -0.03, -0.45])
    op = operating_point(robot, p=p)
    assert isinstance(op, OperatingPoint)
    assert np.allclose(op.p, p) and np.allclose(op.theta, ik(robot, p))
    assert np.allclose(op.tau, gravity_torque(robot, op.theta))
    assert np.allclose(op.x, np.concatenate([op.theta, np.zeros(3)]))
    assert np.allclose(op.u, op.tau)
    op2 = operating_point(robot, theta=op.theta)
    assert np.allclose(op2.p, fk(robot, op.theta)) and np.allclose(op2.tau, op.tau)
    assert np.allclose(holding_torque(robot, op.theta), op.tau)
    assert np.allclose(linearize(robot, op).A, linearize(robot, op.theta).A)


def test_payload_needs_more_holding_torque():
    robot = DeltaRobot()
    theta = np.radians([30.0, 30.0, 30.0])
    assert np.all(np.abs(holding_torque(robot.with_payload(1.0), theta))
                  > np.abs(holding_torque(robot, theta)))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda r: operating_point(r), "exactly one"),
        (lambda r: operating_point(r, theta=np.zeros(3), p=[0, 0, -0.4]), "exactly one"),
        (lambda r: operating_point(r, p=[0.0, -0.4]), "shape"),
        (lambda r: operating_point(r, p=[0.0, 0.0, 0.1]), "below the base"),
        (lambda r: linearize(r, [0.1, 0.2]), "shape"),
        (lambda r: linearize(r, [0.1, np.nan, 0.2]), "finite"),
    ],
)
def test_bad_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call(DeltaRobot())


def test_not_numbers_raise_type_error():
    """The library's policy (deltalib.validation): a wrong type is a TypeError."""
    with pytest.raises(TypeError, match="joint angles"):
        holding_torque(DeltaRobot(), "x")



def test_degrees_by_mistake_are_refused_with_a_hint():
    from deltalib import DeltaRobot, linearize

    with pytest.raises(ValueError, match="np.radians"):
        linearize(DeltaRobot(), [30, 30, 30])


def test_linearize_takes_a_preset_name():
    import numpy as np

    from deltalib import DeltaRobot, linearize

    a = linearize("book_default", np.radians([20.0, 25.0, 30.0]))
    b = linearize(DeltaRobot(), np.radians([20.0, 25.0, 30.0]))
    np.testing.assert_array_equal(a.A, b.A)
