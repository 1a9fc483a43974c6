"""The building blocks of the study config: the strict base model, and field types whose
ranges and defaults come from the models they configure."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from landsight.core.errors import Bounds


class Strict(BaseModel):
    """The base of every config section: unknown keys are errors, values never coerced."""

    # strict: a TOML string or boolean is never read as a number ("80", true)
    # allow_inf_nan: no key of a study takes NaN or an infinity (TOML can write both)
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, strict=True,
                              allow_inf_nan=False)


def within(bounds: Bounds, kind: type = int):
    """A number in a model's declared :class:`~landsight.core.errors.Bounds` (the range is
    defined where the model is)."""
    limits = {}
    if bounds.low is not None:
        limits["ge" if bounds.low_inclusive else "gt"] = bounds.low
    if bounds.high is not None:
        limits["le" if bounds.high_inclusive else "lt"] = bounds.high
    return Annotated[kind, Field(**limits)]


PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
#: A position or offset in metres: any finite number (NaN or inf would fail a sample later).
Finite = Annotated[float, Field(allow_inf_nan=False)]
Angle = Annotated[float, Field(ge=-180, le=180)]


def default_of(model: type, name: str) -> Any:
    """A model's own default for one of its fields (the config repeats no number)."""
    return model.__dataclass_fields__[name].default
