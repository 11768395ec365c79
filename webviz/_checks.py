"""Input checks shared by the core: they turn bad input into errors that name the value."""

from __future__ import annotations

import math

import numpy as np

from .errors import InvalidInputError


def _index(shape: tuple[int, ...], flat: int) -> str:
    return ", ".join(str(int(i)) for i in np.unravel_index(flat, shape))


def finite_array(name: str, value, *, last: tuple[int, ...] | None = None,
                 ndim_min: int = 0) -> np.ndarray:
    """``value`` as a float64 array whose trailing shape is ``last``, with every entry finite.

    Raises InvalidInputError naming ``name`` and the first bad index, e.g. ``q[3] = nan``.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be an array of numbers, got {value!r}") from exc
    if last is not None:
        k = len(last)
        if arr.ndim < k or arr.shape[arr.ndim - k:] != last:
            want = "(..., " + ", ".join(map(str, last)) + ")" if k else "()"
            raise InvalidInputError(f"{name} must have shape {want}, got shape {arr.shape}")
    if arr.ndim < ndim_min:
        raise InvalidInputError(f"{name} must have at least {ndim_min} dimension(s), "
                                f"got shape {arr.shape}")
    if not math.isfinite(arr.sum()) and not np.isfinite(arr).all():  # sum: a fast first look
        flat = int(np.flatnonzero(~np.isfinite(arr))[0])
        where = f"[{_index(arr.shape, flat)}]" if arr.ndim else ""
        raise InvalidInputError(f"{name}{where} = {arr.flat[flat]} must be finite")
    return arr


def positive(name: str, value: float) -> float:
    """A finite scalar > 0."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise InvalidInputError(f"{name} = {v} must be > 0")
    return v
