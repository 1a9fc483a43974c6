"""``landsight demo``: the default terrain under three suns, frames plus a contact sheet.

Renders the built-in default terrain (:func:`landsight.scenes.procedural.generate`; a
study's default, 256 x 256 cells of 0.5 m) at sun elevations 10, 30 and 60 degrees, each
frame a one-sample study with the camera alone as ``landsight render`` runs it (the
study's camera: 512 x 512 pixels at 16 samples per pixel, 200 m up over the terrain's
centre; the world is built once and its sun moved) - sized to finish in seconds on two
cores. With the default 1.25 mrad IFOV the 512-pixel image spans 36.7 deg, so the
frame spans 133 m of the 128 m terrain and one pixel covers 0.25 m, two to the 0.5 m cell.
It writes ``camera_sun<EL>.exr`` / ``.png`` per elevation and ``contact_sheet.png``
(image, shadow mask and range per elevation) into a folder and prints that folder's
path as its last line.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from landsight.studies.cli.logs import progress_enabled
from landsight.studies.cli.render import (
    add_scene_options,
    check_out_dir,
    setup_backend,
    study_config,
)

#: Sun elevations of the demo, degrees (project choice: low, middle, high sun).
DEMO_ELEVATIONS_DEG = (10.0, 30.0, 60.0)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="default terrain at sun elevations 10/30/60 deg + "
                                    "contact sheet",
                       description="Render the default terrain at sun elevations "
                                   f"{', '.join(f'{e:g}' for e in DEMO_ELEVATIONS_DEG)} deg; "
                                   "the last line printed is the output folder.")
    add_scene_options(p, with_sun=False)
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: ./landsight-demo-<date>-<time>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


def contact_sheet(frames: list, elevations: list[float], path: Path) -> Path:
    """PNG grid: one row per frame with the DN image, the shadow mask and the range."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from landsight.renderers.frame import preview_8bit

    fig, axes = plt.subplots(len(frames), 3, figsize=(10.5, 3.3 * len(frames)),
                             squeeze=False, constrained_layout=True)
    for row, (frame, el) in zip(axes, zip(frames, elevations, strict=True), strict=True):
        row[0].imshow(preview_8bit(frame), cmap="gray", vmin=0, vmax=255)
        row[0].set_title(f"camera DN, sun {el:g} deg")
        row[1].imshow(np.where(frame.valid, frame.shadow, np.nan), cmap="gray_r", vmin=0,
                      vmax=1)
        row[1].set_title(f"shadow mask ({frame.shadow[frame.valid].mean():.0%} of terrain)")
        im = row[2].imshow(frame.range_m, cmap="viridis")
        row[2].set_title("range (m)")
        fig.colorbar(im, ax=row[2], shrink=0.8)
        for ax in row:
            ax.set_xticks([])
            ax.set_yticks([])
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from landsight.studies.cli.sample import sense_command
    from landsight.studies.cli.sections import threads_option
    from landsight.studies.sensors import write_product

    configs = [study_config(args, sun_elevation_deg=el) for el in DEMO_ELEVATIONS_DEG]
    out = check_out_dir(args.out or f"landsight-demo-{time.strftime('%Y%m%d-%H%M%S')}")
    steps = [f"sun {el:g} deg" for el in DEMO_ELEVATIONS_DEG] + ["sheet"]
    bar = tqdm(total=len(steps), desc="landsight demo", unit="step", file=sys.stderr,
               disable=args.no_progress or not progress_enabled())
    setup_backend(getattr(args, "variant", None), threads_option(args))
    frames, sensed = [], None
    for config, step in zip(configs, steps, strict=False):
        bar.set_postfix_str(step)
        # one-sample runs of the camera alone (as `landsight render`): the world is built
        # once and its sun moved for each elevation
        sensed = sense_command(config, None, {})
        frames.append(sensed.products[0].files["camera.exr"])
        bar.update()
    bar.set_postfix_str(steps[-1])
    out.mkdir(parents=True, exist_ok=True)
    for frame, el in zip(frames, DEMO_ELEVATIONS_DEG, strict=True):
        for suffix in (".exr", ".png"):
            write_product(out / f"camera_sun{el:02.0f}{suffix}", frame)
    sheet = contact_sheet(frames, list(DEMO_ELEVATIONS_DEG), out / "contact_sheet.png")
    bar.update()
    bar.close()
    from landsight.studies.cli.output import result, say

    terrain, camera = sensed.world.terrain, configs[0].sensors.camera
    frame = frames[0]
    altitude_m = float(frame.metadata["pose"]["z_m"])
    width_px = frame.dn.shape[1]
    from landsight.studies.config import build

    fov_x_deg = build.camera(camera).fov_x_deg
    say(args, f"terrain {terrain.name}: {terrain.shape[0]} x {terrain.shape[1]} cells of "
              f"{terrain.grid.cell_size_m:g} m; camera {width_px} px, "
              f"{fov_x_deg:.1f} deg, {altitude_m:.1f} m up; "
              f"{camera.spp} spp")
    say(args, f"contact sheet: {sheet}")
    say(args, str(out.resolve()))
    result(args, {"out": str(out.resolve()), "contact_sheet": str(sheet),
                  "frames": [str(out / f"camera_sun{el:02.0f}.exr")
                             for el in DEMO_ELEVATIONS_DEG],
                  "sun_elevations_deg": list(DEMO_ELEVATIONS_DEG), "terrain": terrain.name,
                  "altitude_m": altitude_m, "resolution_px": width_px,
                  "spp": camera.spp}, always=False)
    return 0
