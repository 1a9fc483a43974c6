"""Rule files: TOML data shipped in a package folder, named by file stem or given by path.

landsight ships three kinds of TOML data, each in its own package folder: the terrain
rule bases (``landsight.hazard.rules``), the certainty rules (``landsight.fusion.rules``)
and the lander presets (``landsight.hazard.landers``). A :class:`RuleFolder` names one
such folder (as a package resource, so that this module imports none of the packages
that use it) and the kind of data it holds; :meth:`RuleFolder.load` resolves a name or a
path, reads and parses the file once per file version (one cache for every folder) and
returns a :class:`RuleFile`: the parsed document and the SHA-256 digest of its bytes.
Building rule bases or lander specs from the document is the callers' business.

Name or path: ``name_or_path`` is a path when it ends in ``.toml``, has a folder part or
is an existing file; otherwise it is the stem of a shipped file (``"table1"`` for
``table1.toml``).
"""

from __future__ import annotations

import copy
import hashlib
import importlib.resources
import os
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from landsight.core.errors import InputError

#: Suffix of a rule file.
SUFFIX = ".toml"


@dataclass(frozen=True)
class RuleFile:
    """One parsed rule file.

    Attributes
    ----------
    name : str
        The file's stem (``"camera"`` for ``.../camera.toml``).
    path : Path
        The resolved file.
    digest : str
        SHA-256 of the file's bytes, hex.
    data : dict
        The parsed TOML document (the caller's own copy).
    """

    name: str
    path: Path
    digest: str
    data: dict = field(compare=False, repr=False)


@dataclass(frozen=True)
class RuleFolder:
    """A package folder of shipped TOML files of one kind.

    Parameters
    ----------
    package : str
        Dotted name of the package holding the files (``"landsight.hazard.rules"``).
    kind : str
        What one file is, for messages and listings (``"terrain rule base"``).
    field : str
        The field :class:`landsight.core.errors.InputError` names for a bad name or file.
    """

    package: str
    kind: str
    field: str

    @property
    def path(self) -> Path:
        """The folder of the shipped files."""
        return Path(importlib.resources.files(self.package))

    def names(self) -> list[str]:
        """Stems of the shipped files, sorted."""
        return sorted(p.stem for p in self.path.glob(f"*{SUFFIX}"))

    def label(self, name: str) -> str:
        """``"<kind> '<name>'"``, how messages name one file of this folder."""
        return f"{self.kind} {name!r}"

    def resolve(self, name_or_path: str | os.PathLike) -> Path:
        """The file of a shipped name, or the path given (see the module docstring).

        Raises
        ------
        InputError
            Naming :attr:`field`: a name that is not shipped (listing the shipped
            ones), or a path that is not a file.
        """
        p = Path(name_or_path)
        if p.suffix == SUFFIX or len(p.parts) > 1 or p.is_file():
            if not p.is_file():
                raise InputError(self.field, f"{self.kind} file {p} does not exist")
            return p
        shipped = self.path / f"{p.name}{SUFFIX}"
        if not shipped.is_file():
            raise InputError(self.field, f"no {self.label(str(name_or_path))} (shipped: "
                                         f"{', '.join(self.names())}; or give a {SUFFIX} path)")
        return shipped

    def load(self, name_or_path: str | os.PathLike) -> RuleFile:
        """Resolve, read and parse a rule file (parsed once per file version).

        Raises
        ------
        InputError
            As :meth:`resolve`, or a file that is not UTF-8 TOML.
        """
        p = self.resolve(name_or_path).resolve()
        st = p.stat()
        try:
            digest, data = _parse(str(p), st.st_mtime_ns, st.st_size)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise InputError(self.field, f"{self.kind} file {p} is not valid TOML "
                                         f"({exc})") from None
        return RuleFile(name=p.stem, path=p, digest=digest, data=copy.deepcopy(data))


@lru_cache(maxsize=128)
def _parse(path: str, mtime_ns: int, size: int) -> tuple[str, dict]:
    """Digest and document of a file version (the key's time and size name the version;
    the cached document is never handed out, only copies)."""
    raw = Path(path).read_bytes()
    return hashlib.sha256(raw).hexdigest(), tomllib.loads(raw.decode("utf-8"))
