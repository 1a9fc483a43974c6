"""``add_argument`` keywords from a model's field: help, range and default said once.

An option that fills a model's field (a study section, or a command's own options model,
:mod:`landsight.studies.config.options`) states in its help the range and default that
field declares, so that no number of a range or default is written in a CLI module. The
option's value stays None until given: the model's default then applies, and the model
validates what was given (:func:`landsight.studies.cli.sections.fill`).
"""

from __future__ import annotations

import argparse
from typing import Any

from pydantic import BaseModel

from landsight.studies.config.validation import allowed_interval

#: ``default=`` of :func:`field_kwargs`: say the model's own default.
MODEL_DEFAULT = object()


def _default_text(default: Any) -> str | None:
    if default is None:
        return None
    return f"default {default:g}" if isinstance(default, int | float) and not isinstance(
        default, bool) else f"default {default}"


def model_default_text(model: type[BaseModel], key: str) -> str | None:
    """``default D``: the default ``model.key`` declares, as ``--help`` says it (None for
    a field whose default is None: the command, like the study, works it out)."""
    return _default_text(model.model_fields[key].get_default(call_default_factory=True))


def field_help(model: type[BaseModel], key: str, text: str,
               default: Any = MODEL_DEFAULT) -> str:
    """``text (RANGE, default D)``: the range and default ``model.key`` declares.

    ``default``: what to say as the default instead of the model's (a string such as
    ``"default: the map's centre"`` where the command computes it), None for nothing.
    """
    if default is MODEL_DEFAULT:
        default = model_default_text(model, key)
    tail = ", ".join(t for t in (allowed_interval(model, [key]), default) if t)
    return f"{text}{f' ({tail})' if tail else ''}"


def field_kwargs(model: type[BaseModel], key: str, text: str, metavar: str | None = None,
                 default: Any = MODEL_DEFAULT) -> dict[str, Any]:
    """The keywords of an option that fills ``model.key`` (see :func:`field_help`).

    Parameters
    ----------
    model : pydantic model class
        The model whose field the option fills.
    key : str
        The field.
    text : str
        What the option is (its unit included), without range or default.
    metavar : str, optional
        The option's metavar (one of :data:`landsight.studies.cli.options.NUMERIC_METAVARS`
        for a number).
    default : optional
        The default to state, if not the model's (see :func:`field_help`).
    """
    return {"default": None, "metavar": metavar,
            "help": field_help(model, key, text, default)}


def add_config_option(group, option: str, section: type[BaseModel], key: str, help: str,
                      metavar: str | None = None, default: Any = None,
                      **kwargs: Any) -> argparse.Action:
    """An option that fills ``section.key``: its help ends with the range and default the
    section declares, and its value stays None until given (the section's default).

    Parameters
    ----------
    group : argparse.ArgumentParser or argument group
        Where the option is added.
    option : str
        The option's name (``--resolution``).
    section : pydantic model class
        The study section (or :mod:`landsight.studies.config.options` model) it fills.
    key : str
        The field it fills.
    help : str
        What the option is, without range or default (:func:`~landsight.studies.cli.
        fields.field_kwargs`).
    metavar : str, optional
        Its metavar (a numeric one for a number, None for a choice).
    default : str, optional
        The default to say instead of the model's, where the command computes it from
        the scene as the study does (``"default: the terrain grid centre"``); None: the
        model's.
    **kwargs
        Further ``add_argument`` keywords (``choices``, ``dest``).

    Returns
    -------
    argparse.Action
        The option, with ``config_field = (section, key)``: tests/studies/
        test_cli_defaults.py checks its default and help against the model.
    """
    action = group.add_argument(option, **field_kwargs(
        section, key, help, metavar, MODEL_DEFAULT if default is None else default),
        **kwargs)
    action.config_field = (section, key)
    return action


def add_config_flag(group, option: str, section: type[BaseModel], key: str,
                    help: str) -> argparse.Action:
    """A flag that sets the boolean ``section.key`` (off, the section's default, unless
    given); ``config_field`` as for :func:`add_config_option`."""
    action = group.add_argument(option, action="store_true", help=help)
    action.config_field = (section, key)
    return action
