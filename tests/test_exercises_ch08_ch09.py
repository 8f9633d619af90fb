"""The exercise checks of chapters 8 and 9 accept the reference answers, reject typical
wrong ones with their hint, never raise on junk, never print a passing value, and do not
accept a hard-coded answer where they ask for a function."""

from __future__ import annotations

import math
import re

import control as ct
import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib.exercises import (
    SAMPLING_OPTIONS,
    STIFFNESS_OPTIONS,
    check_discrete_poles,
    check_dlqr_gain,
    check_implied_inertia,
    check_implied_stiffness,
    check_rise_time,
    check_sampling_choice,
    check_stiffness_choice,
    check_transform,
)
from deltalib.exercises.ch08_paper import _models, _other_outputs
from deltalib.exercises.ch09_analysis import _lqr_cases, _responses
from deltalib.metrics import step_metrics
from deltalib.paper import C, mechanical_blocks, paper_model

DEG = 180 / math.pi
JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


def _raises(*args):
    raise RuntimeError("a student's bug")


# ----------------------------------------------------------------- references
def ref_transform(c):
    t1 = np.asarray(c)[:, :3] * np.pi / 180
    return np.block([[t1, np.zeros((3, 3))], [np.zeros((3, 3)), t1]])


def ref_inertia(sys):
    return np.linalg.inv(sys.B[3:, :])


def ref_stiffness(sys):
    return -ref_inertia(sys) @ sys.A[3:, :3]


def ref_poles(sys, dt):
    return ct.poles(ct.c2d(sys, dt))


def ref_gain(sys, dt, q, r):
    return ct.dlqr(ct.c2d(sys, dt), q, r)[0]


def ref_rise(t, y):
    frac = (y - y[0]) / (y[-1] - y[0])
    return t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)]


def _transform_values():
    return np.concatenate([ref_transform(c).ravel() for c in [C, *_other_outputs()]])


def _inertia_values():
    return np.concatenate([mechanical_blocks(s).M.ravel() for _, s in _models()])


def _stiffness_values():
    return np.concatenate([mechanical_blocks(s).G.ravel() for _, s in _models()])


# ------------------------------------------------------------ check_transform
def test_transform_accepts_reference_and_57_2958(capsys):
    assert_accepted(check_transform(ref_transform), capsys)
    assert_accepted(check_transform(lambda c: np.kron(np.eye(2), c[:, :3] / 57.2958)),
                    capsys)


def test_transform_rejects_a_matrix(capsys):
    out = assert_rejected(check_transform(ref_transform(C)), capsys, "function")
    _assert_no_passing_value(out, _transform_values())


@pytest.mark.parametrize("wrong, words", [
    (lambda c: np.eye(6), "C[:, :3] Pi1^-1"),
    (lambda c: np.kron(np.eye(2), c[:, :3]), "degrees"),
    (lambda c: np.linalg.inv(ref_transform(c)), "inverse"),
    (lambda c: np.block([[ref_transform(c)[:3, :3], np.zeros((3, 3))],
                         [np.zeros((3, 3)), np.eye(3)]]), "velocity block"),
    (lambda c: np.kron(np.eye(2), c[:, :3].T / DEG), "transposed"),
    (lambda c: ref_transform(C), "ignores its argument"),
    (lambda c: np.zeros((6, 6)), "singular"),
    (lambda c: np.ones((6, 6)), "mixes positions"),
])
def test_transform_rejects_typical_mistakes(wrong, words, capsys):
    out = assert_rejected(check_transform(wrong), capsys, words)
    _assert_no_passing_value(out, _transform_values())


def test_transform_hint_tiers_differ(capsys):
    check_transform(lambda c: np.eye(6))
    one = capsys.readouterr().out
    check_transform(lambda c: np.eye(6), hint=2)
    assert capsys.readouterr().out != one


@pytest.mark.parametrize("junk", JUNK)
def test_transform_never_raises_on_junk(junk, capsys):
    assert check_transform(junk) is False
    assert check_transform(lambda c: junk) is False
    assert check_transform(_raises) is False
    capsys.readouterr()


# ------------------------------------------------------ check_implied_inertia
def test_inertia_accepts_reference(capsys):
    assert_accepted(check_implied_inertia(ref_inertia), capsys)


def test_inertia_rejects_a_matrix(capsys):
    out = assert_rejected(check_implied_inertia(ref_inertia(paper_model("joint"))), capsys,
                          "function")
    _assert_no_passing_value(out, _inertia_values())


@pytest.mark.parametrize("wrong, words", [
    (lambda s: s.B[3:, :], "M^-1"),
    (lambda s: -ref_inertia(s), "sign"),
    (lambda s: ref_inertia(s).T, "transpose"),
    (lambda s: np.eye(3), "M @ B2"),
    (lambda s: np.zeros((3, 3)), "zero"),
    (lambda s: ref_inertia(paper_model("joint")), "our"),  # the paper's M for every model
])
def test_inertia_rejects_typical_mistakes(wrong, words, capsys):
    out = assert_rejected(check_implied_inertia(wrong), capsys, words)
    _assert_no_passing_value(out, _inertia_values())


def test_inertia_hint_tiers_differ(capsys):
    check_implied_inertia(lambda s: np.eye(3))
    one = capsys.readouterr().out
    check_implied_inertia(lambda s: np.eye(3), hint=2)
    assert capsys.readouterr().out != one


@pytest.mark.parametrize("junk", JUNK)
def test_inertia_never_raises_on_junk(junk, capsys):
    assert check_implied_inertia(junk) is False
    assert check_implied_inertia(lambda s: junk) is False
    assert check_implied_inertia(_raises) is False
    capsys.readouterr()


# ---------------------------------------------------- check_implied_stiffness
def test_stiffness_accepts_reference(capsys):
    assert_accepted(check_implied_stiffness(ref_stiffness), capsys)
    assert_accepted(check_implied_stiffness(lambda s: mechanical_blocks(s).G), capsys)


def test_stiffness_rejects_a_matrix(capsys):
    out = assert_rejected(check_implied_stiffness(ref_stiffness(paper_model("joint"))),
                          capsys, "function")
    _assert_no_passing_value(out, _stiffness_values())


@pytest.mark.parametrize("wrong, words", [
    (lambda s: -ref_stiffness(s), "sign"),
    (lambda s: s.A[3:, :3] @ ref_inertia(s), "order"),
    (lambda s: s.A[3:, :3], "A21 itself"),
    (lambda s: -s.B[3:, :] @ s.A[3:, :3], "M^-1"),
    (lambda s: np.eye(3), "-M A21"),
])
def test_stiffness_rejects_typical_mistakes(wrong, words, capsys):
    out = assert_rejected(check_implied_stiffness(wrong), capsys, words)
    _assert_no_passing_value(out, _stiffness_values())


def test_stiffness_hint_tiers_differ(capsys):
    check_implied_stiffness(lambda s: np.eye(3))
    one = capsys.readouterr().out
    check_implied_stiffness(lambda s: np.eye(3), hint=2)
    assert capsys.readouterr().out != one


@pytest.mark.parametrize("junk", JUNK)
def test_stiffness_never_raises_on_junk(junk, capsys):
    assert check_implied_stiffness(junk) is False
    assert check_implied_stiffness(lambda s: junk) is False
    assert check_implied_stiffness(_raises) is False
    capsys.readouterr()


# ----------------------------------------------------- check_stiffness_choice
def test_stiffness_choice(capsys):
    assert_accepted(check_stiffness_choice("c"), capsys)
    assert_accepted(check_stiffness_choice(" C "), capsys)
    for letter in set(STIFFNESS_OPTIONS) - {"c"}:
        one = assert_rejected(check_stiffness_choice(letter), capsys, f"({letter})")
        two = assert_rejected(check_stiffness_choice(letter, hint=2), capsys)
        assert one != two and "(c)" not in one


@pytest.mark.parametrize("junk", JUNK + ["e"])
def test_stiffness_choice_junk(junk, capsys):
    assert_rejected(check_stiffness_choice(junk), capsys)


# ------------------------------------------------------- check_discrete_poles
def test_discrete_poles_accept_reference(capsys):
    assert_accepted(check_discrete_poles(ref_poles), capsys)
    assert_accepted(check_discrete_poles(lambda s, dt: np.exp(ct.poles(s) * dt)[::-1]),
                    capsys)


def test_discrete_poles_reject_an_array(capsys):
    assert_rejected(check_discrete_poles(ref_poles(paper_model(), 0.01)), capsys,
                    "function")


@pytest.mark.parametrize("wrong, words", [
    (lambda s, dt: ct.poles(s), "continuous-time"),
    (lambda s, dt: 1 + ct.poles(s) * dt, "Euler"),
    (lambda s, dt: np.exp(ct.poles(s) * dt * 1000), "unit slip"),
    (lambda s, dt: ref_poles(s, dt)[:2], "one per state"),
    (lambda s, dt: ref_poles(paper_model(), 0.01), "not poles"),
    (lambda s, dt: np.append(ref_poles(s, dt)[1:], 0.5), "not poles"),
])
def test_discrete_poles_reject_typical_mistakes(wrong, words, capsys):
    assert_rejected(check_discrete_poles(wrong), capsys, words)


def test_discrete_poles_hint_tiers_differ(capsys):
    check_discrete_poles(lambda s, dt: ct.poles(s))
    one = capsys.readouterr().out
    check_discrete_poles(lambda s, dt: ct.poles(s), hint=2)
    assert capsys.readouterr().out != one


@pytest.mark.parametrize("junk", JUNK)
def test_discrete_poles_never_raise(junk, capsys):
    assert check_discrete_poles(junk) is False
    assert check_discrete_poles(lambda s, dt: junk) is False
    assert check_discrete_poles(_raises) is False
    capsys.readouterr()


# ------------------------------------------------------------ check_dlqr_gain
def _gain_values():
    return np.concatenate([ref_gain(s, dt, q, r).ravel() for _, s, dt, q, r in _lqr_cases()])


def test_dlqr_accepts_reference(capsys):
    assert_accepted(check_dlqr_gain(ref_gain), capsys)


def test_dlqr_rejects_a_matrix(capsys):
    q, r = np.diag([100.0] * 3 + [1.0] * 3), np.eye(3)
    out = assert_rejected(check_dlqr_gain(ref_gain(paper_model("joint"), 0.01, q, r)),
                          capsys, "function")
    _assert_no_passing_value(out, _gain_values())


@pytest.mark.parametrize("wrong, words", [
    (lambda s, dt, q, r: -ref_gain(s, dt, q, r), "sign"),
    (lambda s, dt, q, r: ct.lqr(s, q, r)[0], "continuous-time"),
    (lambda s, dt, q, r: ref_gain(s, dt, q, r).T, "transposed"),
    (lambda s, dt, q, r: np.zeros((3, 6)), "does not even stabilise"),
    (lambda s, dt, q, r: 1.1 * ref_gain(s, dt, q, r), "not the optimal"),
    (lambda s, dt, q, r: ref_gain(s, dt, np.eye(6), r), "not the LQR gain"),
])
def test_dlqr_rejects_typical_mistakes(wrong, words, capsys):
    out = assert_rejected(check_dlqr_gain(wrong), capsys, words)
    _assert_no_passing_value(out, _gain_values())


def test_dlqr_hint_tiers_differ(capsys):
    check_dlqr_gain(lambda s, dt, q, r: np.zeros((3, 6)))
    one = capsys.readouterr().out
    check_dlqr_gain(lambda s, dt, q, r: np.zeros((3, 6)), hint=2)
    assert capsys.readouterr().out != one


@pytest.mark.parametrize("junk", JUNK)
def test_dlqr_never_raises(junk, capsys):
    assert check_dlqr_gain(junk) is False
    assert check_dlqr_gain(lambda s, dt, q, r: junk) is False
    assert check_dlqr_gain(_raises) is False
    capsys.readouterr()


# ------------------------------------------------------------ check_rise_time
def _rise_values():
    return [step_metrics(t, y, y[-1]).rise_time for _, t, y in _responses()]


def test_rise_time_accepts_reference(capsys):
    assert_accepted(check_rise_time(ref_rise), capsys)
    assert_accepted(check_rise_time(lambda t, y: step_metrics(t, y, y[-1]).rise_time),
                    capsys)


@pytest.mark.parametrize("value", [0.44, 0.4394, 0.1])
def test_rise_time_rejects_a_number(value, capsys):
    assert_rejected(check_rise_time(value), capsys, "function")
    out = assert_rejected(check_rise_time(lambda t, y: value), capsys)
    _assert_no_passing_value(out, _rise_values())


def _time_to(level):
    def f(t, y):
        frac = (y - y[0]) / (y[-1] - y[0])
        return t[np.argmax(frac >= level)]
    return f


@pytest.mark.parametrize("wrong, words", [
    (_time_to(0.632), "63 %"),
    (_time_to(0.9), "from the start"),
    (lambda t, y: ref_rise(t, y) / (t[1] - t[0]), "number of samples"),
    (lambda t, y: ref_rise(t, y) * 1.2, "the check allows"),
    # from the largest value instead of the final one: wrong for the overshooting step
    (lambda t, y: (lambda f: t[np.argmax(f >= 0.9)] - t[np.argmax(f >= 0.1)])(
        (y - y[0]) / (y.max() - y[0]) if y[-1] > y[0] else (y - y[0]) / (y[-1] - y[0])),
     "overshoots"),
    # no care for the direction: a step down never "reaches" 10 %
    (lambda t, y: t[np.argmax(y - y[0] >= 0.9 * (y[-1] - y[0]))]
     - t[np.argmax(y - y[0] >= 0.1 * (y[-1] - y[0]))], "step down"),
])
def test_rise_time_rejects_typical_mistakes(wrong, words, capsys):
    out = assert_rejected(check_rise_time(wrong), capsys, words)
    _assert_no_passing_value(out, _rise_values())


def test_rise_time_hint_tiers_differ(capsys):
    check_rise_time(lambda t, y: 0.0)
    one = capsys.readouterr().out
    check_rise_time(lambda t, y: 0.0, hint=2)
    assert capsys.readouterr().out != one


@pytest.mark.parametrize("junk", JUNK)
def test_rise_time_never_raises(junk, capsys):
    assert check_rise_time(junk) is False
    assert check_rise_time(lambda t, y: junk) is False
    assert check_rise_time(_raises) is False
    capsys.readouterr()


# ------------------------------------------------------ check_sampling_choice
def test_sampling_choice(capsys):
    assert_accepted(check_sampling_choice("b"), capsys)
    for letter in set(SAMPLING_OPTIONS) - {"b"}:
        one = assert_rejected(check_sampling_choice(letter), capsys, f"({letter})")
        two = assert_rejected(check_sampling_choice(letter, hint=2), capsys)
        assert one != two and "(b)" not in one


@pytest.mark.parametrize("junk", JUNK + ["z"])
def test_sampling_choice_junk(junk, capsys):
    assert_rejected(check_sampling_choice(junk), capsys)
