"""A package's public API, loaded on first use (PEP 562), as scikit-image's lazy_loader.

A package ``__init__`` names what it exports and the module that defines each name;
nothing is imported until a name is first read, so importing a package (or one of its
modules) does not load its siblings, and the API page and ``__all__`` stay one list.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping


def attach(package: str, exports: Mapping[str, str]
           ) -> tuple[Callable[[str], object], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` of ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping
        Public name -> the module of ``package`` that defines it (``"study"`` for
        ``package.study``).

    Examples
    --------
    >>> __getattr__, __dir__, __all__ = attach(__name__, {"StudyConfig": "study"})  # doctest: +SKIP
    """
    import importlib.util

    names = sorted(exports)
    # an export named as a submodule would be shadowed by it once the submodule is imported
    clash = [n for n in names if importlib.util.find_spec(f"{package}.{n}") is not None]
    if clash:
        raise ImportError(f"{package} exports {clash}, which are also its submodules")

    def __getattr__(name: str) -> object:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{exports[name]}"), name)

    def __dir__() -> list[str]:
        return list(names)

    return __getattr__, __dir__, names
