"""Checks of command-line option values, shared by the sub-commands.

Each returns the parsed value or raises :class:`scenes.errors.InputError` naming the
option and the allowed range (the CLI prints it as one line and exits with code 2).
"""

from __future__ import annotations

import numpy as np

from scenes.errors import InputError, require_range


def number(value, option: str, low=None, high=None, low_inclusive=True,
           high_inclusive=True) -> float:
    """A float option in an interval, else :class:`InputError` naming ``option``."""
    v = require_range(option, value, low, high, low_inclusive=low_inclusive,
                      high_inclusive=high_inclusive and high is not None)
    if not np.isfinite(v):
        raise InputError(option, f"must be a finite number, got {value!r}")
    return v


def integer(value, option: str, low: int, high: int | None = None) -> int:
    """An integer option in ``[low, high]``."""
    allowed = f"[{low}, {high}]" if high is not None else f">= {low}"
    try:
        v = int(str(value), 10)
    except ValueError:
        raise InputError(option, f"must be an integer {allowed}, got {value!r}") from None
    if v < low or (high is not None and v > high):
        raise InputError(option, f"must be an integer {allowed}, got {value!r}")
    return v
