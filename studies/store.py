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


def atomic_write_json(path: str | os.PathLike, obj) -> Path:
    return atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=True, default=str)
                                     + "\n").encode())


def read_json(path: str | os.PathLike):
    return json.loads(Path(path).read_text())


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
            try:
                other = read_json(f).get("config_hash")
            except (json.JSONDecodeError, OSError):
                other = "<unreadable>"
            if other != config_hash:
                raise InputError("--out", f"{self.root} holds a different study (config hash "
                                          f"{other}, this study {config_hash}); choose another "
                                          "folder")
        elif self.root.is_dir() and any(p.name != LOCK_FILE for p in self.root.iterdir()):
            raise InputError("--out", f"{self.root} is not empty and holds no study; choose an "
                                      "empty or new folder")

    def remove_other_study(self, config_hash: str) -> bool:
        """Delete another landsight study from the folder, and nothing else.

        The folder is deleted only when its ``study.json`` is a landsight study document
        with another config hash and every entry is one that study wrote: ``study.json``,
        ``manifest.csv``, ``DATASET.md``, ``report.html``, ``report/`` (figures),
        ``paired_*.json`` (``landsight compare``), our temporary files, and ``samples/``
        holding only the sample folders its ``study.json`` lists. This study, an empty
        folder or a folder without ``study.json`` is left alone (False); anything else in
        it is refused.

        Raises
        ------
        InputError
            ``--out`` holds files that are not the other study's (they are named), or a
            ``study.json`` that is not a landsight study document.
        """
        import shutil

        from landsight.core.errors import InputError

        f = self.root / STUDY_FILE
        if not (self.root.is_dir() and f.is_file()):
            return False
        try:
            doc = read_json(f)
        except (json.JSONDecodeError, OSError, UnicodeDecodeError):
            doc = None
        if not isinstance(doc, dict) or not isinstance(doc.get("config_hash"), str):
            raise InputError("--out", f"{f} is not a landsight study document: refusing to "
                                      "delete the folder")
        if doc["config_hash"] == config_hash:
            return False
        foreign = self._foreign_entries(doc)
        if foreign:
            shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
            raise InputError("--out", f"{self.root} holds files that are not the other "
                                      f"study's ({shown}): refusing to delete it; move them "
                                      "or choose another --out")
        shutil.rmtree(self.root)
        return True

    def _foreign_entries(self, doc: dict) -> list[str]:
        """Entries of the folder that the study of ``doc`` did not write (relative paths)."""
        own_files = {STUDY_FILE, MANIFEST_FILE, "DATASET.md", "report.html", LOCK_FILE}
        samples = {str(s.get("sample_id")) for s in doc.get("samples", []) if isinstance(s, dict)}
        samples |= {str(s) for s in doc.get("samples", []) if isinstance(s, str)}
        out = []
        for p in sorted(self.root.iterdir()):
            name = p.name
            if name.startswith(".") and ".tmp" in name:
                continue
            if p.is_file() and (name in own_files or (name.startswith("paired_")
                                                       and name.endswith(".json"))):
                continue  # paired_<key>.json: written by landsight compare
            if p.is_dir() and name == "report" and all(
                    q.is_file() and q.suffix in (".png", ".csv", ".html") for q in p.iterdir()):
                continue
            if p.is_dir() and name == "samples":
                out += [f"samples/{q.name}" for q in sorted(p.iterdir())
                        if not (q.is_dir() and q.name in samples)
                        and not (q.name.startswith(".") and ".tmp" in q.name)]
                continue
            out.append(name)
        return out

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

    def __init__(self, root: str | os.PathLike, wait: bool = False, poll_s: float = 2.0) -> None:
        self.path = Path(root) / LOCK_FILE
        self.wait = wait
        self.poll_s = poll_s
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
                if not self.wait:
                    raise InputError("--out", f"another landsight run (PID {other.get('pid')} "
                                              f"on {other.get('host')}) is writing "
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
