"""Input checks shared by the core: they turn bad input into errors that name the value.

One type rule for every numeric argument: a number is an int, a float or a numpy number, never
a string and never a boolean (``True`` is not 1.0 rad); a whole number may also be given as an
integral float (200.0). Arrays follow the same rule element by element.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .errors import InvalidInputError


def _index(shape: tuple[int, ...], flat: int) -> str:
    return ", ".join(str(int(i)) for i in np.unravel_index(flat, shape))


def _kind(value) -> str:
    return "a boolean" if isinstance(value, (bool, np.bool_)) else f"a {type(value).__name__}"


def first_non_number(value, path=()):
    """The index path of the first entry of nested lists/tuples that is not a number."""
    if isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            found = first_non_number(item, path + (i,))
            if found is not None:
                return found
        return None
    if isinstance(value, np.ndarray):
        return None if value.dtype.kind in "iuf" else (path, value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return path, value
    return None


def finite_array(
    name: str, value, *, last: tuple[int, ...] | None = None, ndim_min: int = 0
) -> np.ndarray:
    """``value`` as a float64 array whose trailing shape is ``last``, with every entry a finite
    number (no strings, no booleans).

    Raises InvalidInputError naming ``name`` and the first bad index, e.g. ``q[3] = nan``.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        arr = value.astype(float, copy=False)
    else:
        if isinstance(value, np.ndarray) and value.dtype.kind not in "iufO":
            raise InvalidInputError(f"{name} must be numbers, got an array of {value.dtype.name}")
        found = first_non_number(value)
        if found is not None:
            path, item = found
            if not path:
                raise InvalidInputError(
                    f"{name} must be an array of numbers, got {item!r} ({_kind(item)})"
                )
            where = f"[{', '.join(map(str, path))}]"
            if isinstance(item, np.ndarray):
                raise InvalidInputError(
                    f"{name}{where} must be numbers, got an array of {item.dtype.name}"
                )
            raise InvalidInputError(f"{name}{where} = {item!r} must be a number, not {_kind(item)}")
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"{name} must be an array of numbers of one shape, got {value!r}"
            ) from exc
    if last is not None:
        k = len(last)
        if arr.ndim < k or arr.shape[arr.ndim - k :] != last:
            want = "(..., " + ", ".join(map(str, last)) + ")" if k else "()"
            raise InvalidInputError(f"{name} must have shape {want}, got shape {arr.shape}")
    if arr.ndim < ndim_min:
        raise InvalidInputError(
            f"{name} must have at least {ndim_min} dimension(s), got shape {arr.shape}"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        total = arr.sum()
    if not math.isfinite(total) and not np.isfinite(arr).all():  # sum: a fast first look
        flat = int(np.flatnonzero(~np.isfinite(arr))[0])
        where = f"[{_index(arr.shape, flat)}]" if arr.ndim else ""
        raise InvalidInputError(f"{name}{where} = {arr.flat[flat]} must be finite")
    return arr


def number(name: str, value, unit: str = "") -> float:
    """A finite real number (not a string, not a boolean)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        what = "a number" + (f" of {unit}" if unit else "")
        raise InvalidInputError(f"{name} = {value!r} must be {what}, not {_kind(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidInputError(f"{name} = {v} must be finite")
    return v


def whole(name: str, value, minimum: int, maximum: int | None = None) -> int:
    """A whole number in [minimum, maximum] (an integral float is accepted)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidInputError(f"{name} = {value!r} must be a whole number, not {_kind(value)}")
    if isinstance(value, numbers.Integral):
        v = int(value)
    else:
        f = float(value)
        if not (math.isfinite(f) and f.is_integer()):
            raise InvalidInputError(f"{name} = {value!r} must be a whole number")
        v = int(f)
    if v < minimum:
        raise InvalidInputError(f"{name} = {v} must be >= {minimum}")
    if maximum is not None and v > maximum:
        raise InvalidInputError(f"{name} = {v} is too many (at most {maximum:,})")
    return v


def positive(name: str, value, unit: str = "") -> float:
    """A finite number > 0."""
    v = number(name, value, unit)
    if v <= 0:
        raise InvalidInputError(f"{name} = {v} must be > 0")
    return v


def choice(name: str, value, options: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in options:
        listed = " or ".join(repr(o) for o in options)
        raise InvalidInputError(f"{name} = {value!r} must be {listed}")
    return value
