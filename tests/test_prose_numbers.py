"""The detector of unglued prose numbers (used on the built book by test_book.py)."""

from __future__ import annotations

from prose_numbers import LITERAL, is_candidate, prose, unglued_numbers


def _nb(markdown, printed):
    return {"cells": [
        {"cell_type": "code", "source": "print(x)",
         "outputs": [{"output_type": "stream", "name": "stdout", "text": printed}]},
        {"cell_type": "markdown", "source": markdown},
    ]}


def test_a_copied_number_is_found_even_when_rounded():
    found = unglued_numbers(_nb("The pole is at 3.414 1/s and the gain 12.35.",
                                "pole 3.41421356, gain 12.3456\n"))
    assert [token for _, token, _ in found] == ["3.414", "12.35"]
    assert "pole is at" in found[0][2]


def test_glued_code_literal_and_small_numbers_are_not_candidates():
    md = ('The pole is at {eval}`glued("pole:.3f")` 1/s (or {glue:text}`pole:.3f`); '
          "`3.414` in code; 120 steps; [(Kalman, 1960)](#kalman1960new);\n"
          "```python\nx = 3.414\n```\nand the paper's 57.2958.")
    assert unglued_numbers(_nb(md, "3.41421356 120 57.2958 1960")) == []
    assert "57.2958" in LITERAL


def test_a_number_that_is_not_in_any_output_is_not_flagged():
    assert unglued_numbers(_nb("A radius of 163.68 mm.", "the gain is 2.5\n")) == []


def test_candidates_have_three_significant_digits_or_four_digit_integers():
    assert is_candidate("0.0645") and is_candidate("3.41") and is_candidate("8640")
    assert not is_candidate("0.5") and not is_candidate("120") and not is_candidate("2.5")
    assert "fig-x" not in prose("(fig-x)=\n:label: fig-y\ntext")
