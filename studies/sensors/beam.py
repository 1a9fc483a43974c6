"""Range sensors as sensors of a suite: a lidar or radar scan of the world
(:mod:`landsight.renderers.lidar`, :mod:`landsight.renderers.radar`), gridded into an
elevation map in the DEM's frame (:func:`landsight.hazard.elevation_map.elevation_from_scan`)
and its T-hazard map from the plane-fit slope and roughness (Howard & Seraji 2004,
section II-C; :func:`landsight.hazard.thazard.active_sensor_hazard`).
"""

from __future__ import annotations

import math
import warnings
from abc import abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.studies.config import build
from landsight.studies.config.sensors import LidarConfig, RadarConfig
from landsight.studies.sensors.base import Sensor, SensorProducts
from landsight.studies.sensors.footprint import check_sees_terrain

if TYPE_CHECKING:
    from landsight.hazard.elevation_map import ElevationMap
    from landsight.hazard.lander import LanderSpec
    from landsight.hazard.maps import HazardMap
    from landsight.studies.sensors.base import World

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


class BeamSensor(Sensor):
    """A scanning range sensor: subclasses name their beam model's builder and scan."""

    products: ClassVar = {"{name}.exr": "the range scan (ranges, hit points, returns)",
                          "{name}_elevation.tif": "the scan's elevation map (DEM's CRS)",
                          "{name}_hazard.exr": "the elevation map's T-hazard map (ground)"}

    @abstractmethod
    def model(self):
        """The sensor's beam model (:class:`landsight.renderers.beam_sensor.BeamSensor`)."""

    @abstractmethod
    def scan(self, world: World, pose: Pose, model, seed: int, mount):
        """Cast the scan (:class:`landsight.renderers.scan.Scan`)."""

    def view(self, pose: Pose) -> tuple[Pose, float, float]:
        fov_x, fov_y = self.model().field_of_view_deg
        return build.mount(self.section.mount).sensor_pose(pose), fov_x, fov_y

    def sense(self, world: World, pose: Pose, seed: int) -> SensorProducts:
        from landsight.fusion.sensors import SensorIntrinsics, SensorMapInput
        from landsight.hazard.elevation_map import elevation_from_scan

        sc, altitude = self.section, self.settings.altitude_m
        model = self.model()
        mount = build.mount(sc.mount)
        check_sees_terrain(self.name, world, pose, mount.sensor_pose(pose), altitude,
                           *model.field_of_view_deg)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # no-return scans: coverage says
            scan = self.scan(world, pose, model, seed, mount)
        scan.metadata["body"] = world.scene.sun.body  # provenance: a range needs no sun
        fov_x, _ = model.field_of_view_deg
        cell = sc.cell_size_m or elevation_cell_m(world.terrain.grid.cell_size_m, altitude,
                                                  fov_x, model.cols)
        if scan.coverage > 0:
            emap = elevation_from_scan(scan, cell_size_m=cell, reducer=sc.reducer,
                                       fill_holes=sc.fill_holes)
        else:
            # nothing seen: one UNKNOWN cell under the boresight, so that a blind sensor
            # does not stretch the common grid (and dilute coverage) over ground nobody saw
            try:
                cx, cy = scan.pose.ground_intercept(pose.z_m - altitude)
            except InputError:
                cx, cy = pose.x_m, pose.y_m
            emap = elevation_from_scan(scan, grid=GeoGrid.centered(1, 1, cell, cx, cy))
        hz = self.hazard_map(emap, world.lander)
        hz = type(hz)(value=hz.value, unknown=hz.unknown, grid=hz.grid, sensor=self.name,
                      layers={**hz.layers, "elevation_m": np.where(emap.unknown, np.nan,
                                                                   emap.elevation_m)},
                      metadata={**hz.metadata, "coverage": scan.coverage,
                                "altitude_m": altitude})
        intr = SensorIntrinsics(fov_x, model.rows, model.cols)
        inp = SensorMapInput(self.name, hz, pose=pose, intrinsics=intr, mount=mount,
                             altitude_m=altitude, certainty_rules=self.certainty_rule_set(),
                             context=self.settings.sun_context)
        files = {f"{self.name}.exr": scan, f"{self.name}_elevation.tif": emap,
                 f"{self.name}_hazard.exr": hz}
        return SensorProducts(self.name, files, inp, metadata={"coverage": scan.coverage})

    def hazard_map(self, measured: ElevationMap, lander: LanderSpec) -> HazardMap:
        """The plane-fit T-hazard map of the elevation map; an all-UNKNOWN map, with a
        note, where the sensor saw nothing or less than one plane-fit window."""
        from landsight.hazard.maps import HazardMap
        from landsight.hazard.thazard import active_sensor_hazard

        emap = measured
        note = "no return in the range window" if emap.unknown.all() else None
        noise = None
        if self.section.roughness_beyond_noise:
            from landsight.hazard.noise_roughness import cell_noise_m

            # the sensor's own noise model at its range (vertical ~ range noise near nadir)
            model = self.model()
            sigma_r = model.noise_m + getattr(model, "noise_range_frac", 0.0) * (
                self.settings.altitude_m)
            noise = cell_noise_m(sigma_r, emap.count)
        if note is None:
            try:
                return active_sensor_hazard(emap.elevation_m, emap.unknown, emap.grid, lander,
                                            rule_base=self.terrain_rules(), sensor=self.name,
                                            keep_strengths=False, noise_m=noise)
            except InputError as exc:
                if exc.field != "window_m":
                    raise
                note = f"saw less ground than one plane-fit window ({exc.message})"
        # the sensor knows nothing here: an all-UNKNOWN map, said so
        return HazardMap(np.zeros(emap.grid.shape, np.float32), np.ones(emap.grid.shape, bool),
                         emap.grid, sensor=self.name, metadata={"note": note})


class LidarSensor(BeamSensor):
    """The study's flash lidar (``[sensors.lidar]``)."""

    config_model: ClassVar = LidarConfig
    default_terrain_rules: ClassVar = "table1"

    def model(self):
        return build.lidar(self.section)

    def scan(self, world: World, pose: Pose, model, seed: int, mount):
        from landsight.renderers.lidar import scan_lidar

        return scan_lidar(world.scene, pose, model, seed=seed, mount=mount)


class RadarSensor(BeamSensor):
    """The study's radar altimeter array (``[sensors.radar]``)."""

    config_model: ClassVar = RadarConfig
    default_terrain_rules: ClassVar = "radar"

    def model(self):
        return build.radar(self.section)

    def scan(self, world: World, pose: Pose, model, seed: int, mount):
        from landsight.renderers.radar import scan_radar

        return scan_radar(world.scene, pose, model, seed=seed, mount=mount)
