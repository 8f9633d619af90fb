"""The checks of chapter 17 accept the reference answers, reject typical wrong ones with
their hint, never raise, and never print a passing value."""

from __future__ import annotations

import re

import numpy as np
import pytest
from checks import assert_accepted, assert_rejected

from deltalib.exercises.ch17_stability import (
    GUARANTEE_OPTIONS,
    HORIZON_OPTIONS,
    _invariance_cases,
    check_exact_weight,
    check_guarantee_choice,
    check_horizon_prediction,
    check_is_invariant,
    check_recoverable_bound,
    exact_weight,
    is_invariant,
    recoverable_bound,
)


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)}


JUNK = [None, 3, "x", [1, 2], lambda *a: None, lambda *a: "yes", lambda *a: 1 / 0,
        lambda *a: np.nan]


# ------------------------------------------------------------------ the choice
def test_guarantee_choice(capsys):
    assert_accepted(check_guarantee_choice("b"), capsys)
    assert_accepted(check_guarantee_choice(" B "), capsys)
    for letter in set(GUARANTEE_OPTIONS) - {"b"}:
        out = assert_rejected(check_guarantee_choice(letter), capsys, f"option '{letter}'")
        assert "Hint:" in out
    assert_rejected(check_guarantee_choice("e"), capsys, "letters")
    assert_rejected(check_guarantee_choice(None), capsys, "letters")


def test_guarantee_choice_tiered_hints(capsys):
    check_guarantee_choice("c")
    short = capsys.readouterr().out
    check_guarantee_choice("c", hint=2)
    long = capsys.readouterr().out
    assert short != long and "x(k+1)" in long
    check_guarantee_choice("c", hint="junk")
    assert capsys.readouterr().out == short


# ------------------------------------------------------------------ invariance
def test_invariance_reference_is_accepted(capsys):
    assert_accepted(check_is_invariant(is_invariant), capsys)


def test_invariance_cases_have_both_answers():
    answers = [is_invariant(A, G, g) for _, A, G, g in _invariance_cases()]
    assert answers.count(True) == 3 and answers.count(False) == 3


def _eigenvalue_test(A, G, g):
    return bool(np.max(np.abs(np.linalg.eigvals(A))) < 1)


def _vertex_free_zero(A, G, g):  # compares with 0 instead of g
    from scipy.optimize import linprog
    return all(-linprog(-(G[i] @ A), A_ub=G, b_ub=g, bounds=(None, None)).fun <= 0
               for i in range(G.shape[0]))


@pytest.mark.parametrize("wrong, fragment", [
    (_eigenvalue_test, "is invariant, but it is not"),
    (lambda A, G, g: True, "is invariant, but it is not"),
    (lambda A, G, g: False, "is not invariant, but it is"),
    (_vertex_free_zero, "is not invariant, but it is"),
    (lambda A, G, g: 1, "True or False"),
])
def test_invariance_wrong_answers(wrong, fragment, capsys):
    assert_rejected(check_is_invariant(wrong), capsys, fragment)


def test_invariance_hint_levels(capsys):
    check_is_invariant(_eigenvalue_test)
    short = capsys.readouterr().out
    check_is_invariant(_eigenvalue_test, hint=2)
    assert "stable eigenvalues are not enough" in capsys.readouterr().out
    assert "stable eigenvalues" not in short


# ------------------------------------------------------------------ recoverable bound
def test_recoverable_bound(capsys):
    assert_accepted(check_recoverable_bound(recoverable_bound), capsys)
    assert recoverable_bound(1.5, -2.0, 1.0) == pytest.approx(4.0)


@pytest.mark.parametrize("wrong, fragment", [
    (lambda a, b, u: u * b / (a - 1), "negative"),
    (lambda a, b, u: u * abs(b) / a, "divide by a"),
    (lambda a, b, u: u * abs(b), "largest input just holds"),
])
def test_recoverable_bound_wrong(wrong, fragment, capsys):
    assert_rejected(check_recoverable_bound(wrong), capsys, fragment)


def test_recoverable_bound_no_passing_value(capsys):
    check_recoverable_bound(lambda a, b, u: 0.0)
    out = capsys.readouterr().out
    for a, b, u in [(1.186, 0.04, 0.5), (1.05, 2.0, 1.0)]:
        v = recoverable_bound(a, b, u)
        assert not any(abs(p - v) <= 1e-4 * v for p in _numbers(out)), out


# ------------------------------------------------------------------ exact weight
def test_exact_weight(capsys):
    assert_accepted(check_exact_weight(exact_weight), capsys)
    assert exact_weight([np.array([1.0, 2.0]), np.array([0.5])]) == 3.5


@pytest.mark.parametrize("wrong, fragment", [
    (lambda d: float(np.concatenate(d).max()), "largest multiplier"),
    (lambda d: float(np.sum(d[0])), "only the first"),
    (lambda d: 2 * exact_weight(d), "not the exact-penalty threshold"),
])
def test_exact_weight_wrong(wrong, fragment, capsys):
    assert_rejected(check_exact_weight(wrong), capsys, fragment)


# ------------------------------------------------------------------ prediction
def test_horizon_prediction(capsys):
    assert_accepted(check_horizon_prediction("a"), capsys)
    for letter in set(HORIZON_OPTIONS) - {"a"}:
        assert_rejected(check_horizon_prediction(letter), capsys, f"option '{letter}'")
    assert_rejected(check_horizon_prediction(""), capsys, "letters")


# ------------------------------------------------------------------ junk never raises
@pytest.mark.parametrize("check", [check_is_invariant, check_recoverable_bound,
                                   check_exact_weight])
@pytest.mark.parametrize("junk", JUNK)
def test_junk_never_raises(check, junk, capsys):
    assert check(junk) is False
    assert capsys.readouterr().out.startswith("Not yet:")


@pytest.mark.parametrize("check", [check_guarantee_choice, check_horizon_prediction])
@pytest.mark.parametrize("junk", [None, 3, ["a"], lambda: "a", "", "zz"])
def test_choice_junk_never_raises(check, junk, capsys):
    assert check(junk) is False
    assert capsys.readouterr().out.startswith("Not yet:")
