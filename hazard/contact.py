"""Lander-contact safety: how a lander actually rests on terrain, for every cell.

This is how landing-hazard detection is specified in the field (ALHAT hazard
detection: Johnson et al. 2002, "Lidar-based hazard avoidance for safe landing on
Mars", JGNC 25(6); Ivanov et al. 2013, "Probabilistic hazard detection for autonomous
safe landing", AIAA 2013-5019) rather than the plane fit of Howard & Seraji 2004
section II-B. For every cell taken as the lander's centre and every heading:

1. **Pad contact height.** Each pad centre
(:meth:`landsight.hazard.lander.LanderSpec.pad_positions_m`)
   snaps to the nearest cell centre; the pad's contact height is the highest terrain
   under its disc (cells whose centre lies within the pad radius of the snapped
   centre, the centre cell always included). Rock peaks are part of the terrain given
   (:func:`landsight.hazard.truth.surface_with_rock_peaks`).
2. **Resting plane.** The lander comes to rest on three pads: those whose plane lies on
   or above every other pad's contact height (the remaining pads hang at or below
   it), among the triples whose triangle holds the lander's centre (its centre of
   mass, projected). That is the facet of the upper convex hull of the contact points
   above the centre. With four evenly spaced pads the centre lies on a diagonal: the
   two triples of the higher diagonal both qualify and the lander can rock between
   them, so both count (the worse decides). Tolerance ``PLANE_TOLERANCE_M``.
3. **Tilt** of the resting plane from the horizontal (deg).
4. **Protrusion**: the highest terrain above the resting plane under the base plate
   disc (cells whose centre lies within the plate radius), clipped at 0 (m).

A heading is unsafe where tilt > tilt limit or protrusion > belly clearance; with the
heading unknown, the cell reports the largest tilt and protrusion over the sampled
headings (so it is safe only if every heading is). A cell is UNKNOWN where any cell
the evaluation reads (plate and pad discs, ``reach_cells`` of the centre) is UNKNOWN
or off the grid.

Conventions: the grid is north-up (:mod:`landsight.scenes.grid`): an offset of ``di`` rows and
``dj`` columns is ``(x, y) = (dj, -di) * cell_size_m``. Heights are taken relative to
the centre cell in float64, so a DEM's absolute elevation costs no digits.

Speed: the pad contact heights are one disc maximum filter and the UNKNOWN mask one
Euclidean distance transform; the rest is one compiled kernel
(:mod:`landsight.hazard.contact_kernel`). The discretised lander is
:mod:`landsight.hazard.contact_geometry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from landsight.core.errors import InputError
from landsight.hazard.contact_geometry import (
    DISC_TOLERANCE_CELLS2,
    ContactGeometry,
    contact_geometry,
    disc_mask,
)
from landsight.hazard.contact_kernel import tilt_and_protrusion
from landsight.hazard.lander import LanderSpec
from landsight.hazard.maps import unknown_mask

#: Tolerance (m) of "a pad at or below the resting plane".
PLANE_TOLERANCE_M = 1e-9


@dataclass(frozen=True, eq=False)
class ContactMaps:
    """Lander-contact evaluation of every cell (NaN under ``unknown``).

    Attributes
    ----------
    tilt_deg : ndarray float64 (rows, cols)
        Largest tilt of the resting plane over the headings (deg).
    protrusion_m : ndarray float64 (rows, cols)
        Largest height of terrain above the resting plane under the plate (m, >= 0).
    unknown : ndarray bool (rows, cols)
    safe : ndarray bool (rows, cols)
        Known, tilt <= limit and protrusion <= clearance for every heading.
    lander : LanderSpec
    geometry : ContactGeometry
    """

    tilt_deg: np.ndarray
    protrusion_m: np.ndarray
    unknown: np.ndarray
    safe: np.ndarray
    lander: LanderSpec
    geometry: ContactGeometry


def reach_unknown(unknown: np.ndarray, reach_cells: float) -> np.ndarray:
    """Cells with an UNKNOWN (or off-grid) cell within ``reach_cells`` of their centre."""
    pad = int(math.ceil(reach_cells)) + 1
    known = np.pad(~np.asarray(unknown, bool), pad, constant_values=False)
    dist2 = ndimage.distance_transform_edt(known) ** 2
    return (dist2 <= reach_cells * reach_cells + DISC_TOLERANCE_CELLS2)[pad:-pad, pad:-pad]


def pad_contact_heights(surface_m: np.ndarray, geometry: ContactGeometry) -> np.ndarray:
    """Highest terrain under a pad disc centred on each cell (m, float64)."""
    footprint = disc_mask(geometry.pad_radius_cells)
    return ndimage.maximum_filter(surface_m, footprint=footprint, mode="nearest")


def lander_contact(surface_m: np.ndarray, cell_size_m: float, lander: LanderSpec | None = None,
                   unknown: np.ndarray | None = None) -> ContactMaps:
    """Tilt, protrusion and safety of a lander centred on every cell.

    Parameters
    ----------
    surface_m : ndarray (rows, cols)
        Terrain surface (m), rock peaks included; values under ``unknown`` are ignored.
    cell_size_m : float
        Cell edge (m).
    lander : LanderSpec, optional
        Default ``LanderSpec()``.
    unknown : ndarray of bool (rows, cols), optional
        UNKNOWN cells of the surface (non-finite values are UNKNOWN too).

    Returns
    -------
    ContactMaps
    """
    lander = lander or LanderSpec()
    z = np.asarray(surface_m, dtype=np.float64)
    if z.ndim != 2:
        raise InputError("surface_m", f"must be 2-D, got {z.ndim}-D")
    unk = unknown_mask(z, unknown, "the surface's")
    geo = contact_geometry(lander, cell_size_m)
    z = np.where(unk, 0.0, z)  # never read for a known cell (reach covers every offset)
    out_unknown = reach_unknown(unk, geo.reach_cells)
    if out_unknown.all():  # e.g. a map smaller than the lander: no cell can be evaluated
        nan = np.full(z.shape, np.nan)
        return ContactMaps(tilt_deg=nan, protrusion_m=nan.copy(), unknown=out_unknown,
                           safe=np.zeros(z.shape, bool), lander=lander, geometry=geo)
    padmax = pad_contact_heights(z, geo)
    tilt, prot = tilt_and_protrusion(z, padmax, out_unknown, geo, PLANE_TOLERANCE_M)
    safe = ~out_unknown & (tilt <= lander.slope_limit_deg) & (prot <= lander.obstacle_limit_m)
    return ContactMaps(tilt_deg=tilt, protrusion_m=prot, unknown=out_unknown, safe=safe,
                       lander=lander, geometry=geo)
