"""The checks of chapter 15 accept the right answers, reject typical wrong ones with a
message, and never raise."""

from __future__ import annotations

import math

import numpy as np

from deltalib.exercises import check_budget, check_flop_count
from deltalib.exercises.ch15_realtime import largest_horizon


def flops_reference(p, m, nx, nu, ny):
    return 2 * m * nu * (nx + nu + p * ny)


def budget_reference(horizons, times, budget):
    b, loga = np.polyfit(np.log(horizons), np.log(times), 1)
    return math.floor((budget / math.exp(loga)) ** (1 / b))


def test_flop_count_accepts_the_reference(capsys):
    assert check_flop_count(flops_reference) is True
    assert "Correct:" in capsys.readouterr().out


def test_flop_count_rejects_typical_mistakes(capsys):
    cases = [
        (lambda p, m, nx, nu, ny: m * nu * (nx + nu + p * ny), "additions"),
        (lambda p, m, nx, nu, ny: 2 * m * nu * (nx + nu), "products is missing"),
        (lambda p, m, nx, nu, ny: 2 * p * nu * (nx + nu + p * ny), "rows of f"),
        (lambda p, m, nx, nu, ny: 2 * m * nu * (nx + nu + ny), "columns of Fr"),
        (lambda p, m, nx, nu, ny: None, "None"),
        (lambda p, m, nx, nu, ny: 1 / 0, "ZeroDivisionError"),
        (lambda p, m, nx, nu, ny: [1, 2], "one number"),
        (lambda p, m, nx, nu, ny: float("nan"), "nan"),
        (lambda p, m, nx, nu, ny: 2.5, "whole number"),
        (lambda p, m: 0, "TypeError"),
        ("not a function", "should be a function"),
    ]
    for func, text in cases:
        assert check_flop_count(func) is False
        out = capsys.readouterr().out
        assert "Not yet:" in out and text in out, (text, out)


def test_budget_accepts_the_reference(capsys):
    assert check_budget(budget_reference) is True
    assert "Correct:" in capsys.readouterr().out
    assert check_budget(largest_horizon) is True


def test_budget_rejects_typical_mistakes(capsys):
    def rounded(h, t, budget):
        b, loga = np.polyfit(np.log(h), np.log(t), 1)
        return math.ceil((budget / math.exp(loga)) ** (1 / b))

    def measured_only(h, t, budget):
        fits = [x for x, y in zip(h, t, strict=True) if y <= budget]
        return int(max(fits)) if fits else 0

    def linear_fit(h, t, budget):  # a straight line in p, not a power law
        b, a = np.polyfit(h, t, 1)
        return math.floor((budget - a) / b)

    cases = [
        (rounded, "how do you round"),
        (measured_only, "measured horizons"),
        (linear_fit, "Not yet"),
        (lambda h, t, budget: None, "None"),
        (lambda h, t, budget: float((budget / t[0]) ** 0.5), "Not yet"),
        (lambda h, t, budget: np.log(-1.0), "Not yet"),
        (lambda h, t: 1, "TypeError"),
    ]
    for func, text in cases:
        with np.errstate(all="ignore"):
            assert check_budget(func) is False
        out = capsys.readouterr().out
        assert "Not yet:" in out and text in out, (text, out)


def test_scaffold_placeholders_are_rejected(capsys):
    def scaffold_flops(p, m, nx, nu, ny):
        return None  # your code here

    def scaffold_budget(horizons, times, budget):
        return None  # your code here

    assert check_flop_count(scaffold_flops) is False
    assert check_budget(scaffold_budget) is False
    out = capsys.readouterr().out
    assert out.count("Not yet:") == 2 and "Hint:" in out


# ------------------------------------------------------------------ no leaks, tiers, junk
import re  # noqa: E402

import pytest  # noqa: E402
from checks import assert_accepted, assert_rejected  # noqa: E402

from deltalib.exercises import (  # noqa: E402
    WARM_START_OPTIONS,
    check_timing_summary,
    check_warm_start_choice,
)
from deltalib.exercises.ch15_realtime import (  # noqa: E402
    _FLOP_CASES,
    _budget_cases,
    _timing_cases,
)

JUNK = [None, 3, "text", [1, 2], {"a": 1}, float("nan"), True]


def _numbers(text):
    return {float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)}


def _assert_no_passing_value(out, values, rel=1e-6):
    for v in np.ravel(values):
        for p in _numbers(out):
            assert not (abs(v) > 1e-12 and abs(p - v) <= rel * abs(v)), (p, v, out)


FLOP_MISTAKES = [
    lambda p, m, nx, nu, ny: m * nu * (nx + nu + p * ny),
    lambda p, m, nx, nu, ny: 2 * m * nu * (nx + nu),
    lambda p, m, nx, nu, ny: 2 * p * nu * (nx + nu + p * ny),
    lambda p, m, nx, nu, ny: 2 * m * nu * (nx + nu + ny),
    lambda p, m, nx, nu, ny: 2 * m * nu * (nx + nu + p * ny) + 1,
]


@pytest.mark.parametrize("func", FLOP_MISTAKES)
def test_flop_count_messages_never_print_the_count(func, capsys):
    out = assert_rejected(check_flop_count(func), capsys)
    _assert_no_passing_value(out, [flops_reference(*c) for c in _FLOP_CASES])


def test_flop_count_hard_coded_number_fails(capsys):
    right = flops_reference(*_FLOP_CASES[0])
    assert_rejected(check_flop_count(lambda p, m, nx, nu, ny: right), capsys)


def test_flop_count_hint_levels_differ(capsys):
    check_flop_count(FLOP_MISTAKES[0])
    short = capsys.readouterr().out
    check_flop_count(FLOP_MISTAKES[0], hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_flop_count_junk_never_raises(junk, capsys):
    assert check_flop_count(lambda p, m, nx, nu, ny: junk) is False
    assert check_flop_count(junk) is False
    capsys.readouterr()


def _budget_values():
    return [largest_horizon(hs, ts, b) for _, hs, ts, b in _budget_cases()]


@pytest.mark.parametrize("offset", [-3, -1, 1, 2, 50])
def test_budget_messages_never_print_the_horizon(offset, capsys):
    def off(h, t, budget):
        return budget_reference(h, t, budget) + offset
    out = assert_rejected(check_budget(off), capsys)
    _assert_no_passing_value(out, _budget_values())


def test_budget_hard_coded_number_fails(capsys):
    right = _budget_values()[0]
    assert_rejected(check_budget(lambda h, t, budget: right), capsys)


def test_budget_hint_levels_differ(capsys):
    check_budget(lambda h, t, budget: 1)
    short = capsys.readouterr().out
    check_budget(lambda h, t, budget: 1, hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_budget_junk_never_raises(junk, capsys):
    assert check_budget(lambda h, t, budget: junk) is False
    assert check_budget(junk) is False
    capsys.readouterr()


# ------------------------------------------------------------------ timing summary
def timing_reference(times):
    return float(np.median(times)), float(np.percentile(times, 95))


def _timing_values():
    return [v for _, t in _timing_cases() for v in timing_reference(t)]


def test_timing_summary_accepts_the_reference(capsys):
    assert_accepted(check_timing_summary(timing_reference), capsys)
    for method in ("lower", "higher", "nearest", "median_unbiased"):
        assert_accepted(check_timing_summary(
            lambda t, m=method: (np.percentile(t, 50, method=m),
                                 np.percentile(t, 95, method=m))), capsys)
    assert_accepted(check_timing_summary(lambda t: (np.quantile(t, 0.5),
                                                    np.quantile(t, 0.95))), capsys)


@pytest.mark.parametrize("wrong, words", [
    (lambda t: (np.mean(t), np.percentile(t, 95)), "the mean"),
    (lambda t: (np.median(t), np.max(t)), "largest time"),
    (lambda t: (np.median(t), np.percentile(t, 0.95)), "near the smallest"),
    (lambda t: (np.percentile(t, 95), np.median(t)), "swapped"),
    (lambda t: (1e6 * np.median(t), 1e6 * np.percentile(t, 95)), "not in s"),
    (lambda t: (np.median(t), np.percentile(t, 90)), "95th percentile is not right"),
    (lambda t: np.median(t), "two numbers"),
    (lambda t: (np.median(t), None), "two finite numbers"),
    (lambda t: 1 / 0, "ZeroDivisionError"),
])
def test_timing_summary_wrong_answers_rejected(wrong, words, capsys):
    out = assert_rejected(check_timing_summary(wrong), capsys, words)
    _assert_no_passing_value(out, _timing_values(), rel=1e-3)


def test_timing_summary_hard_coded_numbers_fail(capsys):
    first = timing_reference(_timing_cases()[0][1])
    assert_rejected(check_timing_summary(lambda t: first), capsys)


def test_timing_summary_hint_levels_differ(capsys):
    wrong = lambda t: (np.mean(t), np.percentile(t, 95))  # noqa: E731
    check_timing_summary(wrong)
    short = capsys.readouterr().out
    check_timing_summary(wrong, hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", JUNK)
def test_timing_summary_junk_never_raises(junk, capsys):
    assert check_timing_summary(lambda t: junk) is False
    assert check_timing_summary(lambda t: (junk, junk)) is False
    assert check_timing_summary(junk) is False
    capsys.readouterr()


# ------------------------------------------------------------------ choice
def test_warm_choice_right_option_accepted(capsys):
    assert_accepted(check_warm_start_choice("b"), capsys)
    assert_accepted(check_warm_start_choice(" B "), capsys)


@pytest.mark.parametrize("letter, words", [
    ("a", "iterations"), ("c", "dual active-set"), ("d", "computed once")])
def test_warm_choice_each_wrong_option_has_its_feedback(letter, words, capsys):
    assert_rejected(check_warm_start_choice(letter), capsys, words, f"({letter})")


def test_warm_choice_hint_levels_differ(capsys):
    check_warm_start_choice("a")
    short = capsys.readouterr().out
    check_warm_start_choice("a", hint=2)
    assert capsys.readouterr().out != short


@pytest.mark.parametrize("junk", ["", "e", *JUNK, ["b"]])
def test_warm_choice_junk_rejected(junk, capsys):
    assert_rejected(check_warm_start_choice(junk), capsys, "letters")


def test_warm_options_are_four():
    assert sorted(WARM_START_OPTIONS) == ["a", "b", "c", "d"]


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra.numpy import arrays  # noqa: E402

from deltalib.exercises.ch15_realtime import _between  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(data=arrays(float, st.integers(5, 300), elements=st.floats(1e-6, 1.0)),
       q=st.sampled_from([5.0, 50.0, 90.0, 95.0, 99.0]),
       method=st.sampled_from(["linear", "lower", "higher", "nearest", "midpoint",
                               "median_unbiased", "normal_unbiased", "weibull", "hazen"]))
def test_every_percentile_rule_is_accepted(data, q, method):
    """Whatever interpolation rule a student's np.percentile uses, the check accepts it."""
    assert _between(float(np.percentile(data, q, method=method)), data, q)
