"""Lander-contact geometry: a lander discretised on a grid of cells.

The geometry :func:`landsight.hazard.contact.lander_contact` evaluates (the model is in
its module docstring): the pad centres of every sampled heading snapped to cell centres
(:meth:`landsight.hazard.lander.LanderSpec.pad_positions_m`), the pad triples whose
triangle holds the lander's centre with the inverse of each triple's plane system, and the
cells under a pad and under the base plate. :func:`disc_mask` is the one definition of
"under a disc" for pads, plates and landing-site footprints. Conventions as there: an
offset of ``di`` rows and ``dj`` columns is ``(x, y) = (dj, -di) * cell_size_m``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.lander import LanderSpec

#: Tolerance (in cells, squared) of "a cell centre inside a disc".
DISC_TOLERANCE_CELLS2 = 1e-9
#: Tolerance of "the centre inside a pad triangle" (barycentric coordinate).
TRIANGLE_TOLERANCE = 1e-9


def disc_mask(radius_cells: float) -> np.ndarray:
    """The cells whose centre lies in a disc, as a boolean ``(2k + 1, 2k + 1)`` mask
    (``k = floor(radius)``; the centre cell is always in). The one definition of "under
    a disc" for pads, plates and landing-site footprints."""
    n = int(math.floor(radius_cells + 1e-9))
    d = np.arange(-n, n + 1)
    return d[:, None] ** 2 + d[None, :] ** 2 <= radius_cells * radius_cells + \
        DISC_TOLERANCE_CELLS2


def disc_offsets(radius_cells: float) -> tuple[np.ndarray, np.ndarray]:
    """Integer offsets ``(di, dj)`` of the cells of :func:`disc_mask`, row-major.

    Parameters
    ----------
    radius_cells : float
        Disc radius in cells (>= 0).

    Returns
    -------
    (di, dj) : ndarray of int64
    """
    mask = disc_mask(radius_cells)
    n = mask.shape[0] // 2
    di, dj = np.nonzero(mask)
    return (di - n).astype(np.int64), (dj - n).astype(np.int64)


@dataclass(frozen=True, eq=False)
class ContactGeometry:
    """A lander discretised on a grid of ``cell_size_m`` cells (see module docstring).

    Attributes
    ----------
    cell_size_m : float
    yaws_deg : tuple of float
        Headings evaluated.
    pad_di, pad_dj : ndarray int64, shape (n_yaws, n_pads)
        Snapped pad centres (row, column offsets).
    pad_disc_di, pad_disc_dj : ndarray int64
        Offsets of the cells under one pad, about its snapped centre.
    triples : ndarray int64, shape (n_yaws, max_triples, 3)
        Pad triples whose triangle holds the centre (first ``n_triples[y]`` valid).
    n_triples : ndarray int64, shape (n_yaws,)
    plane_inverse : ndarray float64, shape (n_yaws, max_triples, 3, 3)
        ``(a, b, c) = plane_inverse @ (h_i, h_j, h_k)`` gives the plane
        ``z = a x + b y + c`` through the triple's contact points (x, y in m).
    plate_di, plate_dj : ndarray int64
        Offsets of the cells under the base plate.
    reach_cells : float
        Largest distance of a cell the evaluation reads (cells): the UNKNOWN radius.
    margin_cells : int
        Largest row or column offset of a cell the evaluation reads.
    pad_radius_cells : float
        Pad radius in cells (``pad_disc_di, pad_disc_dj`` are its :func:`disc_offsets`).
    """

    cell_size_m: float
    yaws_deg: tuple[float, ...]
    pad_di: np.ndarray
    pad_dj: np.ndarray
    pad_disc_di: np.ndarray
    pad_disc_dj: np.ndarray
    triples: np.ndarray
    n_triples: np.ndarray
    plane_inverse: np.ndarray
    plate_di: np.ndarray
    plate_dj: np.ndarray
    reach_cells: float
    margin_cells: int
    pad_radius_cells: float

    @property
    def pad_x_m(self) -> np.ndarray:
        return self.pad_dj * self.cell_size_m

    @property
    def pad_y_m(self) -> np.ndarray:
        return -self.pad_di * self.cell_size_m




def contact_geometry(lander: LanderSpec, cell_size_m: float) -> ContactGeometry:
    """Discretise a lander on a grid: snapped pads, pad triples, plate and pad discs.

    Raises
    ------
    InputError
        A cell size that is not positive, or pads that snap onto too few distinct
        cells to carry the lander (the grid is too coarse for the pad layout).
    """
    if not (np.isfinite(cell_size_m) and cell_size_m > 0):
        raise InputError("cell_size_m", f"must be a finite number > 0, got {cell_size_m!r}")
    s = float(cell_size_m)
    yaws = lander.yaws_deg(s)
    n_pads = lander.pad_count
    pad_di = np.zeros((len(yaws), n_pads), np.int64)
    pad_dj = np.zeros((len(yaws), n_pads), np.int64)
    for y, yaw in enumerate(yaws):
        for k, (x, yy) in enumerate(lander.pad_positions_m(yaw)):
            pad_di[y, k] = int(np.rint(-yy / s))
            pad_dj[y, k] = int(np.rint(x / s))
    combos = list(itertools.combinations(range(n_pads), 3))
    triples = np.zeros((len(yaws), len(combos), 3), np.int64)
    inverse = np.zeros((len(yaws), len(combos), 3, 3))
    n_triples = np.zeros(len(yaws), np.int64)
    for y in range(len(yaws)):
        px, py = pad_dj[y] * s, -pad_di[y] * s
        for tri in combos:
            m = np.array([[px[i], py[i], 1.0] for i in tri])
            det = np.linalg.det(m)
            if abs(det) < 1e-12 * max(1.0, s * s):
                continue  # collinear pads carry no plane
            # barycentric coordinates of the centre (0, 0) in the triangle
            lam = np.linalg.solve(m.T, np.array([0.0, 0.0, 1.0]))
            if lam.min() < -TRIANGLE_TOLERANCE:
                continue
            t = n_triples[y]
            triples[y, t] = tri
            inverse[y, t] = np.linalg.inv(m)
            n_triples[y] += 1
        if n_triples[y] == 0:
            raise InputError("cell_size_m", f"{s:g} m cells are too coarse for the lander's "
                                            f"{n_pads} pads on a {lander.footprint_m:g} m plate "
                                            "(no pad triangle holds the centre)")
    pdi, pdj = disc_offsets(lander.pad_radius_m / s)
    ldi, ldj = disc_offsets(lander.plate_radius_m / s)
    pad_reach = np.sqrt((pad_di[..., None] + pdi) ** 2.0 + (pad_dj[..., None] + pdj) ** 2.0)
    reach = max(float(np.sqrt(ldi ** 2.0 + ldj ** 2.0).max()), float(pad_reach.max()))
    margin = max(int(np.abs(ldi).max()), int(np.abs(ldj).max()),
                 int(np.abs(pad_di[..., None] + pdi).max()),
                 int(np.abs(pad_dj[..., None] + pdj).max()))
    return ContactGeometry(s, tuple(yaws), pad_di, pad_dj, pdi, pdj, triples, n_triples,
                           inverse, ldi, ldj, reach, margin, lander.pad_radius_m / s)
