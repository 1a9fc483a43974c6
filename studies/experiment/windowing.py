"""The window of a large DEM that a study sample reads: what its sensors can see.

Issue 17, point 5 (:mod:`landsight.scenes.dem_window`). A sample of a study on a DEM read
by window (more than 4096^2 posts, or ``terrain.dem_read = "window"``) reads only the
box around the ground footprints of **every** configured sensor (camera, lidar and
radar, whether in the suite or not) from the spacecraft's pose, plus a margin of 10 %,
the lander's footprint (the contact truth of a cell needs the ground under the whole
lander), the attitude jitter (three sigma at the sensor's height) and, for a descent,
the ground the spacecraft can cover on its way down (drift and lateral speed over the
descent's duration; the footprints are taken at its start altitude, the widest).

Sharing worlds (a project choice): the world cache (:mod:`landsight.studies.experiment.world`) is
keyed by the window as well as by :class:`landsight.studies.experiment.world.WorldConfig`. Samples
that differ only in what does not move or widen a footprint (sun, rules, suite, truth
model, lander, fusion, ...) get the same window and share one world, so paired
comparisons score the same truth; samples of an altitude or position sweep get windows
of their own (snapped to 256-cell blocks, so close poses still share) instead of one
window around the sweep's whole envelope, which could pass the window limit and force
a coarser read on every sample.
"""

from __future__ import annotations

import math

from landsight.scenes.dem_window import DemWindow, LargeDem, TerrainSite, View, large_dem
from landsight.scenes.pose import Attitude, Pose
from landsight.studies.config.study import StudyConfig, TerrainConfig

#: Attitude jitter margin, in standard deviations.
JITTER_SIGMAS = 3.0


def large_dem_of(cfg: TerrainConfig) -> LargeDem | None:
    """The terrain section's DEM as a :class:`~landsight.scenes.dem_window.LargeDem` when it
    is read by window, else None (procedural, or a DEM read whole)."""
    if cfg.dem is None:
        return None
    return large_dem(cfg.dem, read=cfg.dem_read)


def study_views(config: StudyConfig, site: TerrainSite) -> list[View]:
    """The views of every sensor of ``config`` (:func:`landsight.studies.sensors.
    configured_sensors`) from its spacecraft pose (nominal attitude; at the descent's start
    altitude), positions per ``coordinates``."""
    sc = config.spacecraft
    x, y = sc.x_m, sc.y_m
    if config.coordinates != "world":
        cx, cy = site.center_m
        x, y = x + cx, y + cy
    altitude = sc.altitude_m if config.descent is None else config.descent.start_altitude_m
    craft = Pose(x, y, site.reference_elevation_m + altitude,
                 Attitude(sc.roll_deg, sc.pitch_deg, sc.yaw_deg))
    from landsight.studies.sensors import configured_sensors

    # every configured sensor, not only this suite's: samples of other suites share the
    # window, so that they share one world (common random numbers)
    return [View(*sensor.view(craft), sensor.name) for sensor in configured_sensors(config)]


def study_margin_m(config: StudyConfig) -> float:
    """Metres added around the footprints (module docstring): lander, jitter, descent."""
    sc = config.spacecraft
    altitude = sc.altitude_m if config.descent is None else config.descent.start_altitude_m
    margin = config.lander.spec().footprint_m
    if sc.attitude_jitter_deg > 0:
        margin += altitude * math.tan(math.radians(JITTER_SIGMAS * sc.attitude_jitter_deg))
    d = config.descent
    if d is not None:
        duration_s = (d.start_altitude_m - d.end_altitude_m) / d.descent_rate_m_s
        margin += duration_s * (math.hypot(d.drift_x_m_s, d.drift_y_m_s)
                                + d.max_lateral_speed_m_s)
    return margin


def study_window(config: StudyConfig) -> DemWindow | None:
    """The window a sample of ``config`` reads, or None where it reads its terrain whole.

    Raises
    ------
    InputError
        Naming ``spacecraft.x_m``: the sensors' footprints miss the DEM.
    """
    big = large_dem_of(config.terrain)
    if big is None:
        return None
    return big.window(study_views(config, big.site), margin_m=study_margin_m(config),
                      field="spacecraft.x_m")
