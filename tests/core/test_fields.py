"""Array fields of frozen dataclasses: cast, checked, not copied when already right."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.core.fields import set_array_fields


@dataclass(frozen=True)
class _Pair:
    a: object
    b: object

    def __post_init__(self) -> None:
        set_array_fields(self, {"a": np.float32, "b": bool}, self._check)

    @staticmethod
    def _check(array: np.ndarray, name: str) -> None:
        if array.shape != (2,):
            raise InputError(name, f"shape {array.shape} is not (2,)")


def test_fields_are_cast_in_place_of_the_inputs():
    kept = np.array([1.5, 2.5], np.float32)
    p = _Pair(kept, [1, 0])
    assert p.a is kept  # already float32: no copy
    assert p.b.dtype == bool and p.b.tolist() == [True, False]
    q = _Pair([1, 2], np.array([0.0, 2.0]))
    assert q.a.dtype == np.float32 and q.b.tolist() == [False, True]


def test_the_check_names_the_field():
    with pytest.raises(InputError, match="b: shape \\(3,\\) is not"):
        _Pair([1.0, 2.0], [True, False, True])
