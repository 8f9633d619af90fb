"""The checks of chapter 16 accept the reference answers, reject typical wrong ones with
their hint, never raise on junk, and never print a passing value."""

from __future__ import annotations

import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib.exercises import (
    SHORT_HORIZON_OPTIONS,
    check_delay_margin,
    check_disk_guarantee,
    check_disk_margin,
    check_first_move,
    check_short_horizon_choice,
)
from deltalib.exercises.ch16_linear_mpc import _disk_cases, _move_cases

JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


def _assert_no_passing_value(out, values):
    """No number printed equals (to 4 significant digits) one of the passing values."""
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-3 and abs(p - v) <= 1e-4 * abs(v)), (p, v, out)


# ------------------------------------------------------------------ first move
def first_move(H, f, nu):
    return -np.linalg.solve(H, f)[:nu]


def _move_values():
    return np.concatenate([first_move(H, f, nu) for _, H, f, nu in _move_cases()])


def test_first_move_reference_accepted(capsys):
    assert_accepted(check_first_move(first_move), capsys)
    assert_accepted(check_first_move(lambda H, f, nu: -(np.linalg.inv(H) @ f)[:nu]), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda H, f, nu: np.linalg.solve(H, f)[:nu], "wrong sign"),
    (lambda H, f, nu: -np.linalg.solve(H, f), "whole plan"),
    (lambda H, f, nu: -np.linalg.solve(H, f)[-nu:], "last one"),
    (lambda H, f, nu: -f[:nu], "not the first move"),
    (lambda H, f, nu: None, "None"),
    (lambda H, f, nu: 1 / 0, "ZeroDivisionError"),
])
def test_first_move_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_first_move(wrong), capsys, words)
    _assert_no_passing_value(out, _move_values())


@pytest.mark.parametrize("junk", JUNK)
def test_first_move_junk_never_raises(junk, capsys):
    assert check_first_move(lambda H, f, nu: junk) is False
    assert check_first_move(junk) is False
    capsys.readouterr()


def test_first_move_hint_levels_differ(capsys):
    check_first_move(lambda H, f, nu: np.linalg.solve(H, f)[:nu])
    short = capsys.readouterr().out
    check_first_move(lambda H, f, nu: np.linalg.solve(H, f)[:nu], hint=2)
    assert capsys.readouterr().out != short


# ------------------------------------------------------------------ disk margin
def my_disk_margin(L_values):
    S = 1.0 / (1.0 + np.asarray(L_values))
    return float(1.0 / np.abs(S - 0.5).max())


def test_disk_margin_reference_accepted(capsys):
    assert_accepted(check_disk_margin(my_disk_margin), capsys)


def test_disk_margin_known_case():
    """L = 2/s: S - 1/2 = (s - 2) / (2 (s + 2)) has modulus 1/2, so alpha = 2."""
    _, Lw = _disk_cases()[0]
    assert my_disk_margin(Lw) == pytest.approx(2.0, rel=1e-9)


@pytest.mark.parametrize("wrong, words", [
    (lambda L: float(1 / np.abs(1 / (1 + L)).max()), "modulus margin"),
    (lambda L: float(np.abs(1 / (1 + L) - 0.5).max()), "inverse"),
    (lambda L: 3.0, "not the symmetric disk margin"),
    (lambda L: "0.7", "not the symmetric"),
])
def test_disk_margin_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_disk_margin(wrong), capsys, words)
    _assert_no_passing_value(out, [my_disk_margin(Lw) for _, Lw in _disk_cases()])


def test_disk_margin_forgotten_half_rejected(capsys):
    def no_half(L):
        S, T = 1 / (1 + L), L / (1 + L)
        return float(1 / np.abs(S - T).max())
    # the first case has max|S| = max|S - T| = 1: whichever message, it is rejected
    assert_rejected(check_disk_margin(no_half), capsys)


@pytest.mark.parametrize("junk", JUNK)
def test_disk_margin_junk_never_raises(junk, capsys):
    assert check_disk_margin(lambda L: junk) is False
    assert check_disk_margin(junk) is False
    capsys.readouterr()


# ------------------------------------------------------------------ guarantee
def disk_guarantee(alpha):
    return ((2 - alpha) / (2 + alpha), (2 + alpha) / (2 - alpha),
            float(np.degrees(2 * np.arctan(alpha / 2))))


def test_guarantee_reference_accepted(capsys):
    assert_accepted(check_disk_guarantee(disk_guarantee), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda a: (1 - a, 1 + a, float(np.degrees(2 * np.arctan(a / 2)))), "1 -+ alpha"),
    (lambda a: (*disk_guarantee(a)[:2], 2 * np.arctan(a / 2)), "radians"),
    (lambda a: (*disk_guarantee(a)[:2], float(np.degrees(np.arctan(a / 2)))), "half"),
    (lambda a: (*disk_guarantee(a)[:2], 0.0), "not the disk's"),
    (lambda a: (0.5, 2.0, 10.0), "not the disk's"),
    (lambda a: (1, 2), "three numbers"),
])
def test_guarantee_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_disk_guarantee(wrong), capsys, words)
    _assert_no_passing_value(out, [disk_guarantee(a) for a in (0.2, 0.37, 1.0)])


@pytest.mark.parametrize("junk", JUNK)
def test_guarantee_junk_never_raises(junk, capsys):
    assert check_disk_guarantee(lambda a: junk) is False
    assert check_disk_guarantee(junk) is False
    capsys.readouterr()


# ------------------------------------------------------------------ choice
def test_choice_right_option_accepted(capsys):
    assert_accepted(check_short_horizon_choice("c"), capsys)
    assert_accepted(check_short_horizon_choice(" C "), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "estimator poles"), ("b", "no limit"), ("d", "terminal cost makes p = 1")])
def test_choice_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_short_horizon_choice(letter), capsys, words, f"({letter})")


@pytest.mark.parametrize("junk", ["", "e", None, 3, ["c"]])
def test_choice_junk_rejected(junk, capsys):
    assert_rejected(check_short_horizon_choice(junk), capsys, "letters")


def test_choice_options_are_four():
    assert sorted(SHORT_HORIZON_OPTIONS) == ["a", "b", "c", "d"]


# ------------------------------------------------------------------ delay margin
def delay_margin_samples(pm_deg, w_c, dt):
    return float(np.radians(pm_deg) / (w_c * dt))


_DELAY_CASES = ((22.8, 22.9, 0.05), (45.0, 2.0, 0.1), (60.0, 10.0, 0.001))


def test_delay_reference_accepted(capsys):
    assert_accepted(check_delay_margin(delay_margin_samples), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda pm, wc, dt: pm / (wc * dt), "degrees"),
    (lambda pm, wc, dt: np.radians(pm) / wc, "seconds"),
    (lambda pm, wc, dt: np.radians(pm) * wc * dt, "not right"),
])
def test_delay_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_delay_margin(wrong), capsys, words)
    _assert_no_passing_value(out, [delay_margin_samples(*c) for c in _DELAY_CASES])


@pytest.mark.parametrize("junk", JUNK)
def test_delay_junk_never_raises(junk, capsys):
    assert check_delay_margin(lambda pm, wc, dt: junk) is False
    assert check_delay_margin(junk) is False
    capsys.readouterr()
