"""Typed errors for bad input.

Every public function that checks its input raises :class:`InputError` with the
offending field named and the allowed range stated, so that the CLI can print
one line and exit with code 2.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input.

    Parameters
    ----------
    field : str
        Name of the option, key or argument that is wrong (e.g. ``"--sun-elevation"``
        or ``"sun.elevation_deg"``).
    message : str
        What is wrong and what is allowed, e.g. ``"must be in (0, 90], got 95"``.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


def require_range(
    field: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """Check ``low <= value <= high`` (open or closed ends) and return ``value``.

    Raises
    ------
    InputError
        Naming ``field`` and the allowed interval.
    """
    import math

    lo_br = "[" if low_inclusive and low is not None else "("
    hi_br = "]" if high_inclusive and high is not None else ")"
    lo_txt = "-inf" if low is None else f"{low:g}"
    hi_txt = "inf" if high is None else f"{high:g}"
    interval = f"{lo_br}{lo_txt}, {hi_txt}{hi_br}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"must be a number in {interval}, got {value!r}") from None
    bad = math.isnan(v)
    if low is not None:
        bad |= v < low if low_inclusive else v <= low
    if high is not None:
        bad |= v > high if high_inclusive else v >= high
    if bad:
        raise InputError(field, f"must be in {interval}, got {value!r}")
    return v
