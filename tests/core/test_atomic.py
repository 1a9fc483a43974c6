"""Atomic writes: all or nothing under the final name, nothing left behind on failure."""

import os
import stat

import pytest

from landsight.core.atomic import atomic_path, atomic_write_bytes


def test_write_then_replace(tmp_path):
    f = tmp_path / "a.bin"
    atomic_write_bytes(f, b"one")
    atomic_write_bytes(f, b"two")
    assert f.read_bytes() == b"two"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin"]
    # the permissions of a plain open() under the current umask, not mkstemp's 0600
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~mask


def test_failure_leaves_old_content_and_no_temp(tmp_path):
    f = tmp_path / "b.bin"
    f.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_path(f) as tmp:
        with open(tmp, "wb") as out:
            out.write(b"half")
        raise RuntimeError("interrupted")
    assert f.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.bin"]
