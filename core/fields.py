"""Array fields of frozen dataclasses: each cast to its dtype and checked in one pass.

The data types of landsight (elevation maps, range scans...) are frozen dataclasses whose
``__post_init__`` turns the arrays they are given into arrays of fixed dtypes of one
shape; :func:`set_array_fields` is that step.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np


def set_array_fields(obj, dtypes: Mapping[str, np.dtype | type],
                     check: Callable[[np.ndarray, str], object]) -> None:
    """Replace fields of a frozen dataclass by arrays of the given dtypes.

    Parameters
    ----------
    obj : dataclass instance
        Frozen or not (fields are set through ``object.__setattr__``).
    dtypes : mapping of field name to dtype
        The fields to convert, in order; an array already of its dtype is not copied.
    check : callable ``(array, name)``
        Called on each converted array before it is set; raises on a bad one (e.g.
        :meth:`landsight.scenes.grid.GeoGrid.check_array`).
    """
    for name, dtype in dtypes.items():
        a = np.asarray(getattr(obj, name), dtype=dtype)
        check(a, name)
        object.__setattr__(obj, name, a)
