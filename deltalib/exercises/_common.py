"""Shared machinery of the exercise checks.

A check never raises on a wrong answer: it prints what is wrong (what differs, for
which input) and a hint, and returns False; it prints a short confirmation and
returns True on a right answer. These helpers keep the messages uniform.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from typing import Any

import numpy as np

from ..robot import DeltaRobot

__all__ = [
    "array_or_none",
    "as_array",
    "call_student",
    "choice_letter",
    "close",
    "compare",
    "fail",
    "grade_choice",
    "miss_text",
    "resolve_robot",
    "succeed",
    "tiered_hint",
]


def succeed(message: str) -> bool:
    """Print a confirmation and return True."""
    print(f"Correct: {message}")
    return True


def fail(message: str, hint: str | None = None) -> bool:
    """Print what is wrong, and a hint, and return False."""
    print(f"Not yet: {message}")
    if hint:
        print(f"Hint: {hint}")
    return False


def call_student(func: Callable[..., Any], *args: Any, what: str = "your function",
                 **kwargs: Any) -> tuple[bool, Any]:
    """Call a student's function, turning an exception into a message.

    Returns
    -------
    ok : bool
        False if the call raised; the message has then been printed.
    value : Any
        The return value, or None.
    """
    if not callable(func):
        fail(f"{what} should be a function, got {type(func).__name__}",
             "define it with def ...: and pass the function itself, without calling it")
        return False, None
    try:
        return True, func(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - any student error becomes feedback
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        fail(
            f"{what} raised {type(exc).__name__}: {exc} (line {frame.lineno}: "
            f"{frame.line})",
            "run it on its own in a cell to see the full error",
        )
        return False, None


def compare(got: Any, expected: Any, *, name: str, at: str = "", atol: float = 1e-9,
            rtol: float = 1e-7, unit: str = "", hint: str | None = None) -> bool:
    """Compare a student's array with the expected one; print a message if they differ.

    Returns True when they agree (and prints nothing), False otherwise.
    """
    where = f" {at}" if at else ""
    if got is None:
        return fail(f"{name}{where} is None: did you forget to return it?", hint)
    try:
        g = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        return fail(f"{name}{where} should be numbers, got {got!r}", hint)
    e = np.asarray(expected, dtype=float)
    if g.shape != e.shape:
        return fail(f"{name}{where} has shape {g.shape}, expected {e.shape}", hint)
    if not np.all(np.isfinite(g)):
        return fail(f"{name}{where} contains NaN or inf: {g}", hint)
    if not np.allclose(g, e, atol=atol, rtol=rtol):
        err = np.abs(g - e)
        k = np.unravel_index(int(np.argmax(err)), err.shape) if err.ndim else ()
        return fail(
            f"{name}{where} is {np.array2string(g, precision=6)}{unit}, expected "
            f"{np.array2string(e, precision=6)}{unit} (largest difference "
            f"{float(err.max()):.3g}{unit} at index {tuple(int(i) for i in k)})",
            hint,
        )
    return True


def resolve_robot(robot: Any, *, default: bool = True) -> DeltaRobot | None:
    """The robot a check uses: a DeltaRobot, a preset's name, or None for the default.

    Every check that takes a ``robot`` argument resolves it here, so that
    ``check_...(func, "book_default")`` works like ``check_...(func,
    DeltaRobot.preset("book_default"))``.

    Parameters
    ----------
    robot : DeltaRobot, str or None
        The robot; a name of :attr:`DeltaRobot.PRESETS` (e.g. ``"book_default"``,
        ``"abb_irb360"``); or None for the book's default robot.
    default : bool, default True
        Whether None means the default robot; with False (a check whose robot is a
        required argument) None is an error like any other non-robot.

    Returns
    -------
    DeltaRobot or None
        None (after printing what is wrong and what to pass) for an unknown name or
        anything else.
    """
    if robot is None and default:
        return DeltaRobot()
    if isinstance(robot, DeltaRobot):
        return robot
    presets = ", ".join(repr(name) for name in DeltaRobot.PRESETS)
    if isinstance(robot, str):
        try:
            return DeltaRobot.preset(robot)
        except ValueError:
            fail(f"robot should be a DeltaRobot or a preset name, and {robot!r} is not a "
                 f"preset; the presets are {presets}",
                 "pass the robot of the notebook, e.g. robot=robot, or a preset name")
            return None
    fail(f"robot should be a DeltaRobot or a preset name ({presets}), got "
         f"{type(robot).__name__} {robot!r:.60}",
         "pass the robot of the notebook, e.g. robot=robot, or leave it out")
    return None


def array_or_none(value: Any) -> np.ndarray | None:
    """A student's answer as a float array, or None if it is not numbers (quietly).

    For diagnosing a wrong answer (is it the transpose? in degrees?) where a message
    is not wanted; :func:`as_array` is the one that prints what is wrong.

    Parameters
    ----------
    value : Any
        The answer.

    Returns
    -------
    ndarray or None
        ``np.asarray(value, dtype=float)``, or None if that fails (None, a function,
        text, ragged lists).
    """
    if value is None or callable(value):
        return None
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None


def close(got: Any, expected: Any, *, rtol: float = 1e-7, atol: float = 0.0) -> bool:
    r"""True if ``got`` is ``expected`` to within ``atol + rtol * max|expected|``.

    The one tolerance rule of the checks: ``got`` must be numbers of the shape of
    ``expected``, all finite, and every entry within

    .. math:: |got_i - expected_i| \le atol + rtol \cdot \max_j |expected_j|

    of the expected one. ``rtol`` is relative to the size of the *whole* answer (its
    largest entry), not to each entry, so that a small entry of a matrix is judged on
    the matrix's scale; ``atol`` is absolute, in the answer's units. For a scalar the
    two are the usual relative and absolute tolerances.

    Parameters
    ----------
    got : Any
        The student's answer (anything: None or text give False).
    expected : array_like
        The reference.
    rtol : float, default 1e-7
        Tolerance relative to ``max |expected|``.
    atol : float, default 0
        Absolute tolerance.

    Returns
    -------
    bool
    """
    g = array_or_none(got)
    e = np.asarray(expected, dtype=float)
    if g is None or g.shape != e.shape or not np.all(np.isfinite(g)):
        return False
    if e.size == 0:
        return True
    bound = atol + rtol * float(np.max(np.abs(e)))
    return bool(np.max(np.abs(g - e)) <= bound)


def as_array(value: Any, name: str, shape: tuple[int, ...], hint: str | None = None, *,
             at: str = "") -> np.ndarray | None:
    """A student's answer as a finite float array of the expected shape.

    Returns None, after printing what is wrong (None, a function instead of its
    result, not numbers, the wrong shape, NaN or inf) and the hint.
    """
    where = f" {at}" if at else ""
    if value is None:
        fail(f"{name}{where} is None: did you forget to return it, or to give it a value "
             f"(an array of shape {shape})?", hint)
        return None
    if callable(value):
        fail(f"{name}{where} is a function; give its result (call your function)", hint)
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        fail(f"{name}{where} should be an array of numbers of shape {shape}, got "
             f"{type(value).__name__} {value!r:.60}", hint)
        return None
    if arr.shape != shape:
        fail(f"{name}{where} has shape {arr.shape}, expected {shape}", hint)
        return None
    if not np.all(np.isfinite(arr)):
        fail(f"{name}{where} contains NaN or inf", hint)
        return None
    return arr


def tiered_hint(hints: tuple[str, str], level: Any) -> str:
    """The hint of the requested tier: 1 says what differs, 2 says more.

    Parameters
    ----------
    hints : tuple of str
        The first-tier and the second-tier hint.
    level : Any
        The student's ``hint=`` argument; anything but 2 gives the first tier.

    Returns
    -------
    str
    """
    return hints[1] if level == 2 else hints[0]


def choice_letter(answer: Any, options: dict[str, str]) -> str | None:
    """A multiple-choice answer as one of the option letters, or None.

    Parameters
    ----------
    answer : Any
        The student's answer (``"b"``, ``" B "``; anything else gives None).
    options : dict
        The options, keyed by lower-case letter.

    Returns
    -------
    str or None
    """
    if isinstance(answer, str) and answer.strip().lower() in options:
        return answer.strip().lower()
    return None


def grade_choice(answer: Any, options: dict[str, str], correct: str,
                 feedback: dict[str, tuple[str, str]], *, hint: Any = 1,
                 success: str, name: str = "my_choice",
                 first_hint: str = "reread the options and the section they refer to",
                 wrong: str = "({letter}) is not it: {why}") -> bool:
    """Grade a multiple-choice answer, with feedback on each wrong option.

    The one shape of the book's conceptual questions: the student sets ``name`` to a
    letter; a letter that is not an option gets a message listing the letters; a
    wrong option gets why it is wrong (its first feedback string) and, with
    ``hint=2``, the second, more detailed string; the right one gets ``success``.
    The check never names the right letter.

    Parameters
    ----------
    answer : Any
        The student's answer (``"b"``, ``" B "``; anything else is refused with a
        message).
    options : dict of str to str
        The options, keyed by lower-case letter.
    correct : str
        The right letter (a key of ``options``).
    feedback : dict of str to (str, str)
        For each wrong letter, (why it is wrong, a second-tier hint). Every wrong
        option must have an entry.
    hint : Any, default 1
        The student's hint level; 2 gives the second-tier hint.
    success : str
        The confirmation printed for the right letter (it may explain why).
    name : str, default "my_choice"
        The variable the student sets, named in the messages.
    first_hint : str, optional
        The first-tier hint printed under a wrong option.
    wrong : str, optional
        The message for a wrong option, formatted with ``letter`` and ``why``.

    Returns
    -------
    bool
        True for the right letter.

    Raises
    ------
    ValueError
        If ``correct`` is not an option or a wrong option has no feedback (a bug in
        the check, not in the student's answer).
    """
    others = set(options) - {correct}
    if correct not in options or others - set(feedback):
        raise ValueError(f"grade_choice: correct={correct!r} must be an option and every "
                         f"other option needs feedback (missing {sorted(others - set(feedback))})")
    letter = choice_letter(answer, options)
    letters = ", ".join(options)
    if letter is None:
        return fail(f"{name} should be one of the letters {letters}, got {answer!r:.40}",
                    f'set {name} = "a" (or another letter: {letters})')
    if letter != correct:
        why, more = feedback[letter]
        return fail(wrong.format(letter=letter, why=why), more if hint == 2 else first_hint)
    return succeed(success)


def miss_text(got: float, expected: float, *, rtol: float = 0.0, atol: float = 0.0,
              unit: str = "") -> str:
    """How far a numeric answer is off, and what the check allows, without the answer.

    A close-but-wrong answer deserves to know it is close and what the tolerance is;
    printing the difference exactly would hand over the expected value (``got`` minus
    the difference), so the size of the miss is rounded to one significant figure
    and its direction is given in words.

    Parameters
    ----------
    got, expected : float
        The student's value and the reference.
    rtol, atol : float
        The check's tolerance: ``|got - expected| <= atol + rtol * |expected|``.
    unit : str, optional
        The unit of ``atol`` (and of the miss), e.g. ``" deg"``.

    Returns
    -------
    str
        For example ``"too high by about 0.2 % (the check allows 0.1 %)"``.
    """
    err = float(got) - float(expected)
    side = "too high" if err > 0 else "too low"
    allowed = []
    if rtol > 0:
        allowed.append(f"{100 * rtol:.2g} %")
    if atol > 0:
        allowed.append(f"{atol:.2g}{unit}")
    allows = " + ".join(allowed) if allowed else "no error"
    def one_figure(x: float) -> str:  # 0.2, 10, 3e-05 (not 1e+01)
        return f"{float(f'{x:.1g}'):g}"

    if float(expected) != 0 and rtol > 0:
        size = f"{one_figure(100 * abs(err) / abs(float(expected)))} %"
    else:
        size = f"{one_figure(abs(err))}{unit}"
    return f"{side} by about {size} (the check allows {allows})"
