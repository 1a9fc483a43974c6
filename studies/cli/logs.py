"""Diagnostics of the command line through :mod:`logging`: ``-v``/``-q`` and one line each.

Results (what a command wrote, its JSON summary) go to stdout with ``print``; everything
else - warnings, progress notes, the details ``-v`` asks for - goes through the
``landsight`` logger to stderr as ``landsight <command>: <level>: <message>``, one line
each (as the errors: ``landsight <command>: error: ...``).
Python warnings raised below the CLI (:func:`warnings.warn` in the library, e.g. a DEM
value beyond any planet's relief) are routed to the same logger, so ``-q`` silences them
too and they never print the source line that raised them.

===========  ====================================================================
verbosity    shown
===========  ====================================================================
``-q``       errors only (no warnings, no progress bars)
(default)    warnings and progress bars
``-v``       also info: the chosen Mitsuba variant, inferred body, DEM windows...
``-vv``      also debug, and the logs of Dask's scheduler and workers
===========  ====================================================================
"""

from __future__ import annotations

import contextlib
import logging
import sys
import warnings

#: The package's logger; modules log to ``logging.getLogger(__name__)`` below it.
LOGGER = "landsight"


class _OneLine(logging.Formatter):
    def __init__(self, prefix: str) -> None:
        super().__init__()
        self.prefix = prefix

    def format(self, record: logging.LogRecord) -> str:
        message = record.getMessage().removeprefix("landsight: ")
        text = f"{self.prefix}: {record.levelname.lower()}: {message}"
        return " ".join(text.split("\n"))


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    logging.getLogger(LOGGER).warning("%s", message)


def level_of(verbosity: int) -> int:
    """``-q`` is -1, the default 0, ``-v`` 1, ``-vv`` 2."""
    return {-1: logging.ERROR, 0: logging.WARNING, 1: logging.INFO}.get(
        verbosity, logging.DEBUG if verbosity > 1 else logging.ERROR)


@contextlib.contextmanager
def session(verbosity: int = 0, command: str | None = None):
    """:func:`configure` for the duration of one command; Python's warning display is
    restored afterwards (a program or test calling :func:`landsight.studies.cli.main`
    keeps its own)."""
    shown = warnings.showwarning
    try:
        configure(verbosity, command)
        yield logging.getLogger(LOGGER)
    finally:
        warnings.showwarning = shown


def configure(verbosity: int = 0, command: str | None = None) -> None:
    """Set the ``landsight`` logger's level and one-line stderr handler (idempotent); its
    lines start ``landsight <command>: `` as the CLI's errors do."""
    logger = logging.getLogger(LOGGER)
    logger.setLevel(level_of(verbosity))
    for h in list(logger.handlers):
        if getattr(h, "_landsight", False):
            logger.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler._landsight = True  # type: ignore[attr-defined]
    handler.setFormatter(_OneLine(f"landsight {command}" if command else "landsight"))
    logger.addHandler(handler)
    logger.propagate = False
    warnings.showwarning = _show_warning
    logging.getLogger("distributed").setLevel(logging.DEBUG if verbosity > 1
                                              else logging.ERROR)


def progress_enabled() -> bool:
    """Progress bars show at the default verbosity and above, on a terminal."""
    return logging.getLogger(LOGGER).isEnabledFor(logging.WARNING) and sys.stderr.isatty()


def get_logger(name: str = LOGGER) -> logging.Logger:
    """The logger of a module (``name`` under ``landsight``)."""
    return logging.getLogger(name if name.startswith(LOGGER) else f"{LOGGER}.{name}")
