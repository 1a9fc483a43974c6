"""Pydantic validation errors as one line: the dotted key, what is allowed, what was given.

The allowed values are read off the model itself (its ``Field`` bounds and ``Literal``
choices), so that a message states the same range the model enforces: the study
config (:mod:`landsight.studies.config`) and the CLI (:mod:`landsight.studies.cli.sections`)
both report through here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel, ValidationError

from landsight.core.errors import InputError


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


def _number(v: float) -> str:
    """``16384``, ``4294967296``, ``0.5``: whole numbers in full, others as ``%g``."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e16 else f"{v:g}"


def allowed_interval(root: type[BaseModel], loc: Sequence) -> str | None:
    """The interval a numeric field allows, as ``[1, 16384]`` or ``(0, 90]``, from the
    bounds its model declares; None for a field without bounds."""
    import annotated_types as at

    info = _field_info(root, loc)
    if info is None:
        return None
    lo = hi = None
    lo_br, hi_br = "(", ")"
    for m in _constraints(info):
        if isinstance(m, at.Ge):
            lo, lo_br = m.ge, "["
        elif isinstance(m, at.Gt):
            lo, lo_br = m.gt, "("
        elif isinstance(m, at.Le):
            hi, hi_br = m.le, "]"
        elif isinstance(m, at.Lt):
            hi, hi_br = m.lt, ")"
    if lo is None and hi is None:
        return None
    lo_text = "-inf" if lo is None else _number(lo)
    hi_text = "inf" if hi is None else _number(hi)
    return f"{lo_br}{lo_text}, {hi_text}{hi_br}"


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
    return f"{err['msg']}, {got}"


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
