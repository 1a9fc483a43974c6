"""Crater populations: a power-law size-frequency distribution and a fresh simple profile.

Implements the crater part of issue 2, section 2 (the paper's "craters"
testbed terrain, docs/method.md section 9).

Size-frequency distribution
    The cumulative number of craters per unit area with diameter at least
    ``D`` is ``N(>=D) = density_per_km2 * (D / d_min_m)^-b`` for
    ``D >= d_min_m``. The default slope ``b = 2.8`` is the production-function
    slope of fresh small (about 1-100 m) craters (e.g. Hartmann 2005, Icarus
    174, "Martian cratering 8"). Only craters up to ``d_max_m`` are made, so
    the diameters follow the truncated Pareto law with CDF
    ``(1 - (D/d_min)^-b) / (1 - (d_max/d_min)^-b)``; their expected number on
    an area ``A`` is ``A * density * (1 - (d_max/d_min)^-b)`` (Poisson).
    Centres are uniform over the grid.

Fresh simple crater profile (radius ``R = D/2``, ``s = r / R``)
    * inside (``s <= 1``): a paraboloidal bowl,
      ``dz = h_rim - d + d * s^2`` with depth ``d = depth_to_diameter * D``
      (rim crest to floor) and rim height ``h_rim = rim_height_to_diameter * D``
      above the pre-impact surface. Fresh simple craters have
      ``d ~ 0.196 D`` and ``h_rim ~ 0.036 D`` (Pike 1977, "Size-dependence in
      the shape of fresh impact craters on the Moon"; Mars values are similar,
      Garvin et al. 2003); a bowl with these ratios is the fresh initial
      profile used in crater-degradation models such as Fassett & Thomson
      2014 (JGR Planets 119).
    * outside (``1 < s <= e``, ``e = ejecta_extent_radii``): ejecta thickness
      falling off as ``s^-3`` (McGetchin et al. 1973, EPSL 20), shifted so it
      is continuous at the rim and reaches zero at ``s = e``:
      ``dz = h_rim * (s^-3 - e^-3) / (1 - e^-3)``.

    Profiles are added to the existing surface, so a crater keeps its depth
    and rim height relative to the local ground; later (smaller, younger)
    craters are superposed on earlier ones. The label raster marks the cells
    inside the rim crest (``r <= R``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.scenes.grid import GeoGrid
from landsight.scenes.terrain import CRATER_DTYPE, CRATER_LABEL_BASE

#: Largest expected crater count accepted (protects memory and time).
MAX_EXPECTED_CRATERS = 1_000_000


@dataclass(frozen=True)
class CraterPopulation:
    """A crater population: size-frequency distribution and profile shape.

    Parameters
    ----------
    density_per_km2 : float
        Cumulative density ``N(>= d_min_m)``, craters per km^2, >= 0. Default
        600 per km^2: this project's choice, a moderately cratered Mars plain
        at metre scale.
    b : float
        Cumulative power-law slope, ``N(>=D) ~ D^-b``, in (0, 10]. Default 2.8.
    d_min_m, d_max_m : float
        Smallest and largest diameter made, metres, ``0 < d_min_m < d_max_m``.
        Defaults 2 m (four 0.5 m cells) and 50 m: this project's choice.
    depth_to_diameter : float
        Rim-crest-to-floor depth over diameter, in (0, 0.5]. Default 0.2.
    rim_height_to_diameter : float
        Rim height above the pre-impact surface over diameter, in
        [0, depth_to_diameter). Default 0.036 (Pike 1977).
    ejecta_extent_radii : float
        Radius (in crater radii) where the ejecta blanket ends, > 1. Default 3,
        this project's choice (continuous ejecta of fresh craters reach about
        one diameter beyond the rim).
    """

    density_per_km2: float = 600.0
    b: float = 2.8
    d_min_m: float = 2.0
    d_max_m: float = 50.0
    depth_to_diameter: float = 0.2
    rim_height_to_diameter: float = 0.036
    ejecta_extent_radii: float = 3.0

    def __post_init__(self) -> None:
        require_range("craters.density_per_km2", self.density_per_km2, 0.0, None)
        require_range("craters.b", self.b, 0.0, 10.0, low_inclusive=False)
        require_range("craters.d_min_m", self.d_min_m, 0.0, None, low_inclusive=False)
        require_range("craters.d_max_m", self.d_max_m, 0.0, None, low_inclusive=False)
        if not self.d_max_m > self.d_min_m:
            raise InputError("craters.d_max_m",
                             f"must be > d_min_m = {self.d_min_m:g}, got {self.d_max_m:g}")
        require_range("craters.depth_to_diameter", self.depth_to_diameter, 0.0, 0.5,
                      low_inclusive=False)
        require_range("craters.rim_height_to_diameter", self.rim_height_to_diameter, 0.0,
                      self.depth_to_diameter, high_inclusive=False)
        require_range("craters.ejecta_extent_radii", self.ejecta_extent_radii, 1.0, 100.0,
                      low_inclusive=False)

    def fraction_in_range(self) -> float:
        """Fraction of ``N(>= d_min_m)`` with diameter at most ``d_max_m``."""
        return float(1.0 - (self.d_max_m / self.d_min_m) ** (-self.b))

    def expected_count(self, area_m2: float) -> float:
        """Expected number of craters made on ``area_m2`` (Poisson mean)."""
        return float(self.density_per_km2 * area_m2 * 1e-6 * self.fraction_in_range())

    def with_min_diameter(self, d_min_m: float) -> CraterPopulation | None:
        """The same power-law population restricted to ``D >= d_min_m``.

        The density is carried along the power law, ``N(>= d') = N(>= d) (d'/d)^-b``,
        so the craters that remain are statistically unchanged. Returns ``None``
        when ``d_min_m >= d_max_m`` (nothing left). Used to drop craters that
        a coarse grid cannot resolve.
        """
        if d_min_m <= self.d_min_m:
            return self
        if d_min_m >= self.d_max_m:
            return None
        density = self.density_per_km2 * (d_min_m / self.d_min_m) ** (-self.b)
        return replace(self, density_per_km2=density, d_min_m=float(d_min_m))


def sample_craters(grid: GeoGrid, population: CraterPopulation,
                   rng: np.random.Generator) -> np.ndarray:
    """Draw a crater table over a grid.

    Parameters
    ----------
    grid : GeoGrid
        Centres are uniform over its outer bounds.
    population : CraterPopulation
        Size-frequency distribution and shape.
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    structured ndarray of ``CRATER_DTYPE``
        Sorted by decreasing diameter (large, old craters first, so small ones
        are superposed on them). ``depth_m = depth_to_diameter * diameter_m``.
    """
    xmin, ymin, xmax, ymax = grid.bounds
    mean = population.expected_count((xmax - xmin) * (ymax - ymin))
    if mean > MAX_EXPECTED_CRATERS:
        raise InputError("craters.density_per_km2",
                         f"gives {mean:.3g} expected craters on this grid, at most "
                         f"{MAX_EXPECTED_CRATERS} allowed")
    n = int(rng.poisson(mean))
    u = rng.random(n)
    # Inverse CDF of the truncated Pareto law (module docstring).
    frac = population.fraction_in_range()
    diameters = population.d_min_m * (1.0 - u * frac) ** (-1.0 / population.b)
    x = rng.uniform(xmin, xmax, n)
    y = rng.uniform(ymin, ymax, n)
    table = np.zeros(n, dtype=CRATER_DTYPE)
    table["x_m"] = x
    table["y_m"] = y
    table["diameter_m"] = diameters
    table["depth_m"] = population.depth_to_diameter * diameters
    order = np.argsort(-diameters, kind="stable")
    return table[order]


def crater_profile(r_m: np.ndarray, diameter_m: float, depth_to_diameter: float = 0.2,
                   rim_height_to_diameter: float = 0.036,
                   ejecta_extent_radii: float = 3.0) -> np.ndarray:
    """Elevation change (m) of a fresh simple crater at radial distance ``r_m``.

    Parameters
    ----------
    r_m : ndarray
        Distance from the crater centre, metres, >= 0.
    diameter_m : float
        Rim-crest diameter ``D``, metres.
    depth_to_diameter, rim_height_to_diameter, ejecta_extent_radii : float
        See :class:`CraterPopulation`.

    Returns
    -------
    ndarray, same shape as ``r_m``, float64
        ``h_rim - d + d s^2`` inside the rim, the ``s^-3`` ejecta outside,
        0 beyond ``ejecta_extent_radii`` (module docstring).
    """
    s = np.asarray(r_m, dtype=np.float64) / (0.5 * diameter_m)
    depth = depth_to_diameter * diameter_m
    rim = rim_height_to_diameter * diameter_m
    e3 = ejecta_extent_radii ** -3.0
    inside = rim - depth + depth * s * s
    with np.errstate(divide="ignore"):
        ejecta = rim * (np.power(np.maximum(s, 1.0), -3.0) - e3) / (1.0 - e3)
    out = np.where(s <= 1.0, inside, np.where(s <= ejecta_extent_radii, ejecta, 0.0))
    return out


def add_craters(elevation_m: np.ndarray, labels: np.ndarray, grid: GeoGrid,
                craters: np.ndarray, population: CraterPopulation) -> tuple[np.ndarray, np.ndarray]:
    """Superpose crater profiles on a DEM and label the crater floors.

    Parameters
    ----------
    elevation_m : ndarray, shape ``grid.shape``
        Surface before the craters, metres (not modified).
    labels : ndarray of int, shape ``grid.shape``
        Label raster before the craters (not modified).
    grid : GeoGrid
        Cell geometry.
    craters : structured ndarray of ``CRATER_DTYPE``
        Crater ``j`` (in table order) gets label ``CRATER_LABEL_BASE + j``;
        later craters are superposed on, and relabel, earlier ones.
    population : CraterPopulation
        Profile shape (ratios and ejecta extent; the table's ``depth_m`` is
        ``depth_to_diameter * diameter_m``).

    Returns
    -------
    (elevation_m, labels) : (ndarray float64, ndarray int32)
        New arrays.
    """
    z = np.array(elevation_m, dtype=np.float64, copy=True)
    lab = np.array(labels, dtype=np.int32, copy=True)
    grid.check_array(z, "elevation_m")
    grid.check_array(lab, "labels")
    xc = grid.x_centers_m
    yc = grid.y_centers_m
    for j, crater in enumerate(craters):
        radius = 0.5 * float(crater["diameter_m"])
        reach = radius * population.ejecta_extent_radii
        r0, c0, r1, c1 = grid_window(grid, float(crater["x_m"]), float(crater["y_m"]), reach)
        if r0 >= r1 or c0 >= c1:
            continue
        dx = xc[c0:c1][None, :] - crater["x_m"]
        dy = yc[r0:r1][:, None] - crater["y_m"]
        r = np.hypot(dx, dy)
        z[r0:r1, c0:c1] += crater_profile(r, float(crater["diameter_m"]),
                                          population.depth_to_diameter,
                                          population.rim_height_to_diameter,
                                          population.ejecta_extent_radii)
        lab[r0:r1, c0:c1][r <= radius] = CRATER_LABEL_BASE + j
    return z, lab


def grid_window(grid: GeoGrid, x_m: float, y_m: float,
                reach_m: float) -> tuple[int, int, int, int]:
    """Slice bounds ``(r0, c0, r1, c1)`` of a block holding every cell centre within ``reach_m``.

    The block may be empty (``r0 >= r1`` or ``c0 >= c1``) when the disc misses the grid.
    """
    h = grid.cell_size_m
    c0 = max(0, int(np.floor((x_m - reach_m - grid.origin_x_m) / h)))
    c1 = min(grid.cols, int(np.ceil((x_m + reach_m - grid.origin_x_m) / h)) + 1)
    r0 = max(0, int(np.floor((grid.origin_y_m - (y_m + reach_m)) / h)))
    r1 = min(grid.rows, int(np.ceil((grid.origin_y_m - (y_m - reach_m)) / h)) + 1)
    return r0, c0, r1, c1
