"""The reproduction check of calibrated rule files: exact where it must be, scores within
a tolerance (the shipped files' scores come through renders that differ across CPUs)."""

from __future__ import annotations

import re

import pytest

from landsight.hazard.rulebases import rule_base_path
from landsight.studies.calibration.repro import (
    SCORE_LINE_PREFIX,
    SCORE_TOLERANCE,
    header_lines,
    reproduction_differences,
)
from landsight.studies.calibration.rulebase_toml import wrap_header

SHIPPED = ("table1", "camera")


def _score_line_index(text: str) -> int:
    return next(i for i, h in enumerate(header_lines(text)) if h.startswith(SCORE_LINE_PREFIX))


def _perturb_first_score(text: str, delta: float) -> tuple[str, str, str]:
    """``text`` with the first 4-decimal number of its first score line moved by
    ``delta``, re-wrapped as the calibration would write it; and the old and new number."""
    lines = text.splitlines(keepends=True)
    n_header = next(i for i, raw in enumerate(lines) if not raw.startswith("#"))
    logical = header_lines(text)
    i = _score_line_index(text)
    m = re.search(r"\d\.\d{4}\b", logical[i])
    old = m.group(0)
    new = f"{float(old) + delta:.4f}".rstrip("0")
    logical[i] = logical[i][:m.start()] + new + logical[i][m.end():]
    header = "".join(f"# {h}".rstrip() + "\n" for h in wrap_header(logical))
    return header + "".join(lines[n_header:]), old, new


@pytest.mark.parametrize("name", SHIPPED)
def test_a_file_reproduces_itself(name):
    text = rule_base_path(name).read_text()
    assert reproduction_differences(text, text) == []


@pytest.mark.parametrize("name", SHIPPED)
def test_a_score_moved_in_its_fourth_decimal_still_reproduces(name):
    text = rule_base_path(name).read_text()
    moved, old, new = _perturb_first_score(text, -1e-4)
    assert moved != text and old != new
    assert reproduction_differences(text, moved) == []


@pytest.mark.parametrize("name", SHIPPED)
def test_a_score_moved_beyond_the_tolerance_does_not(name):
    text = rule_base_path(name).read_text()
    moved, _, _ = _perturb_first_score(text, -3 * SCORE_TOLERANCE)
    diffs = reproduction_differences(text, moved)
    assert len(diffs) == 1 and "scores differ beyond" in diffs[0]


@pytest.mark.parametrize("name", SHIPPED)
def test_a_moved_breakpoint_does_not_reproduce(name):
    text = rule_base_path(name).read_text()
    body_start = text.index('\n[inputs.')
    m = re.search(r"points = \[([0-9.]+)", text[body_start:])
    start = body_start + m.start(1)
    value = m.group(1)
    moved = text[:start] + f"{float(value) + 1e-4:g}" + text[start + len(value):]
    diffs = reproduction_differences(text, moved)
    assert diffs and "rule base differs at 'inputs'" in diffs[0]


def test_method_lines_compare_exactly():
    text = rule_base_path("table1").read_text()
    # a method number (a seed of the suite) is not a score: no tolerance
    moved = text.replace("seeds 11, 12", "seeds 11, 13", 1)
    assert moved != text
    assert any("header line differs" in d for d in reproduction_differences(text, moved))
    # a flag on a score line must match exactly too
    flipped = text.replace("true", "false", 1)
    assert flipped != text and reproduction_differences(text, flipped)


def test_counts_on_score_lines_are_relative():
    base = "# Scores, x: {\"cells\": 13312, \"recall\": 0.5}\nname = \"x\"\n"
    assert reproduction_differences(base, base.replace("13312", "13320")) == []
    assert reproduction_differences(base, base.replace("13312", "13400"))
    assert reproduction_differences(base, base.replace("0.5}", "0.503}"))


def test_header_lines_undo_the_wrapping():
    long = "Scores, y: " + ", ".join(f"{k / 7:.4f}" for k in range(40))
    wrapped = "".join(f"# {h}\n" for h in wrap_header([long, "", "short"]))
    assert header_lines(wrapped + "name = 1\n") == [long, "", "short"]
