"""Benchmark of the active sensors: lidar and radar scans over a 1024 x 1024 DEM.

Measures, side by side in one process (timings on shared machines vary between
processes; ratios within one process are what counts):

* lidar 256 x 256 beams x 16 sub-rays and radar 8 x 8 beams x 1024 sub-rays:
  beams/s and sub-rays/s of the whole scan (pose, sub-ray generation, ray casting,
  incidence, beam reduction, noise, product) plus gridding into an elevation map;
* ``scene.ray_intersect`` of exactly the same rays (directions prepared on the device
  beforehand; the scan's flags ``RayFlags.Minimal`` and coherence), four ways: with the
  returned surface interaction evaluated - the issue's "bare ray_intersect", the
  baseline of the 1.2 target -, with only ``t`` and ``n`` evaluated (what a range sensor
  needs from it), with only ``t`` (Dr.Jit then drops everything but the distance: the
  cheapest trace there is), and with default arguments (all flags, incoherent);
* the ratios of the whole scan to each, and where the whole scan's time goes: the ray
  kernel and beam reductions (:func:`landsight.renderers.ray_trace.cast_beams`), the range
  measurement and product, and the gridding.

Maps are gridded at each sensor's ground sample distance (0.5 m for the lidar's 1 mrad
beams at 500 m). The per-face normal table the scans gather from
(:func:`landsight.renderers.ray_trace.face_normals`) is built once per scene, like the BVH,
and reported with the scene build.

Where the lidar stands (2 cores, llvm_ad_rgb): its sub-ray directions are computed once
per pattern in the sensor frame and only rotated in the kernel, so its ray kernel (about
14 ms for 1 M coherent rays) costs what ``scene.ray_intersect`` with ``t`` and ``n``
evaluated costs, about 1.24 times the distance-only trace (11.5 ms, 90 M rays/s: the
normal gather, power and beam reductions). After the kernel, the 65 536 beams' range
measurement and product (about 1 ms) and gridding (about 1.5 ms) put the whole scan at
1.1-1.2 times the bare call and about 1.47 times the distance-only trace. The radar's
65 536 sub-rays spread over a wide footprint cost the ray tracer far more per ray, so its
extra work is a small share.

Run: ``.venv/bin/python benchmarks/bench_sensors.py [--repeats N] [--threads N]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _terrain(n: int = 1024, cell_size_m: float = 1.0):
    """The DEM: procedural rock field if :mod:`landsight.scenes.procedural` exists, else a rough
    synthetic surface (sines plus smoothed noise)."""
    try:
        from landsight.scenes.procedural import generate

        return generate("rockfield", 1, n, cell_size_m)
    except ImportError:
        from scipy import ndimage

        from landsight.scenes.grid import GeoGrid
        from landsight.scenes.terrain import Terrain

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


def _bare(ts, scan, offsets, max_range_m, with_normals=False, default_call=False,
          whole_si=False):
    """A closure tracing exactly the scan's sub-rays with ``scene.ray_intersect``
    (evaluating ``t``, and the geometric normal with ``with_normals``; with
    ``default_call``, the plain ``scene.ray_intersect(ray)`` - default flags, the whole
    surface interaction evaluated)."""
    import drjit as dr

    from landsight.renderers.backend import mitsuba
    from landsight.renderers.beam_pattern import beam_bases
    from landsight.renderers.ray_trace import COHERENT_MAX_SPREAD

    mi = mitsuba()
    dirs = scan.directions.reshape(-1, 3)
    u, v = beam_bases(dirs, scan.pose)
    d = (dirs[:, None, :] + offsets[None, :, 0, None] * u[:, None, :]
         + offsets[None, :, 1, None] * v[:, None, :]).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    dx, dy, dz = (mi.Float(d[:, i].astype(np.float32)) for i in range(3))
    dr.eval(dx, dy, dz)
    o = ts.frame.to_scene(scan.pose.position)
    coherent = bool(np.max(np.abs(offsets)) < COHERENT_MAX_SPREAD)

    def run():
        ray = mi.Ray3f(mi.Point3f(*map(float, o)), mi.Vector3f(dx, dy, dz))
        ray.maxt = max_range_m
        if default_call:
            dr.eval(ts.scene.ray_intersect(ray))
            dr.sync_thread()
            return
        # same flags as the scan: position and geometric normal only, and the scan's
        # coherence (packets for narrow bundles)
        si = ts.scene.ray_intersect(ray, mi.RayFlags.Minimal, coherent)
        if whole_si:
            dr.eval(si)
        elif with_normals:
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

    from landsight.renderers.backend import set_variant

    variant = set_variant(threads=args.threads)
    import drjit as dr

    from landsight.hazard.elevation_map import elevation_from_scan
    from landsight.renderers.lidar import LidarModel, scan_lidar
    from landsight.renderers.radar import RadarModel, scan_radar
    from landsight.renderers.ray_trace import cast_beams, face_normals
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose

    terrain = _terrain()
    t0 = time.perf_counter()
    ts = build_scene(terrain)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    face_normals(ts)
    dr.sync_thread()
    normals_s = time.perf_counter() - t0
    z0 = float(np.median(terrain.elevation_m))
    print(f"variant {variant}, threads {dr.thread_count()}, terrain {terrain.name} "
          f"{terrain.shape[0]}x{terrain.shape[1]}, scene build {build_s:.2f} s, "
          f"face-normal table {normals_s * 1e3:.1f} ms (once per scene)")

    # maps at each sensor's ground sample distance: 1 mrad lidar beams 500 m up are 0.5 m
    # apart on the ground; the radar's 4.4 deg beams 1 km up, 77 m (16 m cells)
    cases = [
        ("lidar", LidarModel(rows=256, cols=256, subrays=16), Pose(0.0, 0.0, z0 + 500.0),
         scan_lidar, 0.5),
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
        offsets, weights = model.subrays_pattern()
        tr, tu, _ = model.beam_grid()

        def cast(model=model, pose=pose, tr=tr, tu=tu, offsets=offsets, weights=weights):
            cast_beams(ts, pose, tr, tu, offsets, weights, min_range_m=model.min_range_m,
                       max_range_m=model.max_range_m,
                       max_incidence_deg=model.max_incidence_deg,
                       range_mode=model.range_mode, threshold_rel=model.threshold_rel)

        def scan_only(model=model, pose=pose, scan_fn=scan_fn):
            scan_fn(ts, pose, model, seed=1)

        rmax = model.max_range_m
        baselines = {
            "si": _bare(ts, scan, offsets, rmax, whole_si=True),
            "tn": _bare(ts, scan, offsets, rmax, with_normals=True),
            "t": _bare(ts, scan, offsets, rmax),
            "default": _bare(ts, scan, offsets, rmax, default_call=True),
        }
        n_rays = baselines["t"][1]
        fns = {"whole": whole, "cast": cast, "scan": scan_only}
        fns.update({key: fn for key, (fn, _) in baselines.items()})
        for fn in fns.values():
            fn()
        # interleave to share the machine's noise between them; best of N each. Each timed
        # call follows an untimed call of the same function, so that none is timed in the
        # cache and allocator state its predecessor left (the default-arguments baseline
        # allocates some 100 MB of surface interaction): every figure is a steady state
        best = dict.fromkeys(fns, np.inf)
        for _ in range(args.repeats):
            for key, fn in fns.items():
                fn()
                best[key] = min(best[key], _best(fn, 1))
        t_whole = best["whole"]
        n_beams = model.rows * model.cols
        print(f"{name}: {model.rows}x{model.cols} beams x {model.subrays} sub-rays "
              f"({n_rays} rays), coverage {scan.coverage:.3f}, map cells {cell:g} m")
        print(f"  whole scan + gridding  {t_whole * 1e3:7.1f} ms  {n_beams / t_whole:10.4g} "
              f"beams/s  {n_rays / t_whole:10.4g} sub-rays/s")
        print("  the same rays through scene.ray_intersect, ray flags Minimal, coherent as "
              "the scan:")
        rows = [("si", "returned interaction evaluated (the baseline, target <= 1.2)"),
                ("tn", "only t and n evaluated"),
                ("t", "only t evaluated (the rest dropped by Dr.Jit)"),
                ("default", "default arguments (all flags, incoherent), si evaluated")]
        for key, label in rows:
            t_b = best[key]
            print(f"    {label:<62s} {t_b * 1e3:6.1f} ms  whole / this {t_whole / t_b:6.3f}")
        # best-of-N of nested parts: differences are estimates, not exact splits
        t_cast, t_scan = best["cast"], best["scan"]
        print(f"  of which: ray kernel + beam reductions {t_cast * 1e3:5.1f} ms "
              f"({t_cast / best['t']:.3f} x the t-only trace), range measurement and "
              f"product {max(t_scan - t_cast, 0.0) * 1e3:4.1f} ms, gridding "
              f"{max(t_whole - t_scan, 0.0) * 1e3:4.1f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
