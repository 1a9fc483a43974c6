"""The project's markdown documentation: every relative link and anchor resolves."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _checker():
    spec = importlib.util.spec_from_file_location("check_links", ROOT / "docs" / "check_links.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_markdown_link_resolves():
    check = _checker()
    files = check.markdown_files()
    assert len(files) >= 10 and ROOT / "docs" / "method.md" in files
    problems = [p for md in files for p in check.broken_links(md)]
    assert not problems, problems


def test_a_broken_link_and_a_broken_anchor_are_reported(tmp_path, monkeypatch):
    check = _checker()
    monkeypatch.setattr(check, "ROOT", tmp_path)
    (tmp_path / "a.md").write_text("# Title\n\nSee [b](b.md), [c](c.md#nowhere), "
                                   "[self](#title) and `[code](x.md)`.\n")
    (tmp_path / "c.md").write_text("# Somewhere else\n")
    problems = check.broken_links(tmp_path / "a.md")
    assert problems == ["a.md: b.md: no such file", "a.md: c.md#nowhere: no heading #nowhere"]
