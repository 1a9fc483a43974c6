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

from scenes.atomic import atomic_write_bytes
from scenes.errors import InputError

STUDY_FILE = "study.json"
RECORD_FILE = "record.json"
FAILED_FILE = "failed.json"
MANIFEST_FILE = "manifest.csv"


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
        elif self.root.is_dir() and any(self.root.iterdir()):
            raise InputError("--out", f"{self.root} is not empty and holds no study; choose an "
                                      "empty or new folder")

    def remove_other_study(self, config_hash: str) -> bool:
        """Delete the folder when it holds a landsight study with another config hash
        (``study.json`` present); anything else - this study, an empty folder, a folder
        that is no study - is left alone. Returns True when it deleted."""
        import shutil

        f = self.root / STUDY_FILE
        if not (self.root.is_dir() and f.is_file()):
            return False
        try:
            other = read_json(f).get("config_hash")
        except (json.JSONDecodeError, OSError):
            other = None
        if other == config_hash:
            return False
        shutil.rmtree(self.root)
        return True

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
