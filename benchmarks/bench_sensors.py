"""Benchmark of the active sensors: lidar and radar scans over a 1024 x 1024 DEM.

Measures, side by side in one process (timings on shared machines vary between
processes; ratios within one process are what counts):

* lidar 256 x 256 beams x 16 sub-rays and radar 8 x 8 beams x 1024 sub-rays:
  beams/s and sub-rays/s of the whole scan (pose, sub-ray generation, ray casting,
  beam reduction, noise, product) plus gridding into an elevation map;
* a bare ``scene.ray_intersect`` of exactly the same rays (directions prepared on the
  device beforehand, the scan's flags ``RayFlags.Minimal`` and coherent rays, only ``t``
  evaluated);
* the same with the geometric normal evaluated too (what the incidence angle needs);
* the ratios whole / bare (target <= 1.2) and whole / bare-with-normal.

Run: ``.venv/bin/python benchmarks/bench_sensors.py [--repeats N] [--threads N]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _terrain(n: int = 1024, cell_size_m: float = 1.0):
    """The DEM: procedural rock field if :mod:`scenes.procedural` exists, else a rough
    synthetic surface (sines plus smoothed noise)."""
    try:
        from scenes.procedural import generate

        return generate("rockfield", 1, n, cell_size_m)
    except ImportError:
        from scipy import ndimage

        from scenes.grid import GeoGrid
        from scenes.terrain import Terrain

        g = GeoGrid.centered(n, n, cell_size_m)
        x, y = g.meshgrid()
        rng = np.random.default_rng(1)
        z = (3 * np.sin(x / 70.0) * np.cos(y / 90.0)
             + ndimage.gaussian_filter(rng.normal(0, 1.0, (n, n)), 2) * 2.0)
        return Terrain(z.astype(np.float32), g, name="bench synthetic")


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _bare(ts, scan, offsets, max_range_m, with_normals=False):
    """A closure tracing exactly the scan's sub-rays with ``scene.ray_intersect``
    (evaluating ``t``, and the geometric normal with ``with_normals``)."""
    import drjit as dr

    from renderers.backend import mitsuba
    from renderers.rays import beam_bases

    mi = mitsuba()
    dirs = scan.directions.reshape(-1, 3)
    u, v = beam_bases(dirs, scan.pose)
    d = (dirs[:, None, :] + offsets[None, :, 0, None] * u[:, None, :]
         + offsets[None, :, 1, None] * v[:, None, :]).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    dx, dy, dz = (mi.Float(d[:, i].astype(np.float32)) for i in range(3))
    dr.eval(dx, dy, dz)
    o = ts.frame.to_scene(scan.pose.position)

    def run():
        ray = mi.Ray3f(mi.Point3f(*map(float, o)), mi.Vector3f(dx, dy, dz))
        ray.maxt = max_range_m
        # same flags as the scan: position and geometric normal only, coherent rays
        si = ts.scene.ray_intersect(ray, mi.RayFlags.Minimal, True)
        if with_normals:
            dr.eval(si.t, si.n)
        else:
            dr.eval(si.t)
        dr.sync_thread()

    return run, d.shape[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args(argv)

    from renderers.backend import set_variant

    variant = set_variant(threads=args.threads)
    import drjit as dr

    from hazard.elevation_map import elevation_from_scan
    from renderers.lidar import LidarModel, scan_lidar
    from renderers.radar import RadarModel, scan_radar
    from renderers.scene import build_scene
    from scenes.pose import Pose

    terrain = _terrain()
    t0 = time.perf_counter()
    ts = build_scene(terrain)
    build_s = time.perf_counter() - t0
    z0 = float(np.median(terrain.elevation_m))
    print(f"variant {variant}, threads {dr.thread_count()}, terrain {terrain.name} "
          f"{terrain.shape[0]}x{terrain.shape[1]}, scene build {build_s:.2f} s")

    cases = [
        ("lidar", LidarModel(rows=256, cols=256, subrays=16), Pose(0.0, 0.0, z0 + 500.0),
         scan_lidar, 0.25),
        ("radar", RadarModel(rows=8, cols=8, subrays=1024), Pose(0.0, 0.0, z0 + 1000.0),
         scan_radar, 16.0),
    ]
    for name, model, pose, scan_fn, cell in cases:
        def whole(model=model, pose=pose, scan_fn=scan_fn, cell=cell):
            s = scan_fn(ts, pose, model, seed=1)
            if s.valid.any():
                elevation_from_scan(s, cell_size_m=cell)
            return s

        scan = whole()  # warm-up: JIT compile of the kernels
        offsets, _ = model.subrays_pattern()
        bare, n_rays = _bare(ts, scan, offsets, model.max_range_m)
        bare_n, _ = _bare(ts, scan, offsets, model.max_range_m, with_normals=True)
        bare()
        bare_n()
        # interleave to share the machine's noise between the three; best of N each
        t_whole, t_bare, t_bare_n = np.inf, np.inf, np.inf
        for _ in range(args.repeats):
            t_whole = min(t_whole, _best(whole, 1))
            t_bare = min(t_bare, _best(bare, 1))
            t_bare_n = min(t_bare_n, _best(bare_n, 1))
        n_beams = model.rows * model.cols
        print(f"{name}: {model.rows}x{model.cols} beams x {model.subrays} sub-rays "
              f"({n_rays} rays), coverage {scan.coverage:.3f}")
        print(f"  whole scan + gridding  {t_whole * 1e3:8.1f} ms  {n_beams / t_whole:12.4g} beams/s"
              f"  {n_rays / t_whole:12.4g} sub-rays/s")
        print(f"  bare ray_intersect     {t_bare * 1e3:8.1f} ms  "
              f"{n_rays / t_bare:38.4g} sub-rays/s")
        print(f"  bare, t + normal       {t_bare_n * 1e3:8.1f} ms  "
              f"{n_rays / t_bare_n:38.4g} sub-rays/s")
        print(f"  ratio whole / bare     {t_whole / t_bare:8.3f}  (target <= 1.2)")
        print(f"  ratio whole / bare+n   {t_whole / t_bare_n:8.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
