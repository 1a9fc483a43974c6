"""Benchmark of study loading and sweep expansion at 1e5 samples.

A study TOML with a 100 x 1000 sweep (sun elevation x altitude) is loaded
(:func:`landsight.studies.config.study_file.load_study`), expanded
(:func:`landsight.studies.experiment.sweep.expand_sweep`, a lazy
product), and its sample ids and ``study.json`` sample list are computed, as
``landsight run`` does before the first task. Time (best of ``--repeats``) and peak
Python memory (tracemalloc) of that whole step. Targets: <= 2 s and <= 200 MB. The
``max_samples`` guard refusing a 1e15-sample sweep is timed as well.

Run: ``.venv/bin/python benchmarks/bench_sweep.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

TARGET_S = 2.0
TARGET_MB = 200.0
STUDY = """schema_version = 1
name = "big"
[sweep]
"sun.elevation_deg" = {start = 1.0, stop = 90.0, num = 100}
"spacecraft.altitude_m" = {start = 50.0, stop = 5000.0, num = 1000}
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    from landsight.core.errors import InputError
    from landsight.studies.config.study import parse_study
    from landsight.studies.config.study_file import load_study
    from landsight.studies.experiment.sweep import expand_sweep

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "big.toml"
        path.write_text(STUDY)
        def step():
            study = load_study(path)
            sweep = expand_sweep(study)
            doc = [{"sample_id": sweep.sample_id(i), "index": i,
                    "overrides": sweep.overrides(i)} for i in range(len(sweep))]
            last = sweep[len(sweep) - 1]  # one sample built and validated
            assert len(doc) == 100_000 and last.config.spacecraft.altitude_m == 5000.0

        best = float("inf")
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            step()
            best = min(best, time.perf_counter() - t0)
        tracemalloc.start()  # a separate pass: tracing slows Python down
        step()
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    t0 = time.perf_counter()
    try:
        expand_sweep(parse_study({"sweep": {"sun.azimuth_deg": {"start": 0, "stop": 1e12,
                                                                "step": 1e-3}}}))
    except InputError as exc:
        refused = time.perf_counter() - t0
        print(f"1e15-sample sweep refused in {refused * 1e3:.1f} ms: {exc}")
    ok = best <= TARGET_S and peak <= TARGET_MB
    print(f"1e5 samples: load + expand + ids + study.json list {best:.3f} s, peak "
          f"{peak:.0f} MB (targets <= {TARGET_S:g} s, <= {TARGET_MB:g} MB): "
          + ("met" if ok else "NOT met"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
