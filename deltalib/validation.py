"""One error policy for every argument that a user of deltalib passes in.

* a value of the wrong **type** raises :class:`TypeError`;
* a value of the right type but a wrong **value** (shape, sign, NaN, out of range)
  raises :class:`ValueError`;
* each message names the function and the argument, shows the value received, and
  says what to do.

The checks here are written once and used by every module (the MPC, the simulation,
the tuning helpers, the nonlinear-robot controllers), so that the same mistake gets the
same message everywhere.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MAX_SAMPLES",
    "as_finite_array",
    "plainly_finite",
    "per_channel",
    "positive_float",
    "positive_int",
    "weights",
]

#: The largest number of samples a simulation or a recorded loop will allocate.
MAX_SAMPLES = 10_000_000


_F64 = np.dtype(np.float64)  # the cheap type checks of the fast paths compare to it


def plainly_finite(value: Any, shape: tuple[int, ...]) -> bool:
    """Whether ``value`` is a float64 ndarray of exactly ``shape`` with finite entries.

    The cheap test that the fast paths run before the full checks: no conversion, and
    finiteness decided by one dot product (a NaN or inf makes it NaN or inf; so does an
    overflow of huge but finite entries, which then take the full check).

    Parameters
    ----------
    value : Any
        What the user passed.
    shape : tuple of int
        The required shape.

    Returns
    -------
    bool
        False means "check it properly", not "wrong".
    """
    if type(value) is not np.ndarray or value.dtype is not _F64 or value.shape != shape:
        return False
    flat = value.reshape(-1)
    return math.isfinite(flat.dot(flat))


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def positive_int(value: Any, name: str, where: str) -> int:
    """``value`` as an ``int`` >= 1, or a clear error.

    Parameters
    ----------
    value : Any
        What the user passed.
    name : str
        The argument's name, for the message.
    where : str
        The function or class that received it, for the message.

    Returns
    -------
    int

    Raises
    ------
    TypeError
        If ``value`` is not an integer (``bool`` and ``float`` included: ``10.0`` is
        refused, so that a computed horizon is rounded on purpose).
    ValueError
        If it is below 1.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(
            f"{where}: {name} must be a positive integer, got {_short(value)} "
            f"({type(value).__name__}); pass e.g. {name}=10"
        )
    if value < 1:
        raise ValueError(f"{where}: {name} must be a positive integer, got {value}")
    return int(value)


def positive_float(value: Any, name: str, where: str, *, unit: str = "") -> float:
    """``value`` as a finite ``float`` > 0, or a clear error.

    Parameters
    ----------
    value : Any
        What the user passed.
    name, where : str
        The argument's and the receiver's names, for the message.
    unit : str, optional
        The unit, for the message (e.g. ``"s"``).

    Returns
    -------
    float

    Raises
    ------
    TypeError
        If ``value`` is not a real number.
    ValueError
        If it is not finite or not positive.
    """
    suffix = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"{where}: {name} must be a positive number{suffix and ' (in' + suffix + ')'},"
            f" got {_short(value)} ({type(value).__name__})"
        )
    out = float(value)
    if not (math.isfinite(out) and out > 0):
        raise ValueError(f"{where}: {name} must be a positive number (finite), got {value!r}")
    return out


def per_channel(value: Any, n: int, name: str, where: str, *, default: float,
                allow_inf: bool = False) -> NDArray[np.float64]:
    """A scalar or ``n`` numbers as a float array of shape (n,): one value per channel.

    Parameters
    ----------
    value : Any
        ``None`` (the default for every channel), a number, or ``n`` numbers.
    n : int
        Number of channels.
    name, where : str
        The argument's and the receiver's names, for the message.
    default : float
        The value used when ``value`` is None.
    allow_inf : bool, default False
        Accept ``+-inf`` (e.g. "no limit").

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        On a wrong shape, NaN, or (unless ``allow_inf``) an infinite entry.
    """
    if value is None:
        return np.full(n, float(default))
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{where}: {name} must be a number or {n} numbers, got {_short(value)}"
        ) from exc
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(
            f"{where}: {name} must be a scalar or have shape ({n},) (one value per"
            f" channel), got shape {arr.shape}"
        )
    if np.any(np.isnan(arr)):
        raise ValueError(f"{where}: {name} must not contain NaN, got {arr}")
    if not allow_inf and not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: {name} must be finite, got {arr}")
    return arr


def weights(value: Any, n: int, name: str, where: str) -> NDArray[np.float64]:
    """Non-negative weights per channel (see :func:`per_channel`).

    Parameters
    ----------
    value : Any
        A number or ``n`` numbers, each >= 0.
    n : int
        Number of channels.
    name, where : str
        The argument's and the receiver's names, for the message.

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    TypeError, ValueError
        As :func:`per_channel`; ValueError also for a negative weight.
    """
    arr = per_channel(value, n, name, where, default=0.0)
    if np.any(arr < 0):
        raise ValueError(f"{where}: {name} must be >= 0 (a weight), got {arr}")
    return arr


def as_finite_array(value: Any, shape: tuple[int, ...], name: str,
                    where: str, meaning: str = "") -> NDArray[np.float64]:
    """``value`` as a finite float array of exactly ``shape``, or a clear error.

    Parameters
    ----------
    value : Any
        What the user passed.
    shape : tuple of int
        The required shape.
    name, where : str
        The argument's and the receiver's names, for the message.
    meaning : str, optional
        What the entries are (e.g. ``"one value per output"``), for the message.

    Returns
    -------
    ndarray

    Raises
    ------
    TypeError
        If ``value`` is not numeric.
    ValueError
        On a wrong shape or a NaN/inf.
    """
    if plainly_finite(value, shape):
        return value  # the common case, checked in a few hundred nanoseconds
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{where}: {name} must be numbers of shape {shape}, got {_short(value)}"
        ) from exc
    if arr.shape != shape:
        extra = f" ({meaning})" if meaning else ""
        raise ValueError(f"{where}: {name} must have shape {shape}{extra}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: {name} must be finite (no NaN or inf), got {arr}")
    return arr
