"""Held-out targets of the calibrated ground rule bases, per terrain and noise level.

Runs the ground calibration of ``landsight calibrate`` (:mod:`landsight.studies.calibration.lidar`,
the lidar's Table I and the radar's rule base from one scan of both suites) with every
real DEM of the shared data folder held out (``../shared/data/real/*/dem.tif``; without
it, only the procedural held-out terrains), checks that it reproduces the shipped
``hazard/rules/table1.toml`` and ``hazard/rules/radar.toml``
(:mod:`landsight.studies.calibration.repro`: the sets, decisions and method exactly, the
scores to a tolerance, as renders differ across CPUs), and prints, per held-out terrain
and lidar noise level (0.03 / 0.05 / 0.10 m), never pooled:

- the lidar map's landable calls (precision, recall, missed hazards, false alarms)
  against the lander-contact truth, beside the paper-reading sets on their SAFE class,
  and the targets: precision >= 0.98 and recall >= 0.6 on every group;
- the DEM's own map (``landsight hazard --dem``) with its own decision;
- the radar's map, per terrain (reported, not held to the lidar's targets: its 20 m
  cells are far coarser than the lander, which is why fusion weighs them by resolution
  and never lets them bless a site alone).

Exit status 1 when the files do not reproduce or a lidar target is not met.

Run: ``.venv/bin/python benchmarks/bench_calibration.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path


def _dem_lines(v) -> list[str]:
    from landsight.studies.calibration.validate import group_targets

    lines = [f"{'held-out terrain':<34} {'precision':>9} {'recall':>7} {'missed':>7} "
             f"{'false alarms':>12}  lidar targets"]
    for g, s in sorted(v.groups.items()):
        lines.append(f"{g:<34} {s.precision:>9.3f} {s.recall:>7.3f} "
                     f"{s.missed_hazard_rate:>7.3f} {s.false_alarm_rate:>12.3f}  "
                     f"{group_targets(s)[0]}")
    return lines


def main() -> int:
    from landsight.hazard.rulebases import rule_base_path
    from landsight.studies.calibration.lidar import calibrate_ground
    from landsight.studies.calibration.repro import SCORE_TOLERANCE, reproduction_differences
    from landsight.studies.calibration.validate import comparison_lines, targets_met

    real = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"
    dems = sorted(real.glob("*/dem.tif")) if real.is_dir() else []
    if not dems:
        print(f"note: no DEM under {real}: held out without real terrain")
    print("held out: " + ", ".join(d.parent.name for d in dems))
    g = calibrate_ground(dems, progress=True)
    text, fit, cal, paper = g.table1
    radar_text = g.radar[0]
    same = True
    for name, produced in (("table1", text), ("radar", radar_text)):
        diffs = reproduction_differences(rule_base_path(name).read_text(), produced)
        same &= not diffs
        print(f"{name}.toml reproduces the shipped file (sets, decisions and method "
              f"exactly, scores to {SCORE_TOLERANCE:g}): {not diffs}")
        for d in diffs:
            print(f"  {d}")
    print(f"\nlidar (table1): slope u={fit.u_slope:g} v={fit.v_slope:g}, roughness "
          f"u={fit.u_rough:g} v={fit.v_rough:g}, noise allowance {fit.noise_k_sigma:g} "
          f"sigma, landing_threshold {fit.decision.landing_threshold:g}, margin "
          f"{fit.decision.margin_m:g} m")
    print("\n".join(comparison_lines(cal, paper)))
    if g.dem:
        f_dem, v_dem = g.dem
        print(f"\na DEM's own map (hazard --dem): landing_threshold "
              f"{f_dem.decision.landing_threshold:g}, margin {f_dem.decision.margin_m:g} m")
        print("\n".join(_dem_lines(v_dem)))
    v_radar = g.radar[2]
    print("\nradar (radar.toml), per terrain; reported, not held to the lidar's targets")
    print("\n".join(_dem_lines(v_radar)))
    met = targets_met(cal)
    return 0 if same and all(met.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
