"""Benchmark of hazard/: fuzzy inference, plane fit, camera roughness (issue 3).

Everything is measured side by side in this one process:

1. Table I inference on a 1024^2 map versus scikit-fuzzy's control API on a
   20,000-cell sample of the same inputs (universes: slope 0.01 deg, roughness
   0.001 m, hazard 0.1 gray level): cells/s of both, the ratio (target >= 1000x) and
   the largest disagreement on the sample.
2. Slope and roughness on a 4096^2 DEM, 4 m window at 0.5 m cells (target <= 2 s),
   and the ratio to a per-window ``numpy.linalg.lstsq`` fit measured on 256^2
   (target >= 100x, per cell).
3. Camera roughness (paper eq. 1) on 1024^2, 9 x 9 window (target <= 50 ms).

Run: ``.venv/bin/python benchmarks/bench_hazard.py [--skfuzzy-cells N]``.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from landsight.hazard.image_roughness import intensity_std  # noqa: E402
from landsight.hazard.rulebases import load_rule_base  # noqa: E402
from landsight.hazard.terrain_features import terrain_features  # noqa: E402


def _best(fn, repeat=3):
    best = np.inf
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _skfuzzy(rb, slope, rough):
    from skfuzzy import control as ctrl

    steps = {"slope_deg": 0.01, "roughness_m": 0.001}
    ants = {}
    for v in rb.inputs:
        hi = 90.0 if v.name == "slope_deg" else 2.0  # roughness universe cut to 2 m
        u = np.round(np.arange(0.0, hi + 0.5 * steps[v.name], steps[v.name]), 6)
        ants[v.name] = ctrl.Antecedent(u, v.name)
        for k, m in v.sets.items():
            ants[v.name][k] = m(u)
    u = np.round(np.arange(0.0, 255.05, 0.1), 6)
    out = ctrl.Consequent(u, "hazard")
    for k, m in rb.output.sets.items():
        out[k] = m(u)
    rules = []
    for r in rb.rules:
        ante = None
        for var, s in r.antecedents.items():
            ante = ants[var][s] if ante is None else ante & ants[var][s]
        rules.append(ctrl.Rule(ante, out[r.consequent]))
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
    sim.input["slope_deg"] = slope
    sim.input["roughness_m"] = rough
    sim.compute()
    return np.asarray(sim.output["hazard"])


def bench_inference(n_sk: int) -> None:
    rb = load_rule_base("table1")
    rng = np.random.default_rng(0)
    shape = (1024, 1024)
    slope = np.round(rng.uniform(0.0, 20.0, shape), 2)
    rough = np.round(rng.uniform(0.0, 0.7, shape), 3)
    t_ours, res = _best(lambda: rb.infer({"slope_deg": slope, "roughness_m": rough},
                                         keep_strengths=False), repeat=2)
    idx = rng.choice(slope.size, n_sk, replace=False)
    s_sub, r_sub = slope.ravel()[idx], rough.ravel()[idx]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        t = time.perf_counter()
        ref = _skfuzzy(rb, s_sub, r_sub)
        t_sk = time.perf_counter() - t
    ours_cps = slope.size / t_ours
    sk_cps = n_sk / t_sk
    diff = np.max(np.abs(res.output.ravel()[idx] - ref))
    print("Table I inference (min/max/centroid)")
    print(f"  landsight  1024^2 cells: {t_ours:8.3f} s  {ours_cps:12.0f} cells/s")
    print(f"  skfuzzy    {n_sk} cells: {t_sk:8.3f} s  {sk_cps:12.0f} cells/s")
    print(f"  ratio: {ours_cps / sk_cps:.0f}x (target >= 1000x); "
          f"largest disagreement: {diff:.2e} gray levels (target <= 1e-3)")


def _lstsq_windows(z, s, n):
    rows, cols = z.shape
    h = n // 2
    slope = np.zeros(z.shape)
    rough = np.zeros(z.shape)
    for r in range(rows):
        for c in range(cols):
            r0, r1, c0, c1 = max(0, r - h), min(rows, r + h + 1), max(0, c - h), min(cols,
                                                                                     c + h + 1)
            rr, cc = np.mgrid[r0:r1, c0:c1]
            a = np.c_[((cc - c) * s).ravel(), (-(rr - r) * s).ravel(), np.ones(rr.size)]
            zz = z[r0:r1, c0:c1].ravel()
            coef = np.linalg.lstsq(a, zz, rcond=None)[0]
            slope[r, c] = np.degrees(np.arctan(np.hypot(coef[0], coef[1])))
            rough[r, c] = np.abs(zz - a @ coef).max()
    return slope, rough


def bench_plane_fit() -> None:
    rng = np.random.default_rng(1)
    big = -4000.0 + np.cumsum(rng.normal(0, 0.05, (4096, 4096)), axis=1)
    t_big, _ = _best(lambda: terrain_features(big, 0.5, window_m=4.0, roughness="max"),
                     repeat=2)
    small = big[:256, :256].copy()
    t_small, _ = _best(lambda: terrain_features(small, 0.5, window_m=4.0,
                                                roughness="max_exact"), repeat=3)
    t = time.perf_counter()
    _lstsq_windows(small, 0.5, 9)
    t_lstsq = time.perf_counter() - t
    per_cell_ratio = (t_lstsq / small.size) / (t_big / big.size)
    print("Slope + roughness (4 m window = 9 x 9 cells at 0.5 m)")
    print(f"  landsight 4096^2, roughness=max:        {t_big:8.3f} s (target <= 2 s)")
    print(f"  landsight 256^2, roughness=max_exact:   {t_small:8.3f} s")
    print(f"  per-window lstsq 256^2 (slope + max):   {t_lstsq:8.3f} s")
    print(f"  ratio per cell (lstsq 256^2 / landsight 4096^2): {per_cell_ratio:.0f}x "
          f"(target >= 100x); same 256^2 map, exact max: {t_lstsq / t_small:.0f}x")


def bench_camera() -> None:
    img = np.random.default_rng(2).uniform(0, 255, (1024, 1024))
    intensity_std(img, 9)  # warm-up
    t, _ = _best(lambda: intensity_std(img, 9), repeat=5)
    print("Camera roughness (eq. 1), 9 x 9 window")
    print(f"  landsight 1024^2: {1000 * t:8.1f} ms (target <= 50 ms)")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--skfuzzy-cells", type=int, default=20_000)
    args = p.parse_args(argv)
    bench_inference(args.skfuzzy_cells)
    bench_plane_fit()
    bench_camera()
    return 0


if __name__ == "__main__":
    sys.exit(main())
