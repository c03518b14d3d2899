"""Argument checks shared by the public API: types first, with messages that name the value."""

from __future__ import annotations

import numbers

import numpy as np


class InputTypeError(TypeError):
    """An argument of the wrong type; the message names the argument, its value and what is
    expected."""


class InputValueError(ValueError):
    """An argument of the right type with a value that is not allowed."""


def real(where: str, name: str, value, unit: str = "") -> float:
    """``value`` as a float, if it is a real number (not a string, not a bool)."""
    if isinstance(value, bool | str | bytes) or not isinstance(value, numbers.Real):
        raise InputTypeError(f"{where}: {name} = {value!r} must be a real number"
                             + (f" ({unit})" if unit else ""))
    try:
        return float(value)
    except OverflowError:          # an integer beyond any float (TOML's are unbounded)
        raise InputValueError(f"{where}: {name} = {value} is too large for a number"
                              + (f" ({unit})" if unit else "")) from None


def instance(where: str, name: str, value, kind: type, hint: str = "") -> None:
    """Refuse ``value`` unless it is a ``kind``."""
    if not isinstance(value, kind):
        expected = getattr(kind, "__name__", None) or " or ".join(
            k.__name__ for k in getattr(kind, "__args__", ()))
        raise InputTypeError(f"{where}: {name} must be a {expected}, got "
                             f"{type(value).__name__}" + (f"; {hint}" if hint else ""))


def real_or_complex(values) -> np.ndarray:
    """``values`` as a float array, or complex if it is complex: the exponential window's
    frequencies ``Omega - i eps`` (and wavenumbers ``(Omega - i eps) / v``) are complex, every
    other frequency real (integers become floats)."""
    arr = np.asarray(values)
    return arr.astype(complex if np.iscomplexobj(arr) else float)


def frequencies(where: str, Omega) -> np.ndarray:
    """Angular frequencies as a finite 1-D array (a scalar becomes one frequency)."""
    try:
        arr = np.atleast_1d(np.asarray(Omega))
    except (TypeError, ValueError):
        raise InputTypeError(f"{where}: Omega must be an array of numbers (rad/s)") from None
    if arr.dtype.kind not in "iufc":
        raise InputTypeError(f"{where}: Omega must be numbers (rad/s), got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise InputValueError(f"{where}: Omega must be 1-D (rad/s), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputValueError(f"{where}: Omega must be finite (rad/s), got "
                         f"{arr[~np.isfinite(arr)][:3].tolist()}")
    return arr
