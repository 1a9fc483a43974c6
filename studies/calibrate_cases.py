"""Calibration cases of the Table I fit: the suites, and what one case's scan gives the fit.

A case (:class:`Case`) is a terrain (procedural kind and seed, or a real DEM), one lidar
frame from ``altitude_m`` with range noise ``noise_m`` and the lander-contact truth
(:mod:`landsight.hazard.truth`); :func:`case_data` scans it once (the study pipeline's
scan, gridding at the beam spacing and noise-aware roughness) and keeps only the plane-fit
characteristics, so that :func:`landsight.studies.calibrate.fit` scores every candidate
set shape without scanning again. The calibration suite and the held-out suite share no
seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from landsight.hazard.lander import LanderSpec

if TYPE_CHECKING:  # for annotations only
    from landsight.hazard.elevation_map import ElevationMap
    from landsight.scenes.grid import GeoGrid

#: Lidar of the calibration (the study defaults but a 30 deg field of view).
LIDAR_BEAMS = 96
LIDAR_FOV_DEG = 30.0
TERRAIN_CELLS = 384
TERRAIN_CELL_M = 0.5


@dataclass(frozen=True)
class Case:
    """One calibration or validation case."""

    kind: str
    seed: int
    altitude_m: float
    noise_m: float
    rocks_k: float | None = None  # a mixture: this rock abundance added to the kind
    dem: str | None = None

    @property
    def label(self) -> str:
        what = f"dem:{Path(self.dem).parent.name}" if self.dem else self.kind
        mix = f"+rocks{self.rocks_k:g}" if self.rocks_k else ""
        return f"{what}{mix} seed={self.seed} h={self.altitude_m:g} m noise={self.noise_m:g} m"

    @property
    def group(self) -> str:
        """Terrain kind the targets are reported per."""
        if self.dem:
            return f"dem:{Path(self.dem).parent.name}"
        return self.kind + (f"+rocks{self.rocks_k:g}" if self.rocks_k else "")


KINDS = ("default", "rockfield", "craters", "cliff", "flat")


def calibration_suite() -> list[Case]:
    """Every kind, two seeds, two altitudes, three noise levels (60 cases)."""
    return [Case(k, s, a, n) for k in KINDS for s in (11, 12) for a in (100.0, 200.0)
            for n in (0.03, 0.05, 0.10)]


def held_out_suite(dems: Sequence[str | Path] = ()) -> list[Case]:
    """Other seeds at the default noise (and 0.03/0.10 for the false-alarm ratio), rock
    mixtures of two other kinds, and real DEMs (e.g. the Gale HiRISE DEM) if given."""
    cases = [Case(k, s, 150.0, n) for k in KINDS for s in (21, 22) for n in (0.03, 0.05, 0.10)]
    cases += [Case("craters", 23, 150.0, 0.05, rocks_k=0.12),
              Case("cliff", 24, 150.0, 0.05, rocks_k=0.08)]
    cases += [Case("dem", 0, 150.0, 0.05, dem=str(Path(d).resolve())) for d in dems]
    return cases


@dataclass(frozen=True, eq=False)
class CaseData:
    """A case's plane-fit characteristics, contact truth and masks on the lidar grid."""

    case: Case
    slope_deg: np.ndarray
    roughness_m: np.ndarray
    unknown: np.ndarray
    truth_safe: np.ndarray
    evaluated: np.ndarray  # truth known and the lidar map knows the whole footprint
    grid: GeoGrid
    elevation: ElevationMap | None = field(repr=False, default=None)
    noise: np.ndarray | None = field(repr=False, default=None)


def _terrain(case: Case):
    from landsight.scenes.procedural import generate
    from landsight.scenes.source import load_terrain

    if case.dem:
        return load_terrain(dem=case.dem)
    over = {"rocks": {"k": case.rocks_k}} if case.rocks_k else {}
    if case.rocks_k and case.kind in ("craters", "cliff"):
        from landsight.scenes.rocks import RockPopulation

        over = {"rocks": RockPopulation(k=case.rocks_k)}
    return generate(case.kind, seed=case.seed, size_cells=TERRAIN_CELLS,
                    cell_size_m=TERRAIN_CELL_M, **over)


def case_data(case: Case, lander: LanderSpec, window_fraction: float = 1.0) -> CaseData:
    """Scan the case's terrain and compute what the fit needs (see module docstring);
    the plane-fit window is ``window_fraction`` of the lander footprint."""
    from landsight.fusion.resample import resample_map
    from landsight.fusion.site import disc_kernel, footprint_minimum
    from landsight.hazard.elevation_map import elevation_from_scan
    from landsight.hazard.noise_roughness import cell_noise_m, roughness_beyond_noise
    from landsight.hazard.terrain_features import terrain_features
    from landsight.hazard.truth import ground_truth
    from landsight.renderers.lidar import LidarModel, scan_lidar
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose
    from landsight.studies.sensing import elevation_cell_m

    terrain = _terrain(case)
    truth = ground_truth(terrain, lander)
    ts = build_scene(terrain)
    cx, cy = terrain.grid.center_m
    ground = float(np.median(terrain.elevation_m[terrain.valid_mask]))
    model = LidarModel(rows=LIDAR_BEAMS, cols=LIDAR_BEAMS, fov_x_deg=LIDAR_FOV_DEG,
                       fov_y_deg=LIDAR_FOV_DEG, noise_m=case.noise_m)
    scan = scan_lidar(ts, Pose(cx, cy, ground + case.altitude_m), model, seed=case.seed)
    cell = elevation_cell_m(terrain.grid.cell_size_m, case.altitude_m, LIDAR_FOV_DEG,
                            LIDAR_BEAMS)
    emap = elevation_from_scan(scan, cell_size_m=cell)
    f = terrain_features(emap.elevation_m, cell, window_m=window_fraction * lander.footprint_m,
                         unknown=emap.unknown)
    noise = cell_noise_m(case.noise_m, emap.count)
    rough = np.where(f.unknown, 0.0, roughness_beyond_noise(f.roughness_m, noise,
                                                            f.window_cells))
    on_grid = resample_map(truth.binary, emap.grid, "nearest")
    truth_known = ~on_grid.unknown
    kernel = disc_kernel(lander.footprint_m, cell)
    whole = footprint_minimum((~f.unknown).astype(np.float32), kernel, 0.0) > 0.5
    return CaseData(case, f.slope_deg, rough, f.unknown, truth_known & (on_grid.value > 127.5),
                    truth_known & whole, emap.grid, elevation=emap, noise=noise)


def quick_suites() -> tuple[list[Case], list[Case]]:
    """A small calibration and held-out pair (tests, trial runs): one case per kind."""
    cal = [Case(k, 11, 150.0, 0.05) for k in ("default", "rockfield", "flat")]
    held = [Case(k, 21, 150.0, n) for k in ("default", "rockfield") for n in (0.03, 0.05, 0.10)]
    return cal, held
