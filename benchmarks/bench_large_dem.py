"""Benchmark of large DEMs read by window (issue 17, point 5). Not a test: prints figures.

Writes a ``--size`` x ``--size`` float32 tiled GeoTIFF (default 20 000^2 posts of 1 m,
about 1.6 GB, uncompressed) into ``--tmp``, generated in strips so that the writer stays
small (smooth relief: eight octaves of plane waves, each an outer product of two 1-D
waves), then runs ``landsight render --dem big.tif --altitude 200 --resolution 512`` in a
child process and reports its peak memory (the child's ``VmHWM``) and wall time:

* before the file has overviews (the skirt is a decimated read of every block);
* after ``build_overviews`` (factors 2 to 64, average): nadir, ``--pitch 45`` and
  ``--pitch 75`` (the top of the image above the horizon: the far field is the skirt),
  with the share of terrain pixels and of those that see the skirt;

side by side with the scene a whole read would need (``SCENE_BYTES_PER_CELL`` per post).
The file is deleted afterwards unless ``--keep``. Targets: peak memory <= about 2 GB.

Usage: ``.venv/bin/python benchmarks/bench_large_dem.py [--size N] [--tmp DIR] [--keep]``
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: The child: run the CLI, then print its own peak memory and time as the last line. The
#: peak is VmHWM, the high-water mark of this process image: ``ru_maxrss`` would carry the
#: parent's peak over the fork and exec (Linux keeps it across exec), and the parent has
#: just built overviews through GDAL's block cache.
CHILD = """
import json, sys, time
t0 = time.perf_counter()
from landsight.studies.cli import main
rc = main(sys.argv[1:])
hwm = next(int(line.split()[1]) for line in open("/proc/self/status")
           if line.startswith("VmHWM:"))
print(json.dumps({"rc": rc, "seconds": time.perf_counter() - t0, "max_rss_kib": hwm}))
"""

STRIP_ROWS = 1024


def relief(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Smooth relief (m) at the cell centres ``x`` (cols,) and ``y`` (rows,), float32:
    eight octaves of plane waves, wavelengths 8 km to 62.5 m, amplitude halving."""
    z = np.zeros((y.size, x.size), np.float32)
    rng = np.random.default_rng(17)
    for k in range(8):
        theta, phase = rng.uniform(0, np.pi), rng.uniform(0, 2 * np.pi)
        f = 2 * np.pi * 2.0**k / 8000.0
        a = (120.0 * 0.5**k)
        ax = (f * np.cos(theta) * x).astype(np.float32)
        by = (f * np.sin(theta) * y + phase).astype(np.float32)
        # sin(ax + by) = sin(ax) cos(by) + cos(ax) sin(by): two outer products
        z += a * (np.cos(by)[:, None] * np.sin(ax)[None, :]
                  + np.sin(by)[:, None] * np.cos(ax)[None, :])
    return z


def write_dem(path: Path, n: int, cell_m: float) -> float:
    """Write the benchmark DEM strip by strip; returns the seconds it took."""
    import rasterio
    from affine import Affine

    t0 = time.perf_counter()
    x = (np.arange(n) + 0.5) * cell_m
    with rasterio.open(path, "w", driver="GTiff", width=n, height=n, count=1,
                       dtype="float32", transform=Affine(cell_m, 0, 0, 0, -cell_m, n * cell_m),
                       tiled=True, blockxsize=512, blockysize=512, nodata=float("nan"),
                       BIGTIFF="YES") as ds:
        for r0 in range(0, n, STRIP_ROWS):
            rows = min(STRIP_ROWS, n - r0)
            y = n * cell_m - (np.arange(r0, r0 + rows) + 0.5) * cell_m
            ds.write(relief(x, y), 1, window=rasterio.windows.Window(0, r0, n, rows))
    return time.perf_counter() - t0


def build_overviews(path: Path) -> float:
    import rasterio
    from rasterio.enums import Resampling

    t0 = time.perf_counter()
    with rasterio.open(path, "r+") as ds:
        ds.build_overviews([2, 4, 8, 16, 32, 64], Resampling.average)
    return time.perf_counter() - t0


def render(dem: Path, out: Path, *extra: str) -> dict:
    """One ``landsight render`` in a child process: its JSON line plus the stdout."""
    argv = ["-v", "render", "--dem", str(dem), "--altitude", "200", "--resolution", "512",
            *extra, "--out", str(out)]
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", CHILD, *argv], capture_output=True, text=True,
                       check=False)
    wall = time.perf_counter() - t0
    lines = p.stdout.strip().splitlines()
    try:
        res = json.loads(lines[-1])
    except (IndexError, json.JSONDecodeError):
        raise SystemExit(f"render failed ({p.returncode}):\n{p.stdout}\n{p.stderr}") from None
    if res["rc"] != 0:
        raise SystemExit(f"render failed:\n{p.stdout}\n{p.stderr}")
    res["wall_s"] = wall
    from landsight.renderers.frame import SKIRT_LABEL, read_frame

    frame = read_frame(out / "camera.exr")
    res["valid"] = float(frame.valid.mean())
    res["skirt"] = float((frame.label[frame.valid] == SKIRT_LABEL).mean())
    res["stdout"] = lines[0] if lines else ""
    res["stderr"] = p.stderr.strip()
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=20000, help="posts per side (default 20000)")
    ap.add_argument("--cell", type=float, default=1.0, help="post spacing, m (default 1)")
    ap.add_argument("--tmp", default="/tmp", help="folder for the DEM (default /tmp)")
    ap.add_argument("--keep", action="store_true", help="keep the DEM afterwards")
    args = ap.parse_args()
    from landsight.studies.cli.options import SCENE_BYTES_PER_CELL

    work = Path(tempfile.mkdtemp(prefix="landsight-bench-dem-", dir=args.tmp))
    dem = work / "big.tif"
    n = args.size
    need = 4.0 * n * n * 1.4  # the file and its overviews
    if shutil.disk_usage(work).free < 1.2 * need:
        raise SystemExit(f"{work}: needs about {need / 2**30:.1f} GiB free")
    try:
        seconds = write_dem(dem, n, args.cell)
        size_gb = dem.stat().st_size / 1e9
        writer_gib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
        print(f"DEM {n} x {n} float32 posts of {args.cell:g} m: {size_gb:.2f} GB written in "
              f"{seconds:.1f} s (the writer's peak RSS {writer_gib:.2f} GiB)")
        whole_gib = SCENE_BYTES_PER_CELL * n * n / 2**30
        print(f"a whole read would need a scene of about {whole_gib:.0f} GiB "
              f"({SCENE_BYTES_PER_CELL} B per post)")
        rows = []
        r = render(dem, work / "nadir_no_overviews")
        rows.append(("nadir, no overviews", r))
        seconds = build_overviews(dem)
        print(f"overviews 2..64 built in {seconds:.1f} s "
              f"(file now {dem.stat().st_size / 1e9:.2f} GB)")
        rows.append(("nadir", render(dem, work / "nadir")))
        rows.append(("--pitch 45", render(dem, work / "pitch45", "--pitch", "45")))
        rows.append(("--pitch 75 (to the horizon)", render(dem, work / "pitch75", "--pitch",
                                                           "75")))
        print("\n| render (512^2, 16 spp, 200 m) | peak RSS | / whole-read scene | wall | "
              "terrain pixels | of them on the skirt |")
        print("|---|---|---|---|---|---|")
        for name, res in rows:
            gib = res["max_rss_kib"] / 2**20
            print(f"| {name} | {gib:.2f} GiB | {gib / whole_gib:.4f} | {res['wall_s']:.1f} s | "
                  f"{res['valid']:.1%} | {res['skirt']:.1%} |")
        for name, res in rows:
            info = [ln.split("info: ", 1)[1] for ln in res["stderr"].splitlines()
                    if "DEM window" in ln]
            print(f"{name}: {info[0] if info else '(whole)'}; {res['stdout']}")
        peak = max(res["max_rss_kib"] for _, res in rows) / 2**20
        print(f"\nlargest peak {peak:.2f} GiB (target <= about {2e9 / 2**30:.2f} GiB): "
              f"{'met' if peak * 2**30 <= 2e9 * 1.0 else 'MISSED'}; "
              f"{math.ceil(n / 1024)}x decimated skirt")
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
        else:
            print(f"kept {dem}")


if __name__ == "__main__":
    main()
