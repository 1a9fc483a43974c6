"""Pydantic validation errors as one line: the dotted key, what is allowed, what was given.

The allowed values are read off the model itself (its ``Field`` bounds and ``Literal``
choices), so that a message states the same range the model enforces: the study
config (:mod:`landsight.studies.config.study`) and the CLI (:mod:`landsight.studies.cli.sections`)
both report through here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel, ValidationError

from landsight.core.errors import Bounds, InputError


def _field_info(root: type[BaseModel], loc: Sequence) -> Any:
    """The pydantic FieldInfo at ``loc`` below ``root`` (None where it is not a field)."""
    model, info = root, None
    for part in loc:
        fields = getattr(model, "model_fields", None)
        if not fields or str(part) not in fields:
            return None
        info = fields[str(part)]
        model = next((a for a in getattr(info.annotation, "__args__", (info.annotation,))
                      if isinstance(a, type) and issubclass(a, BaseModel)), None)
    return info


def _constraints(info: Any) -> list:
    """The annotated constraints of a field, also inside ``Annotated[...] | None``."""
    found = list(info.metadata)
    stack = [info.annotation]
    while stack:
        t = stack.pop()
        for m in getattr(t, "__metadata__", ()):
            found.extend(getattr(m, "metadata", [m]))
        stack.extend(get_args(t))
    return found


def _choices(root: type[BaseModel], loc: Sequence) -> tuple | None:
    """The values a Literal field allows (None for any other field)."""
    info = _field_info(root, loc)
    stack = [] if info is None else [info.annotation]
    while stack:
        t = stack.pop()
        if get_origin(t) is Literal:
            return get_args(t)
        stack.extend(get_args(t))
    return None


def allowed_interval(root: type[BaseModel], loc: Sequence) -> str | None:
    """The interval a numeric field allows, as ``[1, 16384]`` or ``(0, 90]``, from the
    bounds its model declares; None for a field without bounds."""
    import annotated_types as at

    info = _field_info(root, loc)
    if info is None:
        return None
    bounds = Bounds(None, None)
    for m in _constraints(info):
        if isinstance(m, at.Ge | at.Gt):
            bounds = bounds._replace(low=getattr(m, "ge", getattr(m, "gt", None)),
                                     low_inclusive=isinstance(m, at.Ge))
        elif isinstance(m, at.Le | at.Lt):
            bounds = bounds._replace(high=getattr(m, "le", getattr(m, "lt", None)),
                                     high_inclusive=isinstance(m, at.Le))
    if bounds.low is None and bounds.high is None:
        return None
    return bounds.describe()


def validation_message(err: dict, root: type[BaseModel]) -> str:
    """What is wrong and what is allowed, for one pydantic error below ``root``."""
    interval = allowed_interval(root, err["loc"])
    kind, got = err.get("type", ""), f"got {err.get('input')!r}"
    choices = _choices(root, err["loc"]) if kind == "literal_error" else None
    if choices:
        return f"must be one of {', '.join(map(str, choices))}, {got}"
    if interval is not None:
        if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
            return f"must be in {interval}, {got}"
        if kind.startswith("int_"):
            return f"must be an integer in {interval}, {got}"
        if kind.startswith("float_") or kind == "finite_number":
            return f"must be a finite number in {interval}, {got}"
    msg = err["msg"]
    if kind == "value_error":  # a validator's own sentence, without pydantic's prefix
        msg = msg.removeprefix("Value error, ")
    return f"{msg}, {got}"


def format_validation_error(exc: ValidationError, root: type[BaseModel]) -> InputError:
    """The first pydantic error below the model ``root`` as one line: dotted key, then
    what is allowed."""
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"]) or "config"
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, InputError):  # a model's own check, naming its field
        return InputError(f"{loc}.{cause.field}" if loc != "config" else cause.field,
                          cause.message)
    if err.get("type") == "extra_forbidden":
        return InputError(loc, "unknown key (not allowed by the study schema)")
    if err.get("type") == "missing":
        return InputError(loc, "required key is missing")
    return InputError(loc, validation_message(err, root))
