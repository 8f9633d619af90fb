"""deltalib.mpc.robustness: disk margins, checked loop margins, loop-at-a-time loops and
input delays, on loops whose margins are known in closed form and on the paper's MPC."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import deltalib as dl
from deltalib.mpc import closed_loop, input_loop
from deltalib.paper import controller, paper_model

DT = 0.1
W = np.linspace(0.0, np.pi / DT, 20001)


def _integrator(k, dt=DT):
    """L = k / (z - 1): closed-loop pole 1 - k, stable for 0 < k < 2."""
    return ct.ss(1.0, k, 1.0, 0.0, dt)


@pytest.fixture(scope="module")
def paper_mpc():
    return controller(model=paper_model(coordinates="joint"))


# ------------------------------------------------------------------ disk margin
def test_disk_margin_of_a_continuous_integrator_is_two():
    # S - 1/2 = (s - k) / (2 (s + k)) has modulus 1/2 at every frequency
    dm = dl.disk_margin(ct.tf([3.0], [1.0, 0.0]), np.geomspace(1e-3, 1e3, 500))
    assert dm.alpha == pytest.approx(2.0, rel=1e-9)
    assert dm.gain_margin[0] == pytest.approx(0.0, abs=1e-9) and dm.gain_margin[1] > 1e9
    assert dm.phase_margin_deg == pytest.approx(90.0)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.05, 1.95))
def test_disk_margin_of_a_discrete_integrator_in_closed_form(k):
    # the worst case is at z = -1: |S - 1/2| = (2 + k) / (2 (2 - k))
    dm = dl.disk_margin(_integrator(k), W)
    assert dm.alpha == pytest.approx(2 * (2 - k) / (2 + k), rel=1e-6)
    assert dm.frequency == pytest.approx(np.pi / DT)
    # the disk's upper gain is the true gain margin 2 / k of this loop
    assert dm.gain_margin[1] == pytest.approx(2 / k, rel=1e-6)
    lo, hi = dm.gain_margin
    assert lo == pytest.approx(1 / hi)


def test_disk_margin_of_an_unstable_loop_is_zero():
    dm = dl.disk_margin(_integrator(3.0), W)
    assert dm.alpha == 0.0 and dm.gain_margin == (1.0, 1.0) and dm.phase_margin_deg == 0.0


def test_disk_margin_of_a_diagonal_loop_is_the_worst_channel():
    L = ct.ss(ct.append(_integrator(0.5), _integrator(1.5)))
    alphas = [2 * (2 - k) / (2 + k) for k in (0.5, 1.5)]
    assert dl.disk_margin(L, W).alpha == pytest.approx(min(alphas), rel=1e-6)


def test_disk_margin_mimo_is_not_above_any_loop_at_a_time(paper_mpc):
    w = np.linspace(1e-3, np.pi / paper_mpc.dt, 3000)
    mimo = dl.disk_margin(input_loop(paper_mpc), w).alpha
    for i in range(3):
        assert mimo <= dl.disk_margin(dl.loop_at_a_time(paper_mpc, channel=i), w).alpha + 1e-9


@pytest.mark.parametrize("bad, error", [
    (np.ones((2, 2)), TypeError),
    (ct.ss(np.zeros((1, 1)), np.zeros((1, 2)), np.zeros((1, 1)), np.zeros((1, 2))), ValueError),
])
def test_disk_margin_refuses_what_is_not_a_square_loop(bad, error):
    with pytest.raises(error):
        dl.disk_margin(bad, W)


@pytest.mark.parametrize("omega", [[], [np.nan], [-1.0, 2.0], np.ones((2, 2)), "fast"])
def test_disk_margin_refuses_bad_frequencies(omega):
    with pytest.raises(ValueError, match="omega"):
        dl.disk_margin(_integrator(0.5), omega)


# ------------------------------------------------------------------ loop margins
@settings(max_examples=20, deadline=None)
@given(st.floats(0.05, 1.9))
def test_loop_margins_of_a_discrete_integrator(k):
    # |e^{j theta} - 1| = k at theta = 2 asin(k / 2); PM = 90 deg - theta / 2
    m = dl.loop_margins(_integrator(k))
    theta = 2 * np.arcsin(k / 2)
    assert m.gain_high == pytest.approx(2 / k, rel=1e-6)
    assert m.gain_low == 0.0
    assert m.phase_margin_deg == pytest.approx(90 - np.degrees(theta) / 2, abs=1e-6)
    assert m.crossover == pytest.approx(theta / DT, rel=1e-6)


def test_loop_margins_of_a_continuous_second_order_loop():
    # L = 2 / (s (s + 1)): w_c^2 = (sqrt(17) - 1) / 2, PM = 90 deg - atan(w_c)
    m = dl.loop_margins(ct.tf([2.0], [1.0, 1.0, 0.0]))
    wc = np.sqrt((np.sqrt(17) - 1) / 2)
    assert m.crossover == pytest.approx(wc, rel=1e-8)
    assert m.phase_margin_deg == pytest.approx(90 - np.degrees(np.arctan(wc)), abs=1e-6)
    assert m.gain_high == float("inf") and m.gain_low == 0.0


def test_loop_margins_of_an_unstable_plant_need_a_minimum_gain():
    # L = k / (s - 1) is stable under feedback exactly for gains above 1 / k
    m = dl.loop_margins(ct.tf([4.0], [1.0, -1.0]))
    assert m.gain_low == pytest.approx(0.25, rel=1e-9)
    assert m.gain_high == float("inf")


def test_loop_margins_refuse_mimo_and_junk():
    with pytest.raises(ValueError, match="SISO"):
        dl.loop_margins(ct.ss(ct.append(_integrator(0.5), _integrator(0.5))))
    with pytest.raises(TypeError):
        dl.loop_margins([1.0, 2.0])


# ------------------------------------------------------------------ loop at a time
def test_closing_the_broken_channel_gives_the_closed_loop_poles(paper_mpc):
    reference = np.sort_complex(closed_loop(paper_mpc).poles())
    for i in range(3):
        Li = dl.loop_at_a_time(paper_mpc, channel=i)
        assert Li.ninputs == Li.noutputs == 1 and Li.dt == paper_mpc.dt
        poles = np.sort_complex(ct.feedback(Li, 1).poles())
        assert np.abs(poles - reference).max() < 1e-6


@pytest.mark.parametrize("channel", [0, 2])
def test_the_gain_margins_are_where_the_loop_goes_unstable(paper_mpc, channel):
    """Scale one plant input by k: stable inside (gain_low, gain_high), unstable outside."""
    plant = ct.c2d(paper_model(coordinates="joint"), paper_mpc.dt)
    m = dl.loop_margins(dl.loop_at_a_time(paper_mpc, channel=channel))

    def radius(k):
        scale = np.eye(3)
        scale[channel, channel] = k
        p = ct.ss(plant.A, plant.B @ scale, plant.C, plant.D, plant.dt)
        return np.abs(closed_loop(paper_mpc, p).poles()).max()

    for k, stable in ((1.0, True), (0.97 * m.gain_high, True), (1.03 * m.gain_high, False),
                      (1.03 * m.gain_low, True), (0.97 * m.gain_low, False)):
        assert (radius(k) < 1) == stable, (k, m)


@pytest.mark.parametrize("channel", [-1, 3, 1.0, True, "0", None])
def test_loop_at_a_time_refuses_a_bad_channel(paper_mpc, channel):
    with pytest.raises(ValueError, match="channel"):
        dl.loop_at_a_time(paper_mpc, channel=channel)


# ------------------------------------------------------------------ input delay
@pytest.mark.parametrize("samples", [0, 1, 3])
def test_input_delay_shifts_the_response(samples):
    rng = np.random.default_rng(samples)
    plant = ct.c2d(ct.ss(rng.normal(size=(3, 3)) - 2 * np.eye(3), rng.normal(size=(3, 2)),
                         rng.normal(size=(2, 3)), 0), DT)
    delayed = dl.with_input_delay(plant, samples)
    assert delayed.nstates == 3 + 2 * samples
    assert delayed.input_labels == plant.input_labels
    assert delayed.output_labels == plant.output_labels
    u = rng.normal(size=(2, 40))
    y = ct.forced_response(plant, U=u).outputs
    yd = ct.forced_response(delayed, U=u).outputs
    assert np.allclose(yd[:, samples:], y[:, : 40 - samples], atol=1e-12)
    assert np.allclose(yd[:, :samples], 0.0)


def test_one_sample_of_delay_destabilises_the_paper_loop(paper_mpc):
    plant = ct.c2d(paper_model(coordinates="joint"), paper_mpc.dt)
    assert np.abs(closed_loop(paper_mpc, plant).poles()).max() < 1
    delayed = dl.with_input_delay(plant, 1)
    assert np.abs(closed_loop(paper_mpc, delayed).poles()).max() > 1


@pytest.mark.parametrize("plant, samples, error", [
    (ct.ss(-1.0, 1.0, 1.0, 0.0), 1, ValueError),         # continuous
    (ct.ss(0.5, 1.0, 1.0, 0.0, 0.1), -1, ValueError),
    (ct.ss(0.5, 1.0, 1.0, 0.0, 0.1), 1.5, ValueError),
    (ct.ss(0.5, 1.0, 1.0, 0.0, 0.1), True, ValueError),
    (ct.tf([1.0], [1.0, -0.5], 0.1), 1, TypeError),
])
def test_input_delay_refuses_bad_input(plant, samples, error):
    with pytest.raises(error):
        dl.with_input_delay(plant, samples)
