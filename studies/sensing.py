"""Each sensor of the suite images the world: the sensor registry of a study.

:data:`SENSORS` maps a sensor name to the function that renders or scans it from the
spacecraft's pose, writes its products into the sample folder and returns its
:class:`landsight.fusion.sensors.SensorMapInput` for the fusion. A fourth sensor is one
function here (or in a module of its own, registered here) plus its config section
(:mod:`landsight.studies.config`) and certainty rules (``fusion/rules/``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.scenes.terrain import Terrain
from landsight.studies import build
from landsight.studies.config import StudyConfig

if TYPE_CHECKING:  # the renderers and the hazard stack load on first use, not on import
    from landsight.fusion.sensors import SensorMapInput
    from landsight.renderers.camera import CameraFrame
from landsight.studies.world import World

#: A lidar/radar elevation cell spans this many beam spacings on the ground (project default).
CELLS_PER_BEAM_SPACING = 1.0


def elevation_cell_m(terrain_cell_m: float, altitude_m: float, fov_deg: float,
                     beams: int) -> float:
    """The default elevation-map cell of a lidar or radar scan: its beams' ground spacing.

    Finer cells than the beams' spacing leave most cells without a point (and the hazard
    map of such a grid empty); finer than the terrain's cells resolve nothing more.

    Parameters
    ----------
    terrain_cell_m : float
        The terrain's cell size, metres.
    altitude_m : float
        The sensor's height above the ground, metres.
    fov_deg : float
        The full field of view across ``beams``, degrees.
    beams : int
        Beams across that field of view.

    Returns
    -------
    float
        ``max(terrain_cell_m, CELLS_PER_BEAM_SPACING * 2 altitude tan(fov / 2) / beams)``,
        metres (the nadir spacing on flat ground).
    """
    spacing_m = 2 * altitude_m * math.tan(math.radians(fov_deg) / 2) / beams
    return max(terrain_cell_m, CELLS_PER_BEAM_SPACING * spacing_m)


def _rules_ref(name_or_path: str) -> str | Path:
    """A shipped rule base name stays a name; anything with a suffix is a file path."""
    return Path(name_or_path) if name_or_path.endswith(".toml") else name_or_path


def _odd(n: float) -> int:
    k = max(3, int(round(n)))
    return k if k % 2 else k + 1


def _sun_context(config: StudyConfig) -> dict:
    """The sun direction, for certainty rules that take it (the sun-aware camera's local
    incidence, :func:`landsight.fusion.multisensor.fuse_sensors`)."""
    return {"sun_elevation_deg": config.sun.elevation_deg,
            "sun_azimuth_deg": config.sun.azimuth_deg}


def _check_sees_terrain(name: str, config: StudyConfig, ts, sc_pose: Pose, pose: Pose,
                        fov_x_deg: float, fov_y_deg: float) -> None:
    """One line, before any rendering, when a sensor's footprint misses the terrain."""
    from landsight.scenes.dem_window import terrain_site
    from landsight.scenes.footprint import check_footprint_on_terrain

    ground_z = sc_pose.z_m - config.spacecraft.altitude_m  # the median terrain height
    check_footprint_on_terrain(name, pose, fov_x_deg, fov_y_deg, ground_z,
                               terrain_site(ts.terrain).bounds)


def _camera(config: StudyConfig, ts, sc_pose: Pose, seed: int, sdir: Path, lander,
            truth=None):
    from landsight.fusion.certainty import rule_set_name
    from landsight.fusion.sensors import SensorMapInput
    from landsight.hazard.thazard import camera_hazard
    from landsight.renderers.camera import render_frame
    from landsight.renderers.frame import write_frame, write_preview_png
    from landsight.studies.mapfiles import write_hazard_map

    cc = config.sensors.camera
    cam = build.camera(cc)
    mount = build.mount(cc.mount)
    pose = mount.sensor_pose(sc_pose)
    fov_y = math.degrees(2 * math.atan(cam.tan_half_fov_x * cam.height_px / cam.width_px))
    _check_sees_terrain("camera", config, ts, sc_pose, pose, cam.fov_x_deg, fov_y)
    frame = render_frame(ts, cam, pose, sensor=build.sensor(cc),
                         settings=build.render_settings(cc, seed), noise=build.noise(cc),
                         optics=build.optics(cc, seed), exposure=build.exposure(cc))
    if truth is not None:  # truth_safe / truth_hazard in image space, for image models
        from landsight.studies.frame_truth import frame_with_truth

        frame = frame_with_truth(frame, truth)
    write_frame(frame, sdir / "camera.exr", compression=config.output.exr_compression)
    write_preview_png(frame, sdir / "camera.png")
    # eq. 1 window: the lander footprint in pixels at the on-board altitude (nadir GSD)
    gsd_m = config.spacecraft.altitude_m * cam.ifov_mrad * 1e-3
    window_px = _odd((cc.window_m or lander.footprint_m) / gsd_m)
    image_grid = frame.image_grid()
    try:
        hz = camera_hazard(frame.dn, image_grid, unknown=~frame.valid,
                           window_px=window_px, lander=lander, sensor="camera",
                           rule_base=_rules_ref(config.rules.camera),
                           keep_strengths=False)
    except InputError as exc:  # name the study key, not the function's argument
        key = {"window_px": "sensors.camera.window_m", "window_m": "sensors.camera.window_m",
               "intensity": "sensors.camera", "intensity_scale": "sensors.camera"}
        if exc.field in key:
            raise InputError(key[exc.field], exc.message) from None
        raise
    # the altitude travels with the map, so that `landsight fuse` takes it on its own
    hz = dataclasses.replace(hz, metadata={**hz.metadata,
                                           "altitude_m": config.spacecraft.altitude_m})
    write_hazard_map(sdir / "camera_hazard.exr", hz, compression=config.output.exr_compression)
    inp = SensorMapInput("camera", hz, pose=sc_pose, mount=mount,
                         altitude_m=config.spacecraft.altitude_m,
                         certainty_rules=rule_set_name("camera", config.rules.certainty),
                         context=_sun_context(config))
    return inp, frame


def _active(name: str, config: StudyConfig, ts, sc_pose: Pose, seed: int, sdir: Path,
            lander, terrain: Terrain):
    import warnings

    from landsight.fusion.certainty import rule_set_name
    from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
    from landsight.hazard.elevation_map import elevation_from_scan
    from landsight.hazard.maps import HazardMap
    from landsight.hazard.thazard import active_sensor_hazard
    from landsight.renderers.scan import write_scan
    from landsight.studies.mapfiles import write_elevation_map, write_hazard_map

    if name == "lidar":
        from landsight.renderers.lidar import scan_lidar

        lc = config.sensors.lidar
        model = build.lidar(lc)
        scan_fn, cell_cfg, mount_cfg = scan_lidar, lc.cell_size_m, lc.mount
        rules, beyond_noise = config.rules.lidar, lc.roughness_beyond_noise
    else:
        from landsight.renderers.radar import scan_radar

        rc = config.sensors.radar
        model = build.radar(rc)
        scan_fn, cell_cfg, mount_cfg = scan_radar, rc.cell_size_m, rc.mount
        rules, beyond_noise = config.rules.radar, rc.roughness_beyond_noise
    mount = build.mount(mount_cfg)
    _check_sees_terrain(name, config, ts, sc_pose, mount.sensor_pose(sc_pose),
                        *model.field_of_view_deg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # no-return scans: coverage says it
        scan = scan_fn(ts, sc_pose, model, seed=seed, mount=mount)
    write_scan(sdir / f"{name}.exr", scan, compression=config.output.exr_compression)
    fov_x, _ = model.field_of_view_deg
    cell = cell_cfg or elevation_cell_m(terrain.grid.cell_size_m, config.spacecraft.altitude_m,
                                        fov_x, model.cols)
    if scan.coverage > 0:
        emap = elevation_from_scan(scan, cell_size_m=cell)
    else:
        # nothing seen: one UNKNOWN cell under the boresight, so that a blind sensor does
        # not stretch the common grid (and dilute coverage) over ground nobody saw
        try:
            cx, cy = scan.pose.ground_intercept(sc_pose.z_m - config.spacecraft.altitude_m)
        except InputError:
            cx, cy = sc_pose.x_m, sc_pose.y_m
        emap = elevation_from_scan(scan, grid=GeoGrid.centered(1, 1, cell, cx, cy))
    write_elevation_map(sdir / f"{name}_elevation.tif", emap,
                        crs=terrain.metadata.get("crs_wkt") or None)
    note = "no return in the range window" if emap.unknown.all() else None
    noise = None
    if beyond_noise:
        from landsight.hazard.noise_roughness import cell_noise_m

        # the sensor's own noise model at its range (vertical ~ range noise near nadir)
        sigma_r = model.noise_m + getattr(model, "noise_range_frac", 0.0) * (
            config.spacecraft.altitude_m)
        noise = cell_noise_m(sigma_r, emap.count)
    if note is None:
        try:
            hz = active_sensor_hazard(emap.elevation_m, emap.unknown, emap.grid, lander,
                                      rule_base=_rules_ref(rules), sensor=name,
                                      keep_strengths=False, noise_m=noise)
        except InputError as exc:
            if exc.field != "window_m":
                raise
            note = f"saw less ground than one plane-fit window ({exc.message})"
    if note is not None:  # the sensor knows nothing here: an all-UNKNOWN map, said so
        hz = HazardMap(np.zeros(emap.grid.shape, np.float32), np.ones(emap.grid.shape, bool),
                       emap.grid, sensor=name, metadata={"note": note})
    hz = type(hz)(value=hz.value, unknown=hz.unknown, grid=hz.grid, sensor=name,
                  layers={**hz.layers, "elevation_m": np.where(emap.unknown, np.nan,
                                                               emap.elevation_m)},
                  metadata={**hz.metadata, "coverage": scan.coverage,
                            "altitude_m": config.spacecraft.altitude_m})
    write_hazard_map(sdir / f"{name}_hazard.exr", hz, compression=config.output.exr_compression)
    intr = SensorIntrinsics(fov_x, model.rows, model.cols)
    return SensorMapInput(name, hz, pose=sc_pose, intrinsics=intr, mount=mount,
                          altitude_m=config.spacecraft.altitude_m,
                          certainty_rules=rule_set_name(name, config.rules.certainty),
                          context=_sun_context(config))


@dataclass(frozen=True)
class Sensed:
    """One sensor's result: its map input for the fusion, and the camera frame (camera
    only; the step scores the shadow truth with it)."""

    input: SensorMapInput
    camera_frame: CameraFrame | None = None


def sense_camera(config: StudyConfig, world: World, sc_pose: Pose, seed: int,
                 out: Path) -> Sensed:
    """Render the camera frame (with the world's truth in image space, ``truth_safe`` and
    ``truth_hazard``) and its T-hazard map (image space)."""
    inp, frame = _camera(config, world.scene, sc_pose, seed, out, world.lander, world.truth)
    return Sensed(inp, frame)


def sense_lidar(config: StudyConfig, world: World, sc_pose: Pose, seed: int,
                out: Path) -> Sensed:
    """Scan the lidar and grid its elevation map and T-hazard map (ground)."""
    return Sensed(_active("lidar", config, world.scene, sc_pose, seed, out, world.lander,
                          world.terrain))


def sense_radar(config: StudyConfig, world: World, sc_pose: Pose, seed: int,
                out: Path) -> Sensed:
    """Scan the radar and grid its elevation map and T-hazard map (ground)."""
    return Sensed(_active("radar", config, world.scene, sc_pose, seed, out, world.lander,
                          world.terrain))


#: The sensors a suite may name, in the config's spelling.
SENSORS = {"camera": sense_camera, "lidar": sense_lidar, "radar": sense_radar}
