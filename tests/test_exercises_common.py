"""Properties every exercise check must have, whatever its chapter."""

from __future__ import annotations

import importlib
import inspect
import json
import pkgutil
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import deltalib.exercises as ex

MODULES = [importlib.import_module(f"deltalib.exercises.{m.name}")
           for m in pkgutil.iter_modules(ex.__path__) if m.name.startswith("ch")]
CHECKS = [(mod.__name__.rsplit(".", 1)[1], name, getattr(mod, name))
          for mod in MODULES for name in mod.__all__ if name.startswith("check_")]


def test_no_name_is_exported_by_two_chapters():
    seen: dict[str, str] = {}
    for mod in MODULES:
        for name in mod.__all__:
            assert name not in seen, f"{name} is exported by {seen[name]} and {mod.__name__}"
            seen[name] = mod.__name__


def test_every_chapter_module_is_imported_by_the_package():
    for mod in MODULES:
        for name in mod.__all__:
            assert getattr(ex, name) is getattr(mod, name), f"{name} missing from exercises"


@pytest.mark.parametrize("chapter, name, check", CHECKS, ids=[f"{c}.{n}" for c, n, _ in CHECKS])
def test_check_is_documented(chapter, name, check):
    doc = inspect.getdoc(check) or ""
    assert "Returns" in doc and len(doc) > 80, f"{name} needs a numpydoc docstring"


def _required(check):
    return [p for p in inspect.signature(check).parameters.values()
            if p.default is inspect.Parameter.empty
            and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]


def _broken(*args, **kwargs):
    raise RuntimeError("a student's bug")


@pytest.mark.parametrize("junk", [None, "abc", _broken, float("nan")],
                         ids=["None", "str", "raising-function", "nan"])
@pytest.mark.parametrize("chapter, name, check", CHECKS, ids=[f"{c}.{n}" for c, n, _ in CHECKS])
def test_check_never_raises_on_junk_and_says_not_yet(chapter, name, check, junk, capsys):
    args = [junk] * len(_required(check))
    assert check(*args) is False
    out = capsys.readouterr().out
    assert "Not yet" in out, f"{name} should say what is wrong, got {out!r}"


#: The checks of chapters 1-15 that take a robot (chapters 16-18 have none today).
ROBOT_CHECKS = [(c, n, f) for c, n, f in CHECKS
                if "robot" in inspect.signature(f).parameters and int(c[2:4]) <= 15]


def _call_with_robot(check, robot):
    """The check with junk answers and the given robot (positionally or by name)."""
    names = list(inspect.signature(check).parameters)
    required = [p.name for p in _required(check)]
    args = {name: _broken for name in required}
    args["robot"] = robot
    kwargs = {n: args[n] for n in names if n in args}
    return check(**kwargs)


@pytest.mark.parametrize("robot", [42, "no_such_robot", [1, 2, 3]],
                         ids=["number", "unknown-name", "list"])
@pytest.mark.parametrize("chapter, name, check", ROBOT_CHECKS,
                         ids=[f"{c}.{n}" for c, n, _ in ROBOT_CHECKS])
def test_every_check_resolves_its_robot_and_says_not_yet_for_junk(chapter, name, check, robot,
                                                                  capsys):
    assert _call_with_robot(check, robot) is False
    out = capsys.readouterr().out
    assert "Not yet: robot" in out, f"{name} should say the robot is wrong, got {out!r}"
    assert "preset" in out


@pytest.mark.parametrize("chapter, name, check", ROBOT_CHECKS,
                         ids=[f"{c}.{n}" for c, n, _ in ROBOT_CHECKS])
def test_every_check_takes_a_preset_name(chapter, name, check, capsys):
    """A preset name is accepted as the robot: the (junk) answer is then what is wrong."""
    assert _call_with_robot(check, "book_default") is False
    out = capsys.readouterr().out
    assert "Not yet" in out and "Not yet: robot" not in out, out


def test_every_check_with_a_robot_goes_through_resolve_robot():
    for mod in MODULES:
        if int(mod.__name__.rsplit(".", 1)[1][2:4]) > 15:
            continue
        source = inspect.getsource(mod)
        assert "DeltaRobot() if robot is None" not in source, mod.__name__
        assert "isinstance(robot, DeltaRobot)" not in source, mod.__name__


# ----------------------------------------------------------------- shared helpers
def test_resolve_robot_accepts_presets_and_robots(capsys):
    from deltalib import DeltaRobot
    from deltalib.exercises._common import resolve_robot

    robot = DeltaRobot.preset("abb_irb360")
    assert resolve_robot(robot) is robot
    assert resolve_robot("abb_irb360") == robot
    assert resolve_robot(None) == DeltaRobot()
    assert capsys.readouterr().out == ""
    assert resolve_robot("irb") is None
    assert "'book_default', 'abb_irb360'" in capsys.readouterr().out


def test_close_is_relative_to_the_whole_answer():
    import numpy as np

    from deltalib.exercises._common import close

    big = np.array([100.0, 1e-3])
    assert close(big + [0.0, 5e-3], big, rtol=1e-4)  # 5e-3 <= 1e-4 * 100
    assert not close(big + [0.0, 5e-2], big, rtol=1e-4)
    assert close(1.0005, 1.0, rtol=1e-3) and not close(1.002, 1.0, rtol=1e-3)
    assert close(0.0 + 1e-10, 0.0, atol=1e-9) and not close(1e-8, 0.0, atol=1e-9)
    for bad in (None, "x", [1.0, 2.0], [np.nan], lambda: 1.0):
        assert not close(bad, [1.0])


def test_array_or_none_is_quiet(capsys):
    import numpy as np

    from deltalib.exercises._common import array_or_none

    assert array_or_none([1, 2]).dtype == float
    np.testing.assert_array_equal(array_or_none(3), 3.0)
    for bad in (None, "abc", [[1], [1, 2]], len):
        assert array_or_none(bad) is None
    assert capsys.readouterr().out == ""


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=6),
       st.floats(1e-6, 1e-2), st.floats(0.0, 1.0))
def test_close_accepts_exactly_the_errors_within_its_bound(values, rtol, fraction):
    import numpy as np

    from deltalib.exercises._common import close

    e = np.array(values)
    scale = float(np.abs(e).max())
    bound = rtol * scale
    slack = 1e-12 * max(1.0, scale)  # rounding of e + error
    assert close(e, e, rtol=rtol)
    assert close(e + fraction * bound, e, rtol=rtol, atol=slack)
    assert not close(e + 2.0 * bound + 2 * slack, e, rtol=rtol, atol=slack)


def test_grade_choice_gives_feedback_on_each_wrong_option(capsys):
    from deltalib.exercises._common import grade_choice

    options = {"a": "one", "b": "two", "c": "three"}
    feedback = {"a": ("a is too small", "count again"), "c": ("c is too big", "halve it")}
    kw = dict(options=options, correct="b", feedback=feedback, success="two it is")
    assert grade_choice(" B ", **kw) is True
    assert "two it is" in capsys.readouterr().out
    assert grade_choice("a", **kw) is False
    short = capsys.readouterr().out
    assert "a is too small" in short and "count again" not in short
    assert grade_choice("a", hint=2, **kw) is False
    assert "count again" in capsys.readouterr().out
    for junk in (None, 3, "z", ["b"]):
        assert grade_choice(junk, **kw) is False
        assert "a, b, c" in capsys.readouterr().out
    with pytest.raises(ValueError, match="missing"):
        grade_choice("a", options, "b", {"a": ("x", "y")}, success="")


def test_miss_text_states_the_tolerance_but_not_the_answer():
    from deltalib.exercises._common import miss_text

    text = miss_text(1.0016 * 295.7, 295.7, rtol=1e-3)
    assert text.startswith("too high by about 0.2 %") and "0.1 %" in text
    assert "295" not in text
    assert miss_text(0.9, 1.0, atol=0.05, unit=" deg").startswith("too low by about 0.1 deg")
    assert miss_text(1.1, 1.0, rtol=0.01).startswith("too high by about 10 %")


# ------------------------------------------------------------------ the chapters' exercises
BOOK = Path(__file__).resolve().parents[1] / "book"
CHAPTERS = sorted(BOOK.glob("[0-9][0-9]_*.ipynb"))
LEVEL = re.compile(r"^\*(Recall|Apply|Analyse), about \d+ minutes\.\*", re.MULTILINE)
EXERCISE = re.compile(r"^:{3,}\{exercise\}[^\n]*\n((?::[\w-]+:[^\n]*\n)*)\s*(.*)$",
                      re.MULTILINE)


def _chapter(path):
    nb = json.loads(path.read_text())
    md = "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    code = "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code")
    return md, code


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.name)
def test_every_chapter_has_four_graded_exercises_one_conceptual(path):
    """Issue 12: at least four exercises, each with its level and time and graded by a
    check of deltalib.exercises, and at least one conceptual (a choice with feedback on
    each wrong option)."""
    md, code = _chapter(path)
    exercises = EXERCISE.findall(md)
    assert len(exercises) >= 4, f"{path.name}: {len(exercises)} exercises"
    for _options, first_line in exercises:
        assert LEVEL.match(first_line), (
            f"{path.name}: an exercise starts with {first_line[:60]!r}, not with its "
            "level and time, e.g. '*Apply, about 10 minutes.*'")
    checks = set(re.findall(r"\b(check_\w+)\(", code))
    assert len(checks) >= 4, f"{path.name} calls only {sorted(checks)}"
    for name in checks:
        assert hasattr(ex, name), f"{path.name} calls {name}, not in deltalib.exercises"
    conceptual = [n for n in checks if re.search(r"grade_choice|choice_letter",
                                                 inspect.getsource(getattr(ex, n)))]
    assert conceptual, f"{path.name} has no conceptual (multiple-choice) exercise"


@pytest.mark.parametrize("chapter, name, check", CHECKS, ids=[f"{c}.{n}" for c, n, _ in CHECKS])
def test_every_check_offers_a_second_tier_hint(chapter, name, check):
    """Tiered hints: every check takes hint= (1 says what differs, 2 says more)."""
    param = inspect.signature(check).parameters.get("hint")
    assert param is not None and param.default == 1, f"{name} needs hint: int = 1"


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.name)
def test_check_cells_print_only_the_message(path):
    """A check call that ends a cell ends with ';', so no bare True/False shows under it."""
    nb = json.loads(path.read_text())
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        lines = [ln for ln in "".join(cell["source"]).rstrip().splitlines() if ln.strip()]
        if not lines:
            continue
        last = lines[-1].strip()
        if last.endswith(";"):
            continue
        if re.match(r"check_\w+\(", last) or last == ")" and any(
                re.match(r"check_\w+\(", ln.strip()) for ln in lines[-6:]):
            pytest.fail(f"{path.name} cell {i}: the check call should end with ';' "
                        f"({last[:60]!r})")
