"""Calibration cases: the suites, and what one case's scans give the fits.

A case (:class:`Case`) is a terrain (procedural kind and seed, or a window of a real DEM
at a post spacing, with rocks added where the DEM is coarser than the lander), one lidar
and one radar frame from ``altitude_m`` (the lidar with range noise ``noise_m``) and the
lander-contact truth (:mod:`landsight.hazard.truth`). :func:`case_data` scans it once
(the study pipeline's scans, gridded at each sensor's beam spacing, noise-aware
roughness) and keeps, per sensor, only the plane-fit characteristics and the truth on the
sensor's grid, so that the fits (:mod:`landsight.studies.calibration.lidar`,
:mod:`landsight.studies.calibration.radar`) score every candidate without scanning again.

The calibration suite is procedural only (the five kinds, a hills mixture whose
landable ground slopes up to the tilt limit, and a rock mixture at fine posts where rocks
are resolved shapes); the held-out suite shares no seed with it
and adds rock and relief mixtures of other kinds and every real DEM given (two fixed windows of
:data:`DEM_WINDOW_M` per DEM - its centre and a quarter of its extent south-east of it -
at each post spacing of :data:`DEM_POSTS_M`, refined by cubic splines where finer than
the DEM, with Golombek-Rapp rocks of abundance :data:`DEM_ROCK_ABUNDANCE` where the DEM's
cells are coarser than the lander). Real terrain is never fitted on.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from landsight.hazard.lander import LanderSpec

if TYPE_CHECKING:  # for annotations only
    from landsight.hazard.elevation_map import ElevationMap
    from landsight.scenes.grid import GeoGrid

#: Lidar of the calibration: 96^2 beams over 20 deg, 0.37-0.73 m between beams from
#: 100-200 m (0.55 m at the held-out 150 m), about half the smallest rock taller than the
#: default lander's clearance (1 m: rocks are about half as tall as wide), so that the
#: hazards are resolved; a coarser lidar's decision is one the calibration cannot
#: promise for.
LIDAR_BEAMS = 96
LIDAR_FOV_DEG = 20.0
#: The hills mixture of both suites: relief of this RMS slope (deg at one cell), whose
#: 4 m plane-fit slopes span the landable range up to the tilt limit as real terrain's do
#: (the other kinds' landable ground is flat within 4-5 deg).
HILLS_RELIEF_DEG = 10.0
TERRAIN_CELLS = 384
TERRAIN_CELL_M = 0.5
#: The fine-rock mixture of the calibration suite: rocks of this abundance on the default
#: kind at this cell (m), where a rock is a shape of many posts rather than the one or two
#: cells of a 0.5 m terrain, so that the fit sees resolved rocks below the clearance
#: (which real ground at fine posts is full of) as well as the hazards.
FINE_CELL_M = 0.2
FINE_ROCKS_K = 0.1
#: Lidar range noise levels (m) of both suites; targets are stated per level.
NOISE_LEVELS_M = (0.03, 0.05, 0.10)
#: Real DEMs: the side of a held-out window (m), its post spacings (m), and the rock
#: abundance added where the DEM's cells are coarser than the lander (a rocky but
#: ordinary site: Golombek et al. 2003 find k of 0.05-0.2 at the Mars landing sites).
DEM_WINDOW_M = 96.0
DEM_POSTS_M = (0.2, 0.5, 1.0)
DEM_ROCK_ABUNDANCE = 0.12
#: Window centres as fractions of the DEM's smaller extent, from its centre (x, y).
DEM_WINDOW_OFFSETS = ((0.0, 0.0), (0.25, -0.25))


@dataclass(frozen=True)
class Case:
    """One calibration or validation case."""

    kind: str
    seed: int
    altitude_m: float
    noise_m: float
    rocks_k: float | None = None  # a mixture: this rock abundance added to the kind
    relief_deg: float | None = None  # a mixture: this RMS relief slope instead of the kind's
    cell_m: float | None = None  # a procedural terrain's cell (None: TERRAIN_CELL_M)
    dem: str | None = None
    post_m: float | None = None  # a DEM's post spacing (None: its own)
    offset: tuple[float, float] = (0.0, 0.0)  # a DEM window's centre (DEM_WINDOW_OFFSETS)

    @property
    def terrain(self) -> str:
        """The terrain the targets are reported per (a kind, a mixture, a DEM at a post
        spacing), without the noise level."""
        if self.dem:
            post = f" {self.post_m:g} m" if self.post_m else ""
            return f"dem:{Path(self.dem).parent.name}{post}"
        return self.kind + (f"+rocks{self.rocks_k:g}" if self.rocks_k else "") + (
            f"+relief{self.relief_deg:g}" if self.relief_deg else "") + (
            f" {self.cell_m:g} m" if self.cell_m else "")

    @property
    def group(self) -> str:
        """Terrain and lidar noise level: the unit every target is stated for."""
        return f"{self.terrain} @{self.noise_m:g} m"

    @property
    def label(self) -> str:
        where = f" window {self.offset}" if self.dem else f" seed={self.seed}"
        return f"{self.terrain}{where} h={self.altitude_m:g} m noise={self.noise_m:g} m"


KINDS = ("default", "rockfield", "craters", "cliff", "flat")


def calibration_suite() -> list[Case]:
    """Every kind, the hills mixture and the fine-rock mixture, two seeds, two
    altitudes, three noise levels (84 cases)."""
    cases = [Case(k, s, a, n) for k in KINDS for s in (11, 12) for a in (100.0, 200.0)
             for n in NOISE_LEVELS_M]
    cases += [Case("default", s, a, n, relief_deg=HILLS_RELIEF_DEG) for s in (11, 12)
              for a in (100.0, 200.0) for n in NOISE_LEVELS_M]
    return cases + [Case("default", s, a, n, rocks_k=FINE_ROCKS_K, cell_m=FINE_CELL_M)
                    for s in (11, 12) for a in (100.0, 200.0) for n in NOISE_LEVELS_M]


def held_out_suite(dems: Sequence[str | Path] = ()) -> list[Case]:
    """Other seeds, rock mixtures of two other kinds, and the real DEMs (module
    docstring), at every noise level."""
    cases = [Case(k, s, 150.0, n) for k in KINDS for s in (21, 22) for n in NOISE_LEVELS_M]
    cases += [Case(kind, seed, 150.0, n, rocks_k=k) for kind, seed, k in
              (("craters", 23, 0.12), ("cliff", 24, 0.08)) for n in NOISE_LEVELS_M]
    cases += [Case("craters", 25, 150.0, n, relief_deg=HILLS_RELIEF_DEG) for n in NOISE_LEVELS_M]
    cases += [Case("dem", 0, 150.0, n, dem=str(Path(d).resolve()), post_m=p, offset=o)
              for d in dems for p in DEM_POSTS_M for o in DEM_WINDOW_OFFSETS
              for n in NOISE_LEVELS_M]
    return cases


def quick_suites() -> tuple[list[Case], list[Case]]:
    """A small calibration and held-out pair (tests, trial runs)."""
    cal = [Case(k, 11, 150.0, n) for k in ("default", "rockfield", "flat") for n in (0.03, 0.10)]
    held = [Case(k, 21, 150.0, n) for k in ("default", "rockfield") for n in NOISE_LEVELS_M]
    return cal, held


@dataclass(frozen=True, eq=False)
class SensorData:
    """One sensor's plane-fit characteristics, contact truth and masks on its grid.

    ``roughness_m`` is the largest residual as measured (0 where UNKNOWN);
    :meth:`roughness_beyond` takes the part a noise allowance of ``k`` sigmas does not
    explain (:mod:`landsight.hazard.noise_roughness`), the roughness the T map sees.
    """

    slope_deg: np.ndarray
    roughness_m: np.ndarray
    unknown: np.ndarray
    truth_safe: np.ndarray
    evaluated: np.ndarray  # truth known and the map knows the whole footprint
    grid: GeoGrid
    elevation: ElevationMap | None = field(repr=False, default=None)
    noise: np.ndarray | None = field(repr=False, default=None)
    window_cells: int = 0

    def roughness_beyond(self, k_sigma: float) -> np.ndarray:
        """Roughness beyond ``k_sigma`` noise sigmas (as measured without noise)."""
        from landsight.hazard.noise_roughness import roughness_beyond_noise

        if self.noise is None:
            return self.roughness_m
        r = roughness_beyond_noise(self.roughness_m, self.noise, self.window_cells,
                                   k_sigma=k_sigma)
        return np.where(self.unknown, 0.0, r)


@dataclass(frozen=True, eq=False)
class CaseData:
    """A case's lidar and radar data, and the terrain's own map (``dem``: the DEM itself
    as a perfect range sensor would see it, no noise, every post)."""

    case: Case
    lidar: SensorData
    radar: SensorData
    dem: SensorData


def case_terrain(case: Case, lander: LanderSpec):
    """The case's terrain (module docstring)."""
    from landsight.scenes.procedural import generate

    if case.dem:
        return dem_window_terrain(case, lander)
    over: dict = {}
    if case.rocks_k:
        from landsight.scenes.rocks import RockPopulation

        over["rocks"] = RockPopulation(k=case.rocks_k)
    if case.relief_deg:
        over["relief"] = {"rms_slope_deg": case.relief_deg}
    return generate(case.kind, seed=case.seed, size_cells=TERRAIN_CELLS,
                    cell_size_m=case.cell_m or TERRAIN_CELL_M, **over)


def dem_window_terrain(case: Case, lander: LanderSpec):
    """A window of the case's DEM at its post spacing, with rocks where the DEM is
    coarser than the lander's footprint."""
    from landsight.scenes.dem import dem_info, load_dem
    from landsight.scenes.detail import SubDemDetail, add_detail

    grid = dem_info(case.dem).grid
    cx, cy = grid.center_m
    ext = min(grid.width_m, grid.height_m)
    x, y = cx + case.offset[0] * ext, cy + case.offset[1] * ext
    half = 0.5 * DEM_WINDOW_M
    terrain = load_dem(case.dem, window=(x - half, y - half, x + half, y + half))
    coarse = terrain.grid.cell_size_m > lander.footprint_m
    refine = case.post_m if case.post_m and case.post_m < terrain.grid.cell_size_m else None
    detail = SubDemDetail(DEM_ROCK_ABUNDANCE if coarse else None, None, refine)
    with warnings.catch_warnings():
        # by design: the rocks a coarse post can hold (those that matter to the lander)
        warnings.filterwarnings("ignore", message="landsight: rock abundance")
        return add_detail(terrain, detail, seed=case.seed)


def _sensor_data(scan, model, case: Case, terrain, truth, lander: LanderSpec, fov_deg: float,
                 noise_sigma_m: float) -> SensorData:
    from landsight.fusion.resample import resample_map
    from landsight.fusion.site import disc_kernel, footprint_minimum
    from landsight.hazard.elevation_map import elevation_from_scan
    from landsight.hazard.noise_roughness import cell_noise_m
    from landsight.hazard.terrain_features import terrain_features
    from landsight.studies.sensors.beam import elevation_cell_m

    cell = elevation_cell_m(terrain.grid.cell_size_m, case.altitude_m, fov_deg, model.cols)
    emap = elevation_from_scan(scan, cell_size_m=cell)
    f = terrain_features(emap.elevation_m, cell, window_m=lander.footprint_m,
                         unknown=emap.unknown)
    noise = cell_noise_m(noise_sigma_m, emap.count)
    rough = np.where(f.unknown, 0.0, f.roughness_m)
    on_grid = resample_map(truth.binary, emap.grid, "nearest")
    truth_known = ~on_grid.unknown
    kernel = disc_kernel(lander.footprint_m, cell)
    whole = footprint_minimum((~f.unknown).astype(np.float32), kernel, 0.0) > 0.5
    return SensorData(f.slope_deg, rough, f.unknown, truth_known & (on_grid.value > 127.5),
                      truth_known & whole, emap.grid, elevation=emap, noise=noise,
                      window_cells=f.window_cells)


def case_data(case: Case, lander: LanderSpec) -> CaseData:
    """Scan the case's terrain with the lidar and the radar and compute what the fits
    need (module docstring)."""
    import warnings

    from landsight.hazard.truth import ground_truth
    from landsight.renderers.lidar import LidarModel, scan_lidar
    from landsight.renderers.radar import RadarModel, scan_radar
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose

    terrain = case_terrain(case, lander)
    truth = ground_truth(terrain, lander)
    ts = build_scene(terrain)
    cx, cy = terrain.grid.center_m
    ground = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    pose = Pose(cx, cy, ground + case.altitude_m)
    lidar = LidarModel(rows=LIDAR_BEAMS, cols=LIDAR_BEAMS, fov_x_deg=LIDAR_FOV_DEG,
                       fov_y_deg=LIDAR_FOV_DEG, noise_m=case.noise_m)
    radar = RadarModel()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # beams off the terrain
        lscan = scan_lidar(ts, pose, lidar, seed=case.seed)
        rscan = scan_radar(ts, pose, radar, seed=case.seed)
    lid = _sensor_data(lscan, lidar, case, terrain, truth, lander, LIDAR_FOV_DEG, case.noise_m)
    rad_fov, _ = radar.field_of_view_deg
    rad_sigma = radar.noise_m + radar.noise_range_frac * case.altitude_m
    rad = _sensor_data(rscan, radar, case, terrain, truth, lander, rad_fov, rad_sigma)
    return CaseData(case, lid, rad, _dem_data(terrain, truth, lander))


def _dem_data(terrain, truth, lander: LanderSpec) -> SensorData:
    """The terrain's own plane-fit characteristics and truth on its grid (the T map of
    ``landsight hazard --dem``: no noise allowance)."""
    from landsight.fusion.site import disc_kernel, footprint_minimum
    from landsight.hazard.elevation_map import ElevationMap
    from landsight.hazard.terrain_features import terrain_features

    g = terrain.grid
    unknown = terrain.nodata_mask
    f = terrain_features(terrain.elevation_m, g.cell_size_m, window_m=lander.footprint_m,
                         unknown=unknown)
    kernel = disc_kernel(lander.footprint_m, g.cell_size_m)
    whole = footprint_minimum((~f.unknown).astype(np.float32), kernel, 0.0) > 0.5
    emap = ElevationMap(terrain.elevation_m, unknown, np.zeros(g.shape, bool),
                        (~unknown).astype(np.int32), g)
    return SensorData(f.slope_deg, np.where(f.unknown, 0.0, f.roughness_m), f.unknown,
                      truth.safe, ~truth.unknown & whole, g, elevation=emap, noise=None,
                      window_cells=f.window_cells)
