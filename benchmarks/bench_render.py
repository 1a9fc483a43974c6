"""Benchmark of the camera frame (issue 2, section 7). Not a test: prints figures.

Measured in one process (timings on shared machines vary up to 2x between processes,
so compare the ratios, which are measured side by side):

* DEM -> Mitsuba scene build time for 1024^2 and 2048^2 DEMs;
* a 1024^2 camera frame at 16 spp with direct sun light, ground truth included;
* camera samples per second of the bare renderer (Msamples/s; each sample traces one
  camera ray plus one shadow ray and one BSDF ray with the ``direct`` integrator);
* the ratio whole camera frame / bare ``mi.render`` of the same scene and sensor
  (target <= 1.3);
* the llvm/scalar speed ratio per pixel-sample (scalar_rgb runs in a child process with
  ``LANDSIGHT_VARIANT=scalar_rgb`` on a smaller image);
* peak memory (max RSS) of this process, which built and rendered the 2048^2 scene;
* radiometric fidelity (issue 8): each reflectance model's render time relative to
  Lambert at 1024^2 and 16 spp (bare ``mi.render``, same scene and sensor; target
  <= 1.2 in llvm variants), and the disc sun against the point sun at equal noise in
  the penumbra: the disc needs more samples where the disc is partly hidden, so the
  figure is the time of the disc render whose penumbra noise equals that of the point
  sun's 16-spp render (noise = RMS difference to a 256-spp reference of the same sun,
  over the penumbra pixels of the disc's ground truth), over the point sun's time;
  plus the extra cost of the ``shadow_fraction`` truth.

Usage: ``.venv/bin/python benchmarks/bench_render.py [--repeats N] [--fidelity-only]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

SMALL_PX, SMALL_SPP = 256, 4  # the image used for the llvm/scalar comparison


def dem(n: int):
    """A procedural default terrain (fractal relief, craters, rocks, cliff) of n x n cells."""
    from landsight.scenes.procedural import generate

    return generate("default", seed=1, size_cells=n, cell_size_m=0.5)


def timed(fn, repeats: int) -> tuple[float, object]:
    """Median wall time (s) of ``repeats`` calls, and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def small_render_seconds(tscene, repeats: int) -> float:
    """Median time of a bare SMALL_PX^2 render at SMALL_SPP (after one warm-up)."""
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel, nadir_altitude_for_footprint
    from landsight.scenes.pose import Pose
    from landsight.studies.cli.render import FOOTPRINT_FILL

    cam = CameraModel(SMALL_PX, SMALL_PX, 1.25 * 1024 / SMALL_PX)
    pose = Pose(0, 0, nadir_altitude_for_footprint(cam, tscene.terrain.grid.width_m,
                                                   FOOTPRINT_FILL))
    rs = RenderSettings(spp=SMALL_SPP)
    render_radiance(tscene, cam, pose, rs)
    return timed(lambda: render_radiance(tscene, cam, pose, rs), repeats)[0]


def child_scalar(repeats: int) -> None:
    from landsight.renderers.backend import set_variant
    from landsight.renderers.scene import build_scene
    from landsight.scenes.sun import Sun

    set_variant()
    tscene = build_scene(dem(1024), Sun(30.0, 135.0))
    print(json.dumps({"small_s": small_render_seconds(tscene, repeats)}))


def fidelity(terrain, repeats: int) -> None:
    """Reflectance models vs Lambert, disc vs point sun at equal penumbra noise."""
    import mitsuba as mi

    from landsight.renderers.camera import RenderSettings, mitsuba_sensor, render_radiance
    from landsight.renderers.intrinsics import CameraModel, nadir_altitude_for_footprint
    from landsight.renderers.regolith import preset_surface
    from landsight.renderers.scene import build_scene
    from landsight.renderers.truth_trace import trace_ground_truth
    from landsight.scenes.pose import Pose
    from landsight.scenes.sun import Sun
    from landsight.studies.cli.render import FOOTPRINT_FILL

    cam = CameraModel()
    pose = Pose(0, 0, nadir_altitude_for_footprint(cam, terrain.grid.width_m, FOOTPRINT_FILL))
    sun = Sun(30.0, 135.0)
    integ = mi.load_dict({"type": "direct"})
    models = ("lambert", "lommel-seeliger", "lunar-lambert", "hapke")
    scenes, sensors = {}, {}
    for m in models:
        scenes[m] = build_scene(terrain, sun, preset_surface("mars", m))
        sensors[m] = mitsuba_sensor(cam, pose, scenes[m])

    def bare(m):
        return np.array(mi.render(scenes[m].scene, sensor=sensors[m], integrator=integ, spp=16,
                                  seed=0))

    for m in models:
        bare(m)  # warm-up (kernel compile, cached afterwards)
    times = {m: [] for m in models}
    for _ in range(repeats):  # interleaved
        for m in models:
            times[m].append(timed(lambda m=m: bare(m), 1)[0])
    t = {m: float(np.median(v)) for m, v in times.items()}
    print("reflectance models, bare mi.render 1024x1024 @ 16 spp, direct sun (Mars presets):")
    for m in models:
        print(f"  {m:<16} {t[m]:.3f} s  ratio to lambert {t[m] / t['lambert']:.3f} "
              f"(target <= 1.2)")

    # disc vs point sun at equal noise in the penumbra (512^2, low sun: long shadow edges)
    cam2 = CameraModel(512, 512, 2.5)
    low_point, low_disc = Sun(10.0, 135.0), Sun(10.0, 135.0, disc=True)
    ts_point = build_scene(terrain, low_point)
    ts_disc = build_scene(terrain, low_disc)
    gt = trace_ground_truth(ts_disc, cam2, pose)
    t_gt_point = timed(lambda: trace_ground_truth(ts_point, cam2, pose), repeats)[0]
    t_gt_disc = timed(lambda: trace_ground_truth(ts_disc, cam2, pose), repeats)[0]
    pen = gt.valid & (gt.shadow_fraction > 0.02) & (gt.shadow_fraction < 0.98)

    def render(ts, spp, seed=0):
        return render_radiance(ts, cam2, pose, RenderSettings(spp=spp, seed=seed))[..., 0]

    ref_point, ref_disc = render(ts_point, 256, 7), render(ts_disc, 256, 7)

    def noise(img, ref):
        return float(np.sqrt(np.mean((img - ref)[pen] ** 2)))

    # noise over several seeds (563-ish pixels per frame are few)
    seeds = range(1, 5)
    n_point = float(np.mean([noise(render(ts_point, 16, k), ref_point) for k in seeds]))
    n_disc16 = float(np.mean([noise(render(ts_disc, 16, k), ref_disc) for k in seeds]))
    # noise falls as 1/sqrt(spp) (checked below at the chosen spp)
    spp_eq = max(16, int(np.ceil(16 * (n_disc16 / n_point) ** 2)))
    n_disc = float(np.mean([noise(render(ts_disc, spp_eq, k), ref_disc) for k in seeds]))
    tp, td16, tde = [], [], []
    for _ in range(repeats):  # interleaved, so drifts of the shared machine cancel
        tp.append(timed(lambda: render(ts_point, 16), 1)[0])
        td16.append(timed(lambda: render(ts_disc, 16), 1)[0])
        tde.append(timed(lambda: render(ts_disc, spp_eq), 1)[0])
    t_point, t_disc16, t_disc = (float(np.median(v)) for v in (tp, td16, tde))
    print(f"solar disc (64 directional emitters, 0.35 deg at 1.524 AU) vs point sun, 512x512, "
          f"sun 10 deg, {pen.sum()} penumbra pixels ({pen.mean():.1%}):")
    print(f"  point sun 16 spp: {t_point:.3f} s, penumbra noise {n_point:.4f} W m^-2 sr^-1")
    print(f"  disc sun 16 spp: {t_disc16:.3f} s (ratio {t_disc16 / t_point:.3f} at equal spp), "
          f"penumbra noise {n_disc16:.4f}")
    print(f"  disc sun {spp_eq} spp: {t_disc:.3f} s, penumbra noise {n_disc:.4f}; "
          f"ratio at equal penumbra noise {t_disc / t_point:.2f}")
    print(f"  ground truth 512x512: point sun {t_gt_point:.3f} s, disc sun with "
          f"shadow_fraction {t_gt_disc:.3f} s (ratio {t_gt_disc / t_gt_point:.2f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--fidelity-only", action="store_true",
                    help="only the reflectance-model and solar-disc figures")
    ap.add_argument("--child-scalar", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_scalar:
        child_scalar(args.repeats)
        return
    if args.fidelity_only:
        import drjit as dr

        from landsight.renderers.backend import set_variant

        variant = set_variant()
        print(f"landsight render benchmark (fidelity): variant {variant}, "
              f"{dr.thread_count()} threads")
        fidelity(dem(1024), args.repeats)
        return

    import drjit as dr

    from landsight.renderers.backend import set_variant
    from landsight.renderers.camera import (
        RenderSettings,
        integrator_dict,
        mitsuba_sensor,
        render_frame,
    )
    from landsight.renderers.intrinsics import CameraModel, nadir_altitude_for_footprint
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose
    from landsight.scenes.sun import Sun
    from landsight.studies.cli.render import FOOTPRINT_FILL

    variant = set_variant()
    import mitsuba as mi

    print(f"landsight render benchmark: variant {variant}, {dr.thread_count()} threads, "
          f"mitsuba {mi.__version__}, drjit {dr.__version__}")
    sun = Sun(30.0, 135.0)
    terrains = {n: dem(n) for n in (1024, 2048)}
    scenes = {}
    for n, terrain in terrains.items():
        t, scenes[n] = timed(lambda terrain=terrain: build_scene(terrain, sun), 1)
        print(f"scene build {n}x{n} DEM ({2 * (n - 1) ** 2 / 1e6:.1f} M triangles): {t:.2f} s")

    tscene = scenes[1024]
    cam = CameraModel()  # 1024 x 1024, 1.25 mrad
    pose = Pose(0, 0, nadir_altitude_for_footprint(cam, tscene.terrain.grid.width_m,
                                                   FOOTPRINT_FILL))
    rs = RenderSettings(spp=16, seed=0, integrator="direct")
    sensor = mitsuba_sensor(cam, pose, tscene)
    integrator = mi.load_dict(integrator_dict(rs))

    def bare():
        img = mi.render(tscene.scene, sensor=sensor, integrator=integrator, spp=rs.spp,
                        seed=rs.seed)
        return np.array(img)

    def whole():
        return render_frame(tscene, cam, pose, settings=rs)

    bare()
    whole()  # warm-up: kernel compilation (cached under ~/.drjit afterwards)
    t_bare, t_whole = [], []
    for _ in range(args.repeats):  # interleaved, so drifts of the shared machine cancel
        t_bare.append(timed(bare, 1)[0])
        t_whole.append(timed(whole, 1)[0])
    tb, tw = float(np.median(t_bare)), float(np.median(t_whole))
    frame = whole()
    samples = cam.width_px * cam.height_px * rs.spp
    print(f"camera frame 1024x1024 @ 16 spp, direct sun, ground truth included: {tw:.3f} s "
          f"(valid {frame.valid.mean():.1%}, shadow {frame.shadow[frame.valid].mean():.1%})")
    print(f"bare mi.render of the same scene and sensor: {tb:.3f} s")
    print(f"throughput: {samples / tb / 1e6:.1f} Msamples/s (camera rays) bare render, "
          f"{samples / tw / 1e6:.1f} Msamples/s whole frame")
    print(f"ratio whole frame / bare mi.render: {tw / tb:.3f} (target <= 1.3)")

    t_big, f_big = timed(lambda: render_frame(scenes[2048], cam, Pose(
        0, 0, nadir_altitude_for_footprint(cam, 1024.0, FOOTPRINT_FILL)),
        settings=RenderSettings(spp=1)), 1)
    print(f"camera frame of the 2048x2048 DEM scene, 1024x1024 @ 1 spp: {t_big:.3f} s "
          f"(valid {f_big.valid.mean():.1%})")

    t_small = small_render_seconds(tscene, args.repeats)
    env = dict(os.environ, LANDSIGHT_VARIANT="scalar_rgb")
    r = subprocess.run([sys.executable, __file__, "--child-scalar", "--repeats",
                        str(args.repeats)], capture_output=True, text=True, env=env, cwd=ROOT)
    if r.returncode == 0:
        t_scalar = json.loads(r.stdout.strip().splitlines()[-1])["small_s"]
        per_small = SMALL_PX * SMALL_PX * SMALL_SPP
        ns_scalar, ns_small, ns_big = (t_scalar / per_small * 1e9, t_small / per_small * 1e9,
                                       tb / samples * 1e9)
        print(f"per pixel-sample: scalar_rgb {ns_scalar:.0f} ns ({SMALL_PX}^2 @ {SMALL_SPP} spp, "
              f"child process); {variant} {ns_small:.0f} ns at the same size, {ns_big:.0f} ns "
              f"at 1024^2 @ 16 spp")
        print(f"llvm/scalar speed ratio: {ns_scalar / ns_big:.1f}x at the benchmark frame size "
              f"(per pixel-sample), {ns_scalar / ns_small:.1f}x at {SMALL_PX}^2 @ {SMALL_SPP} "
              f"spp (per-render overhead dominates small llvm renders)")
    else:
        print(f"scalar_rgb child failed (exit {r.returncode}): {r.stderr.strip()[-300:]}")
    fidelity(terrains[1024], args.repeats)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
    print(f"peak memory (max RSS) of this process, 1024^2 and 2048^2 scenes built: "
          f"{peak:.2f} GiB (limit 4 GiB)")


if __name__ == "__main__":
    main()
