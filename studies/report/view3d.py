"""A 3-D view of the terrain coloured by the F-hazard map, with the chosen site marked.

This is the report's picture of paper section II-F (the safe site chosen from the
F-hazard map, Fig. 9) on the terrain itself: the DEM is drawn as a shaded surface
whose colour is the fused hazard in the paper's gray scale (0 = black = unsafe,
255 = light = safe); cells the fused map does not cover (UNKNOWN) are drawn in the
report's UNKNOWN colour; the selected site is a ring of the lander footprint with a
pole above it, the original target a blue pole.

Rendering is pyvista (VTK) off-screen. VTK's Linux wheels render headless through
EGL (``vtkEGLRenderWindow``; with Mesa's ``libEGL_mesa`` and ``libgl1-mesa-dri`` this
is software rendering, no GPU or X server needed) or OSMesa. Because a broken GL
stack can abort the process rather than raise, :func:`render_in_subprocess` runs
the render in a child process (``python -m landsight.studies.report.view3d DATA.npz OUT.png``) and
turns any failure into a reason string for the report.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.studies.report.figures.style import SITE_COLOR, TARGET_COLOR, UNKNOWN_COLOR


@dataclass(frozen=True)
class TerrainView:
    """The numbers a 3-D view is drawn from (also written as the figure's CSV).

    Parameters
    ----------
    x_m, y_m, z_m : ndarray (rows, cols), float64
        Vertex coordinates of the (decimated) terrain surface, metres.
    hazard : ndarray (rows, cols), float64
        F-hazard 0..255 at each vertex; NaN where the fused map is UNKNOWN or absent.
    site_xy_m : (float, float) or None
        Selected site (world m); None when no site was found.
    target_xy_m : (float, float) or None
        Original landing target (world m).
    footprint_m : float
        Lander footprint diameter (m), the ring drawn at the site.
    z_exaggeration : float
        Vertical exaggeration of the drawing (the data are not scaled).
    """

    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    hazard: np.ndarray
    site_xy_m: tuple[float, float] | None
    target_xy_m: tuple[float, float] | None
    footprint_m: float
    z_exaggeration: float = 2.0

    def z_at(self, x_m: float, y_m: float) -> float:
        """Elevation (m) of the vertex nearest to ``(x_m, y_m)``."""
        d = (self.x_m - x_m) ** 2 + (self.y_m - y_m) ** 2
        return float(self.z_m.ravel()[int(np.argmin(d))])

    def save_npz(self, path: str | Path) -> Path:
        path = Path(path)
        nan2 = np.array([np.nan, np.nan])
        np.savez(path, x_m=self.x_m, y_m=self.y_m, z_m=self.z_m, hazard=self.hazard,
                 site=nan2 if self.site_xy_m is None else np.array(self.site_xy_m, float),
                 target=nan2 if self.target_xy_m is None else np.array(self.target_xy_m, float),
                 footprint_m=np.array(self.footprint_m), z_exaggeration=np.array(
                     self.z_exaggeration))
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> TerrainView:
        with np.load(path) as d:
            site = d["site"]
            target = d["target"]
            return cls(x_m=d["x_m"], y_m=d["y_m"], z_m=d["z_m"], hazard=d["hazard"],
                       site_xy_m=None if np.isnan(site).any() else (float(site[0]),
                                                                    float(site[1])),
                       target_xy_m=None if np.isnan(target).any() else (float(target[0]),
                                                                        float(target[1])),
                       footprint_m=float(d["footprint_m"]),
                       z_exaggeration=float(d["z_exaggeration"]))


def terrain_view_data(elevation_m: np.ndarray, elevation_grid: GeoGrid, hazard: np.ndarray,
                      hazard_unknown: np.ndarray, hazard_grid: GeoGrid,
                      site_xy_m: tuple[float, float] | None = None,
                      target_xy_m: tuple[float, float] | None = None,
                      footprint_m: float = 4.0, max_side: int = 160,
                      z_exaggeration: float = 2.0) -> TerrainView:
    """Decimate the DEM and sample the F-hazard at its vertices (nearest cell).

    Parameters
    ----------
    elevation_m : ndarray (rows, cols)
        Terrain elevation (m) on ``elevation_grid``; non-finite cells are filled with
        the median so the surface stays closed.
    hazard, hazard_unknown : ndarray (r, c)
        F-hazard 0..255 and its UNKNOWN mask on ``hazard_grid`` (the fused grid).
    max_side : int
        Largest number of vertices per side drawn (every k-th cell is kept), >= 2.
    z_exaggeration : float
        Vertical exaggeration of the drawing, > 0 (default 2, a choice of this project:
        metre-scale relief over a 100 m scene is invisible at 1x).
    """
    z = np.asarray(elevation_m, dtype=np.float64)
    elevation_grid.check_array(z, "elevation_m")
    hazard_grid.check_array(hazard, "hazard")
    hazard_grid.check_array(hazard_unknown, "hazard_unknown")
    if max_side < 2:
        raise InputError("max_side", f"must be >= 2, got {max_side}")
    if not (np.isfinite(z_exaggeration) and z_exaggeration > 0):
        raise InputError("z_exaggeration", f"must be > 0, got {z_exaggeration}")
    if not np.isfinite(z).any():
        raise InputError("elevation_m", "has no finite value")
    z = np.where(np.isfinite(z), z, np.nanmedian(z))
    step = max(1, int(np.ceil(max(z.shape) / max_side)))
    rows = np.arange(0, z.shape[0], step)
    cols = np.arange(0, z.shape[1], step)
    xs, ys = elevation_grid.xy_of(rows[:, None], cols[None, :])
    xs, ys = np.broadcast_arrays(xs, ys)
    zs = z[np.ix_(rows, cols)]
    r, c = hazard_grid.rc_of(xs, ys)
    inside = (r >= 0) & (r < hazard_grid.rows) & (c >= 0) & (c < hazard_grid.cols)
    rc = np.clip(r, 0, hazard_grid.rows - 1), np.clip(c, 0, hazard_grid.cols - 1)
    h = np.asarray(hazard, dtype=np.float64)[rc]
    known = inside & ~np.asarray(hazard_unknown, bool)[rc]
    h = np.where(known, h, np.nan)
    return TerrainView(x_m=np.array(xs, float), y_m=np.array(ys, float), z_m=zs, hazard=h,
                       site_xy_m=site_xy_m, target_xy_m=target_xy_m,
                       footprint_m=float(footprint_m), z_exaggeration=float(z_exaggeration))


def local_origin(view: TerrainView) -> tuple[float, float, float]:
    """The round origin a view is drawn from, metres: whole kilometres below the smallest
    ``x, y`` where coordinates reach 1e4 m (else 0), and the median elevation rounded to
    metres where it is beyond 1 km (else 0)."""
    def below(v: np.ndarray) -> float:
        lo = float(np.nanmin(v))
        return float(np.floor(lo / 1e3) * 1e3) if float(np.nanmax(np.abs(v))) >= 1e4 else 0.0

    zmed = float(np.nanmedian(view.z_m))
    return below(view.x_m), below(view.y_m), float(np.round(zmed)) if abs(zmed) > 1e3 else 0.0


def _axis_title(name: str, origin: float) -> str:
    if not origin:
        return f"{name} (m)"
    return f"{name} {'-' if origin > 0 else '+'} {abs(origin):.0f} (m)"


def render_terrain_view(view: TerrainView, path: str | Path,
                        window_size: tuple[int, int] = (1200, 860)) -> Path:
    """Render ``view`` off-screen with pyvista and write a PNG.

    Raises whatever VTK raises when it cannot render here; the report calls this
    through :func:`render_in_subprocess`.
    """
    import pyvista as pv

    pv.OFF_SCREEN = True
    path = Path(path)
    ex = view.z_exaggeration
    # drawn from a round local origin: VTK draws in float32, which at a real DEM's
    # projected coordinates (8e6 m on Mars) cannot resolve the terrain at all
    ox, oy, oz = local_origin(view)
    zs = (view.z_m - oz) * ex  # exaggerated; the z axis is not labelled (caption: range)
    surf = pv.StructuredGrid(view.x_m - ox, view.y_m - oy, zs)
    surf.point_data["F-hazard"] = view.hazard.ravel(order="F")
    width = float(np.ptp(view.x_m)) or 1.0
    relief = float(np.ptp(zs))
    pl = pv.Plotter(off_screen=True, window_size=list(window_size))
    try:
        pl.set_background("white")
        pl.add_mesh(surf, scalars="F-hazard", cmap="gray", clim=[0, 255],
                    nan_color=UNKNOWN_COLOR, smooth_shading=True, ambient=0.25, diffuse=0.8,
                    specular=0.0,
                    scalar_bar_args={"title": "F-hazard", "color": "black", "vertical": True,
                                     "position_x": 0.89, "position_y": 0.25, "height": 0.5,
                                     "width": 0.05, "fmt": "%.0f", "n_labels": 4,
                                     "title_font_size": 18, "label_font_size": 16})
        pole_d = max(0.12 * width, 3 * relief)  # marker sizes in drawn space
        _add = pl.add_mesh

        if view.target_xy_m is not None:
            tx, ty = view.target_xy_m
            tz = (view.z_at(tx, ty) - oz) * ex
            tx, ty = tx - ox, ty - oy
            _add(pv.Line((tx, ty, tz), (tx, ty, tz + 0.7 * pole_d)), color=TARGET_COLOR,
                 line_width=4)
            _add(pv.Cone(center=(tx, ty, tz + 0.7 * pole_d), direction=(0, 0, -1),
                         height=0.04 * width, radius=0.015 * width), color=TARGET_COLOR)
        if view.site_xy_m is not None:
            sx, sy = view.site_xy_m
            sz = (view.z_at(sx, sy) - oz) * ex
            sx, sy = sx - ox, sy - oy
            ring = pv.Circle(radius=max(0.5 * view.footprint_m, 0.01 * width), resolution=72)
            ring = ring.translate((sx, sy, sz + 0.01 * pole_d + 0.1 * relief))
            edges = ring.extract_feature_edges(boundary_edges=True, feature_edges=False,
                                               manifold_edges=False)
            _add(edges.tube(radius=0.004 * width), color=SITE_COLOR)
            _add(pv.Line((sx, sy, sz), (sx, sy, sz + pole_d)), color=SITE_COLOR, line_width=5)
            _add(pv.Sphere(radius=0.015 * width, center=(sx, sy, sz + pole_d)),
                 color=SITE_COLOR)
        pl.show_bounds(bounds=surf.bounds, xtitle=_axis_title("east", ox),
                       ytitle=_axis_title("north", oy), ztitle="",
                       show_zaxis=False, show_zlabels=False, color="black", font_size=14,
                       grid=False, location="outer", ticks="outside")
        cx, cy = float(np.mean(view.x_m)) - ox, float(np.mean(view.y_m)) - oy
        cz = float(np.mean(zs))
        # from the south-east, above: north is away from the viewer, east to the right
        pl.camera_position = [(cx + 0.55 * width, cy - 1.35 * width, cz + 1.0 * width),
                              (cx, cy, cz), (0, 0, 1)]
        pl.reset_camera()  # keep the direction, fit the whole scene
        pl.camera.zoom(1.2)
        pl.screenshot(str(path))
    finally:
        pl.close()
    if not path.is_file() or path.stat().st_size == 0:
        raise RuntimeError("pyvista wrote no image")
    return path


def render_in_subprocess(view: TerrainView, png_path: str | Path, timeout_s: float = 180.0
                         ) -> tuple[bool, str]:
    """Render in a child process so that a GL failure cannot take the caller down.

    Returns
    -------
    ok : bool
        True when ``png_path`` was written.
    reason : str
        Empty on success, else one line saying why not (the child's last error line).
    """
    png_path = Path(png_path).resolve()  # the child's paths must not depend on its cwd
    npz = png_path.with_suffix(".npz")
    view.save_npz(npz)
    env = dict(os.environ)
    env.setdefault("PYVISTA_OFF_SCREEN", "true")
    try:
        proc = subprocess.run([sys.executable, "-m", "landsight.studies.report.view3d", str(npz),
                               str(png_path)],
                              capture_output=True, text=True, timeout=timeout_s, env=env)
    except subprocess.TimeoutExpired:
        return False, f"the 3-D render did not finish within {timeout_s:.0f} s"
    finally:
        npz.unlink(missing_ok=True)
    if proc.returncode == 0 and png_path.is_file() and png_path.stat().st_size > 0:
        return True, ""
    lines = [ln.strip() for ln in (proc.stderr or "").splitlines() if ln.strip()]
    errors = [ln for ln in lines if "Error" in ln or "error" in ln] or lines
    why = errors[-1] if errors else f"exit code {proc.returncode}"
    return False, f"the 3-D view could not be rendered here (pyvista/VTK: {why[:300]})"


def main(argv: list[str] | None = None) -> int:
    """``python -m landsight.studies.report.view3d DATA.npz OUT.png``: the child process of the
    report."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m landsight.studies.report.view3d DATA.npz OUT.png", file=sys.stderr)
        return 2
    render_terrain_view(TerrainView.load_npz(args[0]), args[1])
    return 0


if __name__ == "__main__":
    sys.exit(main())
