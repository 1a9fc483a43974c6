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
Euclidean distance transform; the rest is one compiled kernel (numba) that works a row
at a time. Every candidate plane of every cell is found at once (loops over cells
vectorise); the protrusion is exact but branch-and-bound: ``N_ANCHOR_PLANES`` planes per
cell are evaluated over the whole plate for the whole row at once, keeping the maximum
of each plate block (``PLATE_BLOCKS_ACROSS``); any other plane's block maximum is then
bounded from the nearest anchor's (its gradient differs by ``dg``: at most
``dg . centre + |dg| radius`` more), and only blocks whose bound could raise the
maximum are read again.
"""

from __future__ import annotations

import itertools
import math
import threading
from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from landsight.core.errors import InputError
from landsight.hazard.lander import LanderSpec

#: Tolerance (m) of "a pad at or below the resting plane".
PLANE_TOLERANCE_M = 1e-9
#: Tolerance (in cells, squared) of "a cell centre inside a disc".
DISC_TOLERANCE_CELLS2 = 1e-9
#: Tolerance of "the centre inside a pad triangle" (barycentric coordinate).
TRIANGLE_TOLERANCE = 1e-9

#: Floating-point licences for the compiled kernels: contraction and reassociation (ulp
#: changes, far below the 1e-9 m the tests hold) but not "no NaN / no inf", which would
#: break the infinite sentinels of the maxima.
_FAST_MATH = {"nsz", "arcp", "contract", "reassoc"}

# numba's default threading layer runs one parallel kernel at a time per process
_KERNEL_LOCK = threading.Lock()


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
    unk = np.zeros(z.shape, bool) if unknown is None else np.asarray(unknown, bool)
    if unk.shape != z.shape:
        raise InputError("unknown", f"shape {unk.shape} differs from the surface's {z.shape}")
    unk = unk | ~np.isfinite(z)
    geo = contact_geometry(lander, cell_size_m)
    z = np.where(unk, 0.0, z)  # never read for a known cell (reach covers every offset)
    out_unknown = reach_unknown(unk, geo.reach_cells)
    padmax = pad_contact_heights(z, geo)
    tilt = np.full(z.shape, np.nan)
    prot = np.full(z.shape, np.nan)
    blocks = plate_blocks(geo.plate_di, geo.plate_dj, geo.cell_size_m)
    with _KERNEL_LOCK:
        _contact_kernel(z, padmax, out_unknown, geo.pad_di, geo.pad_dj,
                        geo.pad_x_m.astype(np.float64), geo.pad_y_m.astype(np.float64),
                        geo.triples, geo.n_triples, geo.plane_inverse, *blocks,
                        geo.cell_size_m, PLANE_TOLERANCE_M, geo.margin_cells, tilt, prot)
    safe = ~out_unknown & (tilt <= lander.slope_limit_deg) & (prot <= lander.obstacle_limit_m)
    return ContactMaps(tilt_deg=tilt, protrusion_m=prot, unknown=out_unknown, safe=safe,
                       lander=lander, geometry=geo)


#: The plate disc is cut into about this many square blocks across (bounds per block).
PLATE_BLOCKS_ACROSS = 4


def plate_blocks(di: np.ndarray, dj: np.ndarray, cell_size_m: float):
    """The plate's cells as row runs grouped into square blocks, with each block's bounds.

    Returns
    -------
    run_di, run_j0, run_j1 : ndarray int64
        Row offset, first and last column offset of each run, block by block.
    block_start : ndarray int64, shape (n_blocks + 1,)
        Runs of block ``b`` are ``block_start[b]:block_start[b + 1]``.
    block_x, block_y, block_radius : ndarray float64
        Centre of the block's cells and their largest distance from it (m): for any
        gradient ``g``, ``max_{o in block} g.o <= g.centre + |g| radius``.
    """
    n = int(max(np.abs(di).max(), np.abs(dj).max()))
    side = max(1, math.ceil((2 * n + 1) / PLATE_BLOCKS_ACROSS))
    bi, bj = (di + n) // side, (dj + n) // side
    run_di, run_j0, run_j1, start, bx, by, brad = [], [], [], [0], [], [], []
    for key in sorted(set(zip(bi.tolist(), bj.tolist(), strict=True))):
        sel = (bi == key[0]) & (bj == key[1])
        ci, cj = di[sel], dj[sel]
        for row in np.unique(ci):
            cols = cj[ci == row]
            run_di.append(row)
            run_j0.append(cols.min())
            run_j1.append(cols.max())
        start.append(len(run_di))
        x, y = cj * cell_size_m, -ci * cell_size_m
        cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
        bx.append(cx)
        by.append(cy)
        brad.append(float(np.hypot(x - cx, y - cy).max()))
    as_i = lambda v: np.asarray(v, np.int64)  # noqa: E731
    return (as_i(run_di), as_i(run_j0), as_i(run_j1), as_i(start), np.asarray(bx, float),
            np.asarray(by, float), np.asarray(brad, float))


@numba.njit(cache=True, fastmath=_FAST_MATH)
def _block_excess(z, r, c, z0, a, b, run_di, run_j0, run_j1, first, last, s):
    """max over the runs ``first:last`` of (terrain - z0 - a x - b y), for one cell."""
    m0 = -np.inf
    m1 = -np.inf
    for q in range(first, last):
        di = run_di[q]
        j0 = run_j0[q]
        seg = z[r + di, c + j0:c + run_j1[q] + 1]
        # the plane at the run's first cell, then a step of a * s per cell (two lanes)
        base = z0 + b * (-di * s) + a * (j0 * s)
        step = a * s
        n = seg.shape[0]
        k = 0
        while k + 2 <= n:
            m0 = max(m0, seg[k] - step * k - base)
            m1 = max(m1, seg[k + 1] - step * (k + 1) - base)
            k += 2
        if k < n:
            m0 = max(m0, seg[k] - step * k - base)
    return max(m0, m1)


@numba.njit(cache=True, fastmath=_FAST_MATH)
def _row_excess(z, r, c0, n, z0, a, b, run_di, run_j0, run_j1, block_start, s, out):
    """``out[blk, i] = max over block blk of (terrain - z0[i] - a[i] x - b[i] y)`` for the
    cells ``c0 + i`` (``0 <= i < n``) of row ``r`` at once: the inner loop runs over
    cells, so it vectorises."""
    for blk in range(block_start.shape[0] - 1):
        o = out[blk]
        for i in range(n):
            o[i] = -np.inf
        for q in range(block_start[blk], block_start[blk + 1]):
            di = run_di[q]
            y = -di * s
            for dj in range(run_j0[q], run_j1[q] + 1):
                x = dj * s
                # a slice indexed from 0: no negative-index handling, so the loop vectorises
                seg = z[r + di, c0 + dj:c0 + dj + n]
                for i in range(n):
                    v = seg[i] - z0[i] - a[i] * x - b[i] * y
                    o[i] = v if v > o[i] else o[i]


#: Resting planes per cell evaluated exactly for every cell of a row at once: the lowest
#: one, then each the farthest in gradient from those chosen. The others are bounded from
#: these and evaluated block by block only where the bound could raise the maximum.
#: (2 and 4 blocks across were the fastest pair on the 1024^2 benchmark terrain.)
N_ANCHOR_PLANES = 2


@numba.njit(parallel=True, cache=True, fastmath=_FAST_MATH)
def _contact_kernel(z, padmax, unknown, pad_di, pad_dj, pad_x, pad_y, triples, n_triples,
                    inverse, run_di, run_j0, run_j1, block_start, block_x, block_y,
                    block_radius, s, eps, margin, tilt_out, prot_out):
    n_rows, n_cols = z.shape
    n_yaws, n_pads = pad_di.shape
    n_slots = 0
    for y in range(n_yaws):
        n_slots += n_triples[y]
    n_anchor = N_ANCHOR_PLANES
    n_blocks = block_start.shape[0] - 1
    # cells nearer the edge than the margin are UNKNOWN (they would read off the grid)
    c0 = margin
    n = n_cols - 2 * margin
    for r in numba.prange(margin, n_rows - margin):
        if n <= 0:
            continue
        # every candidate plane of every cell of the row: slot = (heading, triple)
        pa = np.empty((n_slots, n))
        pb = np.empty((n_slots, n))
        pc = np.empty((n_slots, n))
        ok = np.empty((n_slots, n), np.bool_)
        h = np.empty((n_pads, n))
        any_ok = np.empty(n, np.bool_)
        best_c = np.empty(n)
        best_slot = np.empty(n, np.int64)
        z0 = z[r, c0:c0 + n]
        known = ~unknown[r, c0:c0 + n]
        # 1. resting planes (module docstring, step 2), the whole row at once
        slot = 0
        for y in range(n_yaws):
            for k in range(n_pads):
                seg = padmax[r + pad_di[y, k], c0 + pad_dj[y, k]:c0 + pad_dj[y, k] + n]
                hk = h[k]
                for i in range(n):
                    hk[i] = seg[i] - z0[i]
            for i in range(n):
                any_ok[i] = False
                best_c[i] = -np.inf
            first = slot
            for t in range(n_triples[y]):
                i0 = triples[y, t, 0]
                i1 = triples[y, t, 1]
                i2 = triples[y, t, 2]
                m = inverse[y, t]
                sa = pa[slot]
                sb = pb[slot]
                sc = pc[slot]
                so = ok[slot]
                h0 = h[i0]
                h1 = h[i1]
                h2 = h[i2]
                for i in range(n):
                    sa[i] = m[0, 0] * h0[i] + m[0, 1] * h1[i] + m[0, 2] * h2[i]
                    sb[i] = m[1, 0] * h0[i] + m[1, 1] * h1[i] + m[1, 2] * h2[i]
                    sc[i] = m[2, 0] * h0[i] + m[2, 1] * h1[i] + m[2, 2] * h2[i]
                    so[i] = True
                for k in range(n_pads):
                    if k == i0 or k == i1 or k == i2:
                        continue
                    hk = h[k]
                    xk = pad_x[y, k]
                    yk = pad_y[y, k]
                    for i in range(n):
                        so[i] = so[i] and hk[i] <= sa[i] * xk + sb[i] * yk + sc[i] + eps
                for i in range(n):
                    any_ok[i] = any_ok[i] or so[i]
                    if sc[i] > best_c[i]:
                        best_c[i] = sc[i]
                        best_slot[i] = slot
                slot += 1
            for i in range(n):
                if not any_ok[i]:
                    # rounding only: the highest triple over the centre is the hull facet
                    ok[best_slot[i], i] = True
            for q in range(first, slot):
                so = ok[q]
                for i in range(n):
                    so[i] = so[i] and known[i]
        # 2. tilt, and the anchors: the lowest plane, then farthest-point in gradient
        anchor = np.zeros((n_anchor, n), np.int64)
        aa = np.empty((n_anchor, n))
        ab = np.empty((n_anchor, n))
        g2max = np.zeros(n)
        low_c = np.full(n, np.inf)
        for q in range(n_slots):
            so = ok[q]
            sa = pa[q]
            sb = pb[q]
            sc = pc[q]
            for i in range(n):
                if so[i]:
                    g2max[i] = max(g2max[i], sa[i] * sa[i] + sb[i] * sb[i])
                    if sc[i] < low_c[i]:
                        low_c[i] = sc[i]
                        anchor[0, i] = q
        for i in range(n):
            aa[0, i] = pa[anchor[0, i], i]
            ab[0, i] = pb[anchor[0, i], i]
        dmin = np.full((n_slots, n), np.inf)
        for k in range(1, n_anchor):
            far_d = np.full(n, -1.0)
            for q in range(n_slots):
                so = ok[q]
                sa = pa[q]
                sb = pb[q]
                dq = dmin[q]
                ak = aa[k - 1]
                bk = ab[k - 1]
                for i in range(n):
                    da = sa[i] - ak[i]
                    db = sb[i] - bk[i]
                    dq[i] = min(dq[i], da * da + db * db)
                    if so[i] and dq[i] > far_d[i]:
                        far_d[i] = dq[i]
                        anchor[k, i] = q
            for i in range(n):
                aa[k, i] = pa[anchor[k, i], i]
                ab[k, i] = pb[anchor[k, i], i]
        # 3. the anchors' exact maxima per plate block, the whole row at once
        ex = np.empty((n_anchor, n_blocks, n))
        for k in range(n_anchor):
            _row_excess(z, r, c0, n, z0, aa[k], ab[k], run_di, run_j0, run_j1, block_start, s,
                        ex[k])
        # 4. the other planes, block by block: a block's maximum for plane p exceeds the
        # nearest anchor q's by at most (g_q - g_p).centre + |g_q - g_p| radius, so only
        # blocks whose bound could raise the maximum are evaluated
        ub = np.empty(n_blocks)
        for i in range(n):
            c = c0 + i
            if not known[i]:
                continue
            tilt_out[r, c] = math.degrees(math.atan(math.sqrt(g2max[i])))
            best = -np.inf
            for k in range(n_anchor):
                e = -np.inf
                for blk in range(n_blocks):
                    e = max(e, ex[k, blk, i])
                best = max(best, e - pc[anchor[k, i], i])
            for p in range(n_slots):
                if not ok[p, i]:
                    continue
                near = -1
                near_d2 = np.inf
                for k in range(n_anchor):
                    q = anchor[k, i]
                    if q == p:
                        near = -2
                        break
                    da = pa[q, i] - pa[p, i]
                    db = pb[q, i] - pb[p, i]
                    d2 = da * da + db * db
                    if d2 < near_d2:
                        near_d2 = d2
                        near = k
                if near == -2:
                    continue  # an anchor: already exact
                q = anchor[near, i]
                da = pa[q, i] - pa[p, i]
                db = pb[q, i] - pb[p, i]
                dg = math.sqrt(near_d2)
                top = -np.inf
                for blk in range(n_blocks):
                    ub[blk] = (ex[near, blk, i] + da * block_x[blk] + db * block_y[blk]
                               + dg * block_radius[blk] - pc[p, i])
                    top = max(top, ub[blk])
                if top <= best:
                    continue
                for blk in range(n_blocks):
                    if ub[blk] <= best:
                        continue
                    e = _block_excess(z, r, c, z0[i], pa[p, i], pb[p, i], run_di, run_j0,
                                      run_j1, block_start[blk], block_start[blk + 1], s)
                    best = max(best, e - pc[p, i])
            prot_out[r, c] = best if best > 0.0 else 0.0
