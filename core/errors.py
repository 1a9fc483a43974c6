"""Typed errors for bad input, and the valid ranges that models declare.

Every public function that checks its input raises :class:`InputError` with the
offending field named and the allowed range stated, so that the CLI can print
one line and exit with code 2.
"""

from __future__ import annotations

from typing import NamedTuple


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


class Bounds(NamedTuple):
    """The valid interval ``low .. high`` of a model's field, each end closed unless said
    otherwise; None is an open end.

    A model declares its fields' bounds once, where the model is; its own checks, the
    study config (:mod:`landsight.studies.config.study`) and the CLI read them from there.
    """

    low: float | None
    high: float | None
    low_inclusive: bool = True
    high_inclusive: bool = True

    def check(self, field: str, value: float) -> float:
        """``value`` if it lies in the interval, else :class:`InputError` naming ``field``."""
        return require_range(field, value, self.low, self.high,
                             low_inclusive=self.low_inclusive,
                             high_inclusive=self.high_inclusive)

    def check_integer(self, field: str, value: int) -> int:
        """An integer in the interval (booleans and fractions refused)."""
        try:  # text ("abc"), NaN and infinities are no integers either
            whole = not isinstance(value, bool) and float(value).is_integer()
        except (TypeError, ValueError, OverflowError):
            whole = False
        if not whole:
            raise InputError(field, f"must be an integer in {self.describe()}, got {value!r}")
        return int(self.check(field, value))

    def describe(self) -> str:
        """``[1, 16384]``, ``(0, 170)``, ``[0, inf)``."""
        lo = "-inf" if self.low is None else _number(self.low)
        hi = "inf" if self.high is None else _number(self.high)
        return (f"{'[' if self.low_inclusive and self.low is not None else '('}{lo}, "
                f"{hi}{']' if self.high_inclusive and self.high is not None else ')'}")


def _number(v: float) -> str:
    """``16384``, ``0.5``: whole numbers in full, others as ``%g``."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e16 else f"{v:g}"
