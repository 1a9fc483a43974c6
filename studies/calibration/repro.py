"""Does a calibration run reproduce a shipped rule-base file? Exactly where it must.

``landsight calibrate`` writes a rule base whose header records the method, the suites,
the chosen set shapes and the scores. Scores are computed through Mitsuba renders and
ray casts, which are not bit-identical across CPUs (LLVM code generation, SIMD width):
a recall can move in its fourth decimal from one machine to the next while the fit is
the same. So the check is split:

- **exact**: the rule base itself (every set's type and breakpoints, every rule, the
  output sets: the parsed TOML), and every header line that is not a score line (the
  method, the grids, the lander, the suites and the chosen breakpoints);
- **within a tolerance**: the numbers on the header's score lines, those whose text
  starts with :data:`SCORE_LINE_PREFIX`. Two numbers ``a`` and ``b`` agree when
  ``|a - b| <= tolerance * max(1, |a|, |b|)``: absolute for rates in ``[0, 1]``,
  relative for counts (cells, sites). Their words and any ``true``/``false`` flags
  must still match exactly.

The header is compared as logical lines
(:func:`landsight.studies.calibration.rulebase_toml.wrap_header`
undone), so a score printed with one digit fewer, which re-wraps the line, still compares.
"""

from __future__ import annotations

import re
import tomllib

#: Scores reproduce to this tolerance across machines (see the module docstring).
SCORE_TOLERANCE = 2e-3
#: Header lines that carry computed scores start with this word; no other line may
#: carry a computed number.
SCORE_LINE_PREFIX = "Scores"
#: The header sentence that tells a reader the above (written by the calibrations).
REPRODUCIBILITY_NOTE = (
    f"Reproducibility: everything but the lines starting '{SCORE_LINE_PREFIX}' reproduces "
    f"exactly on any machine; their scores to {SCORE_TOLERANCE:g} (relative for counts), as "
    "renders and ray casts differ in their last digits between CPUs.")

_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def header_lines(text: str) -> list[str]:
    """The comment lines on top of a rule-base file as logical lines (continuations,
    indented by two spaces after ``# ``, joined back onto their line)."""
    out: list[str] = []
    for raw in text.splitlines():
        if not raw.startswith("#"):
            break
        body = raw[1:].removeprefix(" ")
        if body.startswith("  ") and out:
            out[-1] = f"{out[-1]} {body.strip()}"
        else:
            out.append(body.rstrip())
    return out


def _split(line: str) -> tuple[list[str], list[str]]:
    """Words (whitespace collapsed) and numbers of a line."""
    words = [" ".join(w.split()) for w in _NUMBER.split(line)]
    return words, _NUMBER.findall(line)


def _numbers_agree(a: str, b: str, tolerance: float) -> bool:
    x, y = float(a), float(b)
    return abs(x - y) <= tolerance * max(1.0, abs(x), abs(y))


def reproduction_differences(shipped: str, produced: str,
                             tolerance: float = SCORE_TOLERANCE) -> list[str]:
    """What keeps ``produced`` (a fresh calibration's text) from reproducing ``shipped``;
    an empty list when it does (module docstring: exact parts, scores within
    ``tolerance``)."""
    diffs: list[str] = []
    try:
        a, b = tomllib.loads(shipped), tomllib.loads(produced)
    except tomllib.TOMLDecodeError as e:
        return [f"not a rule-base TOML file: {e}"]
    for key in sorted(set(a) | set(b)):
        if a.get(key) != b.get(key):
            diffs.append(f"rule base differs at '{key}': shipped {a.get(key)!r}, "
                         f"produced {b.get(key)!r}")
    ha, hb = header_lines(shipped), header_lines(produced)
    if len(ha) != len(hb):
        diffs.append(f"header has {len(hb)} lines, the shipped file {len(ha)}")
    for la, lb in zip(ha, hb, strict=False):
        wa, na = _split(la)
        wb, nb = _split(lb)
        score_line = la.startswith(SCORE_LINE_PREFIX)
        if wa != wb or len(na) != len(nb):
            diffs.append(f"header line differs: shipped '{la}', produced '{lb}'")
        elif score_line:
            bad = [(x, y) for x, y in zip(na, nb, strict=True)
                   if not _numbers_agree(x, y, tolerance)]
            if bad:
                diffs.append(f"scores differ beyond {tolerance:g} on '{la[:40]}...': "
                             + ", ".join(f"{x} vs {y}" for x, y in bad[:5]))
        elif na != nb:
            diffs.append(f"header line differs: shipped '{la}', produced '{lb}'")
    return diffs
