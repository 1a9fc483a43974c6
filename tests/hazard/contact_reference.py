"""Brute-force lander-contact reference, written separately from :mod:`landsight.hazard.contact`.

Plain Python loops over cells, headings, pads and plate cells, with the geometry
spelled out (trigonometry, cross products, a 3x3 solve per plane). It implements the
model as the module docstring of :mod:`landsight.hazard.contact` states it and shares no code
with it, so the two agreeing is evidence that the fast one does what it says.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

EPS_PLANE = 1e-9
EPS_DISC = 1e-9
EPS_TRI = 1e-9


def _cells_in_disc(ci: int, cj: int, radius_cells: float) -> list[tuple[int, int]]:
    out = []
    n = int(math.floor(radius_cells + 1e-9))
    for i in range(ci - n, ci + n + 1):
        for j in range(cj - n, cj + n + 1):
            if (i - ci) ** 2 + (j - cj) ** 2 <= radius_cells ** 2 + EPS_DISC:
                out.append((i, j))
    return out


def _pad_cells(lander, s: float, yaw: float) -> list[tuple[int, int]]:
    """Snapped pad centres (row, col offsets) at a heading."""
    r = 0.5 * lander.footprint_m - 0.5 * lander.pad_diameter_m
    angles = (lander.pad_angles_deg if lander.pad_angles_deg is not None
              else [360.0 * k / lander.pad_count for k in range(lander.pad_count)])
    out = []
    for a in angles:
        x = r * math.cos(math.radians(a + yaw))
        y = r * math.sin(math.radians(a + yaw))
        out.append((int(np.rint(-y / s)), int(np.rint(x / s))))
    return out


def _headings(lander, s: float) -> list[float]:
    if lander.yaw_deg is not None:
        return [lander.yaw_deg]
    period = 360.0 if lander.pad_angles_deg is not None else 360.0 / lander.pad_count
    n = lander.yaw_samples
    if n is None:  # a pad centre moves half a cell per step, at least 8 headings
        arc = math.radians(period) * (0.5 * lander.footprint_m - 0.5 * lander.pad_diameter_m)
        n = max(8, math.ceil(arc / (0.5 * s) - 1e-9))
    return [k * period / n for k in range(n)]


def _cross(ax, ay, bx, by) -> float:
    return ax * by - ay * bx


def _holds_origin(p0, p1, p2) -> bool:
    """Whether the triangle holds (0, 0), by the signs of three cross products."""
    area = _cross(p1[0] - p0[0], p1[1] - p0[1], p2[0] - p0[0], p2[1] - p0[1])
    if abs(area) < 1e-12:
        return False
    w0 = _cross(p1[0], p1[1], p2[0], p2[1]) / area          # weight of p0
    w1 = _cross(p2[0], p2[1], p0[0], p0[1]) / area          # weight of p1
    w2 = 1.0 - w0 - w1
    return min(w0, w1, w2) >= -EPS_TRI


def reference_contact(z: np.ndarray, s: float, lander, unknown: np.ndarray | None = None):
    """``(tilt_deg, protrusion_m, unknown)`` by brute force (NaN under unknown)."""
    z = np.asarray(z, float)
    rows, cols = z.shape
    unk = np.zeros(z.shape, bool) if unknown is None else np.asarray(unknown, bool).copy()
    unk |= ~np.isfinite(z)
    r_plate = 0.5 * lander.footprint_m / s
    r_pad = 0.5 * lander.pad_diameter_m / s
    yaws = _headings(lander, s)
    pads_by_yaw = [_pad_cells(lander, s, yaw) for yaw in yaws]
    # every cell the evaluation reads, as offsets: plate, and each pad's disc
    plate = _cells_in_disc(0, 0, r_plate)
    read = set(plate)
    for pads in pads_by_yaw:
        for (pi, pj) in pads:
            read.update(_cells_in_disc(pi, pj, r_pad))
    reach = max(math.hypot(i, j) for i, j in read)
    tilt = np.full(z.shape, np.nan)
    prot = np.full(z.shape, np.nan)
    out_unk = np.zeros(z.shape, bool)
    for r in range(rows):
        for c in range(cols):
            bad = False
            for (i, j) in _cells_in_disc(r, c, reach):
                if not (0 <= i < rows and 0 <= j < cols) or unk[i, j]:
                    bad = True
                    break
            if bad:
                out_unk[r, c] = True
                continue
            z0 = z[r, c]
            planes = []
            for pads in pads_by_yaw:
                pts = []
                for (pi, pj) in pads:
                    hmax = max(z[r + i, c + j] for (i, j) in _cells_in_disc(pi, pj, r_pad))
                    pts.append((pj * s, -pi * s, hmax - z0))
                found, best = [], None
                for tri in itertools.combinations(range(len(pts)), 3):
                    p = [pts[k] for k in tri]
                    if not _holds_origin(p[0], p[1], p[2]):
                        continue
                    m = np.array([[q[0], q[1], 1.0] for q in p])
                    a, b, cc = np.linalg.solve(m, np.array([q[2] for q in p]))
                    if best is None or cc > best[2]:
                        best = (a, b, cc)
                    others = [pts[k] for k in range(len(pts)) if k not in tri]
                    if all(q[2] <= a * q[0] + b * q[1] + cc + EPS_PLANE for q in others):
                        found.append((a, b, cc))
                planes.extend(found if found else [best])
            tilt[r, c] = max(math.degrees(math.atan(math.hypot(a, b))) for a, b, _ in planes)
            worst = -math.inf
            for a, b, cc in planes:
                for (i, j) in plate:
                    x, y = j * s, -i * s
                    worst = max(worst, (z[r + i, c + j] - z0) - (a * x + b * y + cc))
            prot[r, c] = max(worst, 0.0)
    return tilt, prot, out_unk
