"""The on-disk layout of a study's output folder, with atomic writes.

Layout (``OUT`` is the ``--out`` folder)::

    OUT/study.json                 config, its hash, provenance (written first)
    OUT/samples/<sample_id>/       one folder per sample: EXR/PNG/GeoTIFF products
    OUT/samples/<sample_id>/record.json   written LAST: the sample is finished
    OUT/samples/<sample_id>/failed.json   the error, when the sample raised
    OUT/manifest.csv               one row per finished sample (parameters + metrics)
    OUT/DATASET.md                 the layout and channel names, for users of the data

Every file is written to a temporary name in the same folder and renamed, so an
interrupted study never leaves a half-written file under its final name, and a
rerun can trust ``record.json``: a sample with it is finished and is skipped.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from landsight.core.atomic import atomic_write_bytes
from landsight.core.errors import InputError

STUDY_FILE = "study.json"
RECORD_FILE = "record.json"
FAILED_FILE = "failed.json"
MANIFEST_FILE = "manifest.csv"
LOCK_FILE = ".landsight.lock"
#: In a folder that landsight writes whole (``report/``), the files it wrote (a JSON list).
OWNED_FILES = ".landsight-files.json"


def atomic_write_json(path: str | os.PathLike, obj) -> Path:
    return atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=True, default=str)
                                     + "\n").encode())


def read_json(path: str | os.PathLike):
    return json.loads(Path(path).read_text())


def _is_temporary(name: str) -> bool:
    """A temporary file of an atomic write (``.<name>.tmp...``)."""
    return name.startswith(".") and ".tmp" in name


def _read_list(path: Path) -> set[str] | None:
    """The names of a JSON list file; None where there is none or it is unreadable."""
    try:
        names = read_json(path)
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        return None
    return {str(n) for n in names} if isinstance(names, list) else None


def _sample_files(sdir: Path) -> set[str] | None:
    """The files a sample wrote, as its ``record.json`` or ``failed.json`` lists them
    (relative to its folder, themselves included); None where neither lists any."""
    for name in (RECORD_FILE, FAILED_FILE):
        try:
            doc = read_json(sdir / name)
        except (OSError, json.JSONDecodeError, UnicodeDecodeError):
            continue
        if isinstance(doc, dict) and isinstance(doc.get("files"), list):
            return {str(n) for n in doc["files"]} | {RECORD_FILE, FAILED_FILE}
    return None


def files_written(folder: str | os.PathLike) -> list[str]:
    """Every file under ``folder`` (relative POSIX paths, sorted), temporary files of
    atomic writes left out: what a sample or the report records as its own."""
    folder = Path(folder)
    return sorted(q.relative_to(folder).as_posix() for q in folder.rglob("*")
                  if q.is_file() and not _is_temporary(q.name))


def record_owned_files(folder: str | os.PathLike, names) -> Path:
    """Add ``names`` (relative to ``folder``) to the folder's :data:`OWNED_FILES` list."""
    folder = Path(folder)
    listed = _read_list(folder / OWNED_FILES) or set()
    return atomic_write_bytes(folder / OWNED_FILES, (json.dumps(
        sorted(listed | {str(n) for n in names} | {OWNED_FILES}), indent=1) + "\n").encode())


class StudyStore:
    """An output folder bound to one study (by config hash)."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)

    @property
    def samples_dir(self) -> Path:
        return self.root / "samples"

    def sample_dir(self, sample_id: str) -> Path:
        if not sample_id or "/" in sample_id or sample_id.startswith("."):
            raise InputError("sample_id", f"not a safe file name: {sample_id!r}")
        return self.samples_dir / sample_id

    def check_compatible(self, config_hash: str) -> None:
        """Refuse a folder that holds another study (another config hash)."""
        f = self.root / STUDY_FILE
        if self.root.exists() and not self.root.is_dir():
            raise InputError("--out", f"{self.root} exists and is not a folder")
        if f.is_file():
            other = self.study_document()["config_hash"]
            if other != config_hash:
                raise InputError("--out", f"{self.root} holds a different study (config hash "
                                          f"{other}, this study {config_hash}); choose another "
                                          "folder")
        elif self.root.is_dir() and any(p.name != LOCK_FILE for p in self.root.iterdir()):
            raise InputError("--out", f"{self.root} is not empty and holds no study; choose an "
                                      "empty or new folder")

    def remove_other_study(self, config_hash: str) -> bool:
        """Delete another landsight study's files from the folder, and nothing else.

        Only files that the other study's own records list are deleted: ``study.json``,
        ``manifest.csv``, ``DATASET.md``, ``report.html``, ``paired_*.json`` (``landsight
        compare``), the files ``report/`` lists as the report's (:data:`OWNED_FILES`),
        and in each sample folder that ``study.json`` lists, the files its
        ``record.json`` (or ``failed.json``) lists. Anything else - a user's notes in a
        sample folder, an extra figure in ``report/``, a folder of an older landsight
        that kept no file list - refuses the whole deletion, naming what is there; then
        nothing is deleted. The folder itself and the run's lock stay. This study, an
        empty folder or a folder without ``study.json`` is left alone (False).

        Call it holding the folder's :class:`StudyLock`: a live run's folder is never
        touched.

        Raises
        ------
        InputError
            ``--out`` holds files that are not the other study's (they are named), or a
            ``study.json`` that is not a landsight study document.
        """
        f = self.root / STUDY_FILE
        if not (self.root.is_dir() and f.is_file()):
            return False
        doc = self.study_document()
        if doc["config_hash"] == config_hash:
            return False
        own, foreign = self._owned_and_foreign(doc)
        if foreign:
            shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
            raise InputError("--out", f"{self.root} holds files that are not the other "
                                      f"study's ({shown}): refusing to delete it; move them "
                                      "or choose another --out")
        for p in sorted(own, key=lambda q: len(q.parts), reverse=True):
            if p.is_dir():
                p.rmdir()  # emptied above: its files come first (deeper paths)
            else:
                p.unlink(missing_ok=True)
        return True

    def study_document(self) -> dict:
        """``study.json`` as a dict, checked to be a landsight study document.

        Raises
        ------
        InputError
            It is missing, not JSON, or not a study document (no ``config_hash``).
        """
        f = self.root / STUDY_FILE
        try:
            doc = read_json(f)
        except (json.JSONDecodeError, OSError, UnicodeDecodeError):
            doc = None
        if not isinstance(doc, dict) or not isinstance(doc.get("config_hash"), str):
            raise InputError("--out", f"{f} is not a landsight study document: refusing to "
                                      "use or delete the folder")
        return doc

    def _owned_and_foreign(self, doc: dict) -> tuple[list[Path], list[str]]:
        """The paths the study of ``doc`` wrote (files and the folders holding only
        them), and the entries it did not write (relative paths, for the message)."""
        own: list[Path] = []
        foreign: list[str] = []
        own_files = {STUDY_FILE, MANIFEST_FILE, "DATASET.md", "report.html"}
        samples = {str(s.get("sample_id")) for s in doc.get("samples", []) if isinstance(s, dict)}
        for p in sorted(self.root.iterdir()):
            name = p.name
            if name == LOCK_FILE:
                continue  # the run holding the folder: kept
            if _is_temporary(name) or (p.is_file() and (
                    name in own_files or (name.startswith("paired_") and name.endswith(".json")))):
                own.append(p)
            elif p.is_dir() and name == "report":
                self._listed_folder(p, _read_list(p / OWNED_FILES), own, foreign)
            elif p.is_dir() and name == "samples":
                for q in sorted(p.iterdir()):
                    if q.is_dir() and q.name in samples:
                        self._listed_folder(q, _sample_files(q), own, foreign)
                    elif _is_temporary(q.name):
                        own.append(q)
                    else:
                        foreign.append(f"samples/{q.name}")
                own.append(p)
            else:
                foreign.append(name)
        return own, foreign

    def _listed_folder(self, folder: Path, listed: set[str] | None, own: list[Path],
                       foreign: list[str]) -> None:
        """Sort the files under ``folder`` into ``own`` (named in ``listed``, relative to
        the folder) and ``foreign``; ``listed`` None (no list kept) makes all foreign."""
        rel = folder.relative_to(self.root).as_posix()
        for q in sorted(folder.rglob("*")):
            name = q.relative_to(folder).as_posix()
            if q.is_dir():
                own.append(q)  # removed only once empty: its files are sorted below
            elif _is_temporary(q.name) or (listed is not None and name in listed):
                own.append(q)
            else:
                foreign.append(f"{rel}/{name}" + ("" if listed is not None
                                                  else " (no file list: older landsight)"))
        own.append(folder)

    def initialise(self, study_doc: dict) -> None:
        self.root.mkdir(parents=True, exist_ok=True)
        self.samples_dir.mkdir(exist_ok=True)
        if not (self.root / STUDY_FILE).is_file():
            atomic_write_json(self.root / STUDY_FILE, study_doc)

    def is_finished(self, sample_id: str) -> bool:
        return (self.sample_dir(sample_id) / RECORD_FILE).is_file()

    def records(self) -> list[dict]:
        """Records of every finished sample, in sample-id order."""
        out = []
        if not self.samples_dir.is_dir():
            return out
        for d in sorted(self.samples_dir.iterdir()):
            f = d / RECORD_FILE
            if f.is_file():
                out.append(read_json(f))
        return out

    def failures(self) -> list[dict]:
        out = []
        if not self.samples_dir.is_dir():
            return out
        for d in sorted(self.samples_dir.iterdir()):
            if (d / FAILED_FILE).is_file() and not (d / RECORD_FILE).is_file():
                out.append(read_json(d / FAILED_FILE))
        return out


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


class StudyLock:
    """One ``landsight run`` at a time per output folder (``OUT/.landsight.lock``).

    The lock file holds the owner's PID and host. A lock whose PID is dead on this host
    is stale and taken over; any other refuses with :class:`InputError` naming the
    owner, or with ``wait`` polls until it is free.
    """

    def __init__(self, root: str | os.PathLike, wait: bool = False, poll_s: float = 2.0,
                 replacing: bool = False) -> None:
        self.path = Path(root) / LOCK_FILE
        self.wait = wait
        self.poll_s = poll_s
        self.replacing = replacing
        self.owner = {"pid": os.getpid(), "host": _host()}

    def __enter__(self) -> StudyLock:
        import time

        while True:
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                other = self._read()
                if other is None or (other.get("host") == self.owner["host"]
                                     and not _pid_alive(int(other.get("pid", -1)))):
                    self.path.unlink(missing_ok=True)  # stale: its run died
                    continue
                who = f"PID {other.get('pid')} on {other.get('host')}"
                if self.replacing:
                    raise InputError("--replace", f"another landsight run ({who}) is writing "
                                                  f"{self.path.parent}: a live run's folder is "
                                                  "never deleted; let it finish or choose "
                                                  "another --out") from None
                if not self.wait:
                    raise InputError("--out", f"another landsight run ({who}) is writing "
                                              f"{self.path.parent}; wait for it (--wait) or "
                                              "choose another --out") from None
                time.sleep(self.poll_s)
                continue
            with os.fdopen(fd, "w") as f:
                json.dump(self.owner, f)
            return self

    def __exit__(self, *exc) -> None:
        if self._read() == self.owner:
            self.path.unlink(missing_ok=True)

    def _read(self) -> dict | None:
        try:
            d = json.loads(self.path.read_text())
        except (OSError, json.JSONDecodeError, UnicodeDecodeError):
            return None
        return d if isinstance(d, dict) and "pid" in d else None


def _host() -> str:
    import socket

    return socket.gethostname()
