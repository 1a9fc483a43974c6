"""The compiled lander-contact kernel (numba): tilt and protrusion of every cell.

:func:`tilt_and_protrusion` evaluates the resting planes, tilt and protrusion of the
model of :mod:`landsight.hazard.contact` for every known cell, given the pad contact
heights and the geometry (:mod:`landsight.hazard.contact_geometry`).

The kernel works a row at a time. Every candidate plane of every cell is found at once
(loops over cells vectorise); the protrusion is exact but branch-and-bound:
``N_ANCHOR_PLANES`` planes per cell are evaluated over the whole plate for the whole row at
once, keeping the maximum of each plate block (``PLATE_BLOCKS_ACROSS``); any other plane's
block maximum is then bounded from the nearest anchor's (its gradient differs by ``dg``:
at most ``dg . centre + |dg| radius`` more), and only blocks whose bound could raise the
maximum are read again.
"""

from __future__ import annotations

import math
import threading

import numba
import numpy as np

from landsight.hazard.contact_geometry import ContactGeometry

#: Floating-point licences for the compiled kernels: contraction and reassociation (ulp
#: changes, far below the 1e-9 m the tests hold) but not "no NaN / no inf", which would
#: break the infinite sentinels of the maxima.
_FAST_MATH = {"nsz", "arcp", "contract", "reassoc"}

# numba's default threading layer runs one parallel kernel at a time per process
_KERNEL_LOCK = threading.Lock()


def tilt_and_protrusion(z: np.ndarray, padmax: np.ndarray, unknown: np.ndarray,
                        geometry: ContactGeometry,
                        plane_tolerance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Largest tilt (deg) and protrusion (m, >= 0) over the headings, for every cell.

    Parameters
    ----------
    z : ndarray float64 (rows, cols)
        Terrain surface (m), any finite value under ``unknown``.
    padmax : ndarray float64 (rows, cols)
        Pad contact height of a pad centred on each cell (m).
    unknown : ndarray bool (rows, cols)
        Cells not evaluated (NaN in both results): an UNKNOWN cell within reach.
    geometry : ContactGeometry
    plane_tolerance_m : float
        Tolerance (m) of "a pad at or below the resting plane".

    Returns
    -------
    tilt_deg, protrusion_m : ndarray float64 (rows, cols)
    """
    geo = geometry
    tilt = np.full(z.shape, np.nan)
    prot = np.full(z.shape, np.nan)
    blocks = plate_blocks(geo.plate_di, geo.plate_dj, geo.cell_size_m)
    with _KERNEL_LOCK:
        _contact_kernel(z, padmax, unknown, geo.pad_di, geo.pad_dj,
                        geo.pad_x_m.astype(np.float64), geo.pad_y_m.astype(np.float64),
                        geo.triples, geo.n_triples, geo.plane_inverse, *blocks,
                        geo.cell_size_m, plane_tolerance_m, geo.margin_cells, tilt, prot)
    return tilt, prot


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
