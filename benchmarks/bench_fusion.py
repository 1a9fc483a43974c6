"""Benchmark: align and fuse three maps onto a 2048^2 grid, then select a 4 m site.

Target (issue 5): align + fuse + select <= 0.5 s together. The three maps are synthetic
(safe ground with square rocks and rough patches, 1 % UNKNOWN cells, a rock on the
target): a camera map in image space (1024 x 1024, 73.3 deg
field of view, nadir at 380 m so its footprint covers the common grid) projected onto the
ground, a lidar map on its own 0.25 m world grid (2048 x 2048) and a radar map of 8 x 8
coarse cells, all resampled nearest onto a common 2048 x 2048 grid of 0.25 m cells.
Printed: the best of ``--repeat`` runs of each stage, in seconds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from landsight.fusion.alignment import align
from landsight.fusion.certainty import certainty_factor, certainty_inputs, load_certainty_rules
from landsight.fusion.fuse import fuse_maps
from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
from landsight.fusion.site import select_site
from landsight.hazard.maps import HazardMap
from landsight.scenes.grid import GeoGrid
from landsight.scenes.image_grid import ImageGrid
from landsight.scenes.pose import Pose

N = 2048
CELL_M = 0.25
ALTITUDE_M = 380.0


def make_sensors(seed: int = 0) -> list[SensorMapInput]:
    """Safe terrain (255) with square rocks (lidar: 0), rough patches (camera: 85), one
    sloped radar cell (170), 1 % UNKNOWN cells per map, and a rock on the target."""
    rng = np.random.default_rng(seed)
    pose = Pose(0.0, 0.0, ALTITUDE_M)

    def hazard(shape, grid, sensor, n_blobs, size, level):
        v = np.full(shape, 255.0, np.float32)
        for r, c in zip(rng.integers(0, shape[0] - size, n_blobs),
                        rng.integers(0, shape[1] - size, n_blobs), strict=True):
            v[r:r + size, c:c + size] = level
        u = rng.random(shape) < 0.01
        return HazardMap(v, u, grid, sensor)

    image = ImageGrid(1024, 1024, SensorIntrinsics(73.3, 1024, 1024), pose)
    cam = SensorMapInput("camera", hazard((1024, 1024), image, "camera", 400, 4, 85.0),
                         pose, altitude_m=ALTITUDE_M)
    lidar_map = hazard((N, N), GeoGrid.centered(N, N, CELL_M), "lidar", 1500, 6, 0.0)
    lidar_map.value[N // 2 - 8:N // 2 + 8, N // 2 - 8:N // 2 + 8] = 0.0  # rock on the target
    lidar = SensorMapInput("lidar", lidar_map, pose, altitude_m=ALTITUDE_M)
    radar = SensorMapInput("radar", hazard((8, 8), GeoGrid.centered(8, 8, 64.0), "radar", 1, 1,
                                           170.0), pose, altitude_m=ALTITUDE_M)
    return [cam, lidar, radar]


def run_once(sensors, grid):
    t0 = time.perf_counter()
    al = align(sensors, grid=grid, methods="nearest", ground_z_m=0.0)
    t1 = time.perf_counter()
    betas = []
    for s, m in zip(sensors, al.maps, strict=True):
        rules = load_certainty_rules(s.certainty_rules)
        betas.append(certainty_factor(rules, certainty_inputs(rules, s.altitude_m, s.context),
                                      unknown=m.unknown, shape=grid.shape))
    fm = fuse_maps(al.maps, betas, names=[s.name for s in sensors])
    t2 = time.perf_counter()
    site = select_site(fm.hazard, fm.certainty, 0.0, 0.0, footprint_m=4.0, min_certainty=0.3)
    t3 = time.perf_counter()
    return (t1 - t0, t2 - t1, t3 - t2, t3 - t0), site, fm


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sensors = make_sensors()
    grid = GeoGrid.centered(N, N, CELL_M)
    times = []
    for _ in range(max(1, args.repeat)):
        t, site, fm = run_once(sensors, grid)
        times.append(t)
    best = np.min(np.array(times), axis=0)
    print(f"bench_fusion: 3 maps -> {N}x{N} grid of {CELL_M} m, 4 m footprint "
          f"(best of {len(times)})")
    print(f"  align (camera 1024^2 projected, lidar, radar)  {best[0]:.3f} s")
    print(f"  certainty + fuse (eq. 5 literal, eq. 7)        {best[1]:.3f} s")
    print(f"  select site (4 m disc)                         {best[2]:.3f} s")
    print(f"  total                                          {best[3]:.3f} s  "
          f"(target <= 0.5 s: {'met' if best[3] <= 0.5 else 'NOT met'})")
    print(f"  site ({site.x_m:.2f}, {site.y_m:.2f}) m, H {site.hazard:.1f}, "
          f"B {site.certainty:.3f}, divert {site.divert_m:.2f} m; "
          f"coverage {fm.hazard.coverage:.3f}")


if __name__ == "__main__":
    main()
