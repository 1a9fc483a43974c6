"""Benchmark of the lander-contact truth (:mod:`landsight.hazard.contact`) against its brute force.

The issue's case: a 1024 x 1024 DEM at 0.1 m, the 3.4 m plate on four 0.5 m pads, 16
headings. Two procedural terrains (hilly ``default`` and the ``rockfield``), each timed
as the best of ``--repeats`` calls after one untimed call (the first call in a process
compiles the kernel, or loads it from numba's cache). Target: <= 2 s per terrain on the
2-core machine.

The brute force (``tests/hazard/contact_reference.py``: plain Python loops over cells,
headings, pads and plate cells) evaluates ``--brute-cells`` cells of the same terrain;
its time per cell against the vectorised time per cell is the speed-up (target >= 100x).
The bench checks on those cells that both agree to 1e-9.

Run: ``.venv/bin/python benchmarks/bench_truth.py [--repeats N] [--brute-cells N]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

TARGET_S = 2.0
TARGET_SPEEDUP = 100.0


def _reference_contact():
    """The brute-force contact reference of the tests (a file, not an installed module)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "tests" / "hazard" / "contact_reference.py"
    spec = importlib.util.spec_from_file_location("contact_reference", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.reference_contact


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--brute-cells", type=int, default=4, help="cells per side brute-forced")
    args = ap.parse_args()

    from landsight.hazard.contact import lander_contact
    from landsight.hazard.lander import load_lander
    from landsight.hazard.truth import surface_with_rock_peaks
    from landsight.scenes.procedural import generate
    reference_contact = _reference_contact()

    lander = load_lander("hda-reference", yaw_samples=16)
    s = 0.1
    print(f"lander: {lander.describe()}; DEM 1024 x 1024 at {s} m")
    print(f"{'terrain':<10} {'safe':>6} {'best s':>8} {'Mcells/s':>9} {'brute ms/cell':>14} "
          f"{'speed-up':>9}")
    ok = True
    for kind in ("default", "rockfield"):
        z = surface_with_rock_peaks(generate(kind, seed=1, size_cells=1024, cell_size_m=s))
        m = lander_contact(z, s, lander)  # untimed: compile or load the kernel
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            m = lander_contact(z, s, lander)
            times.append(time.perf_counter() - t0)
        best = min(times)
        per_cell_fast = best / z.size
        # brute force on a crop: the interior cells whose whole plate lies in it
        margin = m.geometry.margin_cells
        n = args.brute_cells
        r0 = c0 = 500
        crop = z[r0 - margin:r0 + n + margin, c0 - margin:c0 + n + margin]
        t0 = time.perf_counter()
        tilt, prot, unk = reference_contact(crop, s, lander)
        brute = time.perf_counter() - t0
        inner = ~unk
        assert inner.sum() == n * n, inner.sum()
        fast_tilt = m.tilt_deg[r0 - margin:r0 + n + margin, c0 - margin:c0 + n + margin]
        fast_prot = m.protrusion_m[r0 - margin:r0 + n + margin, c0 - margin:c0 + n + margin]
        agree = (np.abs(fast_tilt[inner] - tilt[inner]).max() <= 1e-9
                 and np.abs(fast_prot[inner] - prot[inner]).max() <= 1e-9)
        per_cell_brute = brute / (n * n)
        speedup = per_cell_brute / per_cell_fast
        known = ~m.unknown
        print(f"{kind:<10} {m.safe[known].mean():>6.1%} {best:>8.3f} "
              f"{z.size / best / 1e6:>9.2f} {per_cell_brute * 1e3:>14.1f} {speedup:>8.0f}x"
              + ("" if agree else "  MISMATCH against the brute force"))
        ok &= agree and best <= TARGET_S and speedup >= TARGET_SPEEDUP
    print(f"targets: <= {TARGET_S:g} s per 1024^2 DEM, >= {TARGET_SPEEDUP:g}x the brute force: "
          + ("met" if ok else "NOT met"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
