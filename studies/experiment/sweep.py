"""A study's sweep: the cartesian product of the swept keys, one validated sample each.

The sweep maps dotted keys (``"sun.elevation_deg"``) to a list of values or a range
(:class:`landsight.studies.config.study.RangeSpec`); it expands lazily, in the order the keys
are written, each sample with a stable id (``s0004-<hash of its overrides>``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from landsight.core.errors import InputError
from landsight.studies.config.body_defaults import resolve_study
from landsight.studies.config.provenance import config_hash
from landsight.studies.config.study import REPLICATES_KEY, RangeSpec, StudyConfig
from landsight.studies.config.validation import format_validation_error


class Sample(BaseModel):
    """One expanded point of the sweep."""

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)

    index: int
    sample_id: str
    overrides: dict[str, Any]
    config: StudyConfig
    #: Which repetition of its parameters this sample is (0-based; 0 without replicates).
    replicate: int = 0


#: The overrides key of a sample's replicate number (``[sweep] replicates = N``).
REPLICATE_KEY = "replicate"


def _set_dotted(d: dict, key: str, value: Any) -> None:
    from landsight.studies.config.sensors import RENAMED_KEYS

    if key in RENAMED_KEYS:
        raise InputError(f"sweep.{key}", f"is no longer a key: use {RENAMED_KEYS[key]}")
    parts = key.split(".")
    cur = d
    for p in parts[:-1]:
        if not isinstance(cur, dict) or p not in cur:
            raise InputError(f"sweep.{key}", f"no such key {p!r} in the study schema")
        cur = cur[p]
    if not isinstance(cur, dict) or parts[-1] not in cur:
        raise InputError(f"sweep.{key}", f"no such key {parts[-1]!r} in the study schema")
    cur[parts[-1]] = value


def _sample_id(index: int, overrides: dict) -> str:
    return f"s{index:04d}-{config_hash(overrides)[:8]}"


#: Sweeps up to this many samples are validated sample by sample when they expand;
#: larger ones validate every value of every key once (the other keys at their first
#: value) and build a sample only when it is used.
EAGER_VALIDATION_SAMPLES = 2000


class Sweep(Sequence):
    """The samples of a study's sweep, computed per index (a lazy cartesian product).

    The order is that of :func:`itertools.product` over the sweep keys in the order they
    are written (the last key varies fastest); ids and overrides cost no validation.
    """

    def __init__(self, study: StudyConfig, keys: list[str], value_lists: list[list]) -> None:
        self.study = study
        self.keys = keys
        self.value_lists = value_lists
        self._n = math.prod(len(v) for v in value_lists) if keys else 1
        self._base = study.base_dict()
        self._built: list[Sample] | None = None

    def __len__(self) -> int:
        return self._n

    def overrides(self, index: int) -> dict[str, Any]:
        """The swept values of sample ``index``."""
        if not 0 <= index < self._n:
            raise IndexError(index)
        out, rest = {}, index
        for k, vals in zip(reversed(self.keys), reversed(self.value_lists), strict=True):
            rest, j = divmod(rest, len(vals))
            out[k] = vals[j]
        return {k: out[k] for k in self.keys}

    def sample_id(self, index: int) -> str:
        return _sample_id(index, self.overrides(index))

    def build(self, index: int) -> Sample:
        """Sample ``index`` with its fully validated config."""
        overrides = self.overrides(index)
        d = copy.deepcopy(self._base)
        for k, v in overrides.items():
            if k != REPLICATE_KEY:  # a replicate is not a config value
                _set_dotted(d, k, v)
        d["sweep"] = {}
        try:
            cfg = StudyConfig.model_validate(d)
            # the values left to the body, filled in: each record shows what it used
            cfg = resolve_study(cfg)
        except ValidationError as exc:
            err = format_validation_error(exc, StudyConfig)
            raise InputError(f"sweep: {err.field}", err.message) from None
        except InputError as exc:
            raise InputError(f"sweep: {exc.field}", exc.message) from None
        return Sample(index=index, sample_id=_sample_id(index, overrides),
                      overrides=overrides, config=cfg,
                      replicate=int(overrides.get(REPLICATE_KEY, 0)))

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self._n))]
        if index < 0:
            index += self._n
        if self._built is not None:
            return self._built[index]
        return self.build(index)

    def __iter__(self):
        for i in range(self._n):
            yield self[i]

    def materialise(self) -> None:
        """Build and validate every sample now (small sweeps: errors up front)."""
        self._built = [self.build(i) for i in range(self._n)]


def _canonical(value: Any) -> Any:
    """A hashable form of a sweep value in which equal values are equal (``30`` and
    ``30.0``, lists, tables)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, (list, tuple)):
        return tuple(_canonical(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _canonical(v)) for k, v in value.items()))
    return repr(value)


def _refuse_duplicates(key: str, values: list) -> None:
    """A value listed twice would run the same sample twice under two ids, and a
    comparison would count it twice: replicates are said explicitly."""
    seen: set = set()
    for v in values:
        c = _canonical(v)
        if c in seen:
            raise InputError(f"sweep.{key}", f"lists {v!r} more than once; give each value once "
                                             f"(for repeated draws use sweep.{REPLICATES_KEY} "
                                             "= N)")
        seen.add(c)


def expand_sweep(study: StudyConfig) -> Sweep:
    """The cartesian product of the sweep as a :class:`Sweep` (see there).

    Raises
    ------
    InputError
        A sweep key that is not in the schema, a value out of range (also the body's,
        :mod:`landsight.studies.config.body_defaults`; every sample of a sweep up to
        ``EAGER_VALIDATION_SAMPLES``; beyond, every value of every key once),
        more samples than ``max_samples``, or a sweep that expands to zero samples.
    """
    # replicates are the last (fastest) dimension, named "replicate" in the overrides;
    # one replicate adds nothing, so the ids of a study without replicates stay as they were
    resolve_study(study)  # the base config's own body errors, named without "sweep:"
    n_replicates = study.sweep.get(REPLICATES_KEY, 1)
    specs = {k: v for k, v in study.sweep.items() if k != REPLICATES_KEY}
    if n_replicates > 1:
        specs[REPLICATE_KEY] = list(range(n_replicates))
    keys = list(specs)
    # the size first, from counts alone: a sweep of 1e15 values is refused at once
    total = 1
    for k in keys:
        spec = specs[k]
        total *= spec.count() if isinstance(spec, RangeSpec) else len(spec)
    if total > study.max_samples:
        raise InputError("sweep", f"expands to {total:.4g} samples, more than max_samples = "
                                  f"{study.max_samples:g} (raise max_samples to run it)")
    value_lists = []
    for k in keys:
        spec = specs[k]
        vals = spec.values() if isinstance(spec, RangeSpec) else list(spec)
        if not vals:
            raise InputError(f"sweep.{k}", "expands to zero values; give at least one")
        if not isinstance(spec, RangeSpec):
            _refuse_duplicates(k, vals)
        value_lists.append(vals)
    sweep = Sweep(study, keys, value_lists)
    if len(sweep) <= EAGER_VALIDATION_SAMPLES:
        sweep.materialise()
        return sweep
    # every value of every key, with the other keys at their first value: each swept
    # value meets its field and the checks across fields, without building the product
    for pos, vals in enumerate(value_lists):
        stride = math.prod(len(v) for v in value_lists[pos + 1:])
        for j in range(len(vals)):
            sweep.build(j * stride)
    return sweep
