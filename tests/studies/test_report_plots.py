"""The report's figure functions on small hand-made arrays (studies.plots)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.container import ErrorbarContainer

from scenes.errors import InputError
from studies import plots


def _png(fig, tmp_path, name="f.png") -> np.ndarray:
    path = plots.save_png(fig, tmp_path / name, dpi=80)
    img = cv2.imdecode(np.frombuffer(path.read_bytes(), np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.size > 0
    return img[:, :, ::-1]  # RGB


def test_proportions_error_bars_are_wilson_intervals(tmp_path):
    # 95 % Wilson score intervals worked by hand (z = 1.96, z^2/n = 0.38415):
    # 3/10 -> centre 0.35551 +- 0.24772 = (0.1078, 0.6032); 10/10 -> 0.86124 +- 0.13877.
    fig = plots.plot_proportions(["camera+lidar+radar", "lidar+radar"], [3, 10], [10, 10],
                                 ylabel="share truly safe")
    ax = fig.axes[0]
    bars = [p.get_height() for p in ax.patches]
    assert bars == pytest.approx([0.3, 1.0])
    (container,) = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    segs = container.lines[2][0].get_segments()
    lo_hi = sorted((float(s[:, 1].min()), float(s[:, 1].max())) for s in segs)
    assert lo_hi[0] == pytest.approx((0.1078, 0.6032), abs=1e-4)
    assert lo_hi[1] == pytest.approx((0.7225, 1.0), abs=1e-4)
    texts = {t.get_text() for t in ax.texts}
    assert {"3/10", "10/10"} <= texts
    _png(fig, tmp_path)


def test_proportions_reject_bad_counts():
    with pytest.raises(InputError, match="successes"):
        plots.plot_proportions(["a"], [5], [4], ylabel="x")
    with pytest.raises(InputError, match="labels"):
        plots.plot_proportions(["a", "b"], [1], [4], ylabel="x")


def test_confusion_matrix_shows_counts_and_row_shares(tmp_path):
    c = np.array([[8, 2, 0, 0], [1, 3, 0, 0], [0, 0, 0, 0], [0, 0, 5, 15]])
    fig = plots.plot_confusion_matrices({"lidar": c, "fused": 2 * c})
    ax = fig.axes[0]
    assert ax.get_title() == "lidar"
    assert to_rgb(ax.title.get_color()) == to_rgb(plots.SENSOR_COLORS["lidar"])
    shares = ax.images[0].get_array()
    # row shares by hand: row 0 = 8/10, 2/10; row 3 = 5/20, 15/20; empty row 2 = 0
    assert shares[0, 0] == pytest.approx(0.8) and shares[0, 1] == pytest.approx(0.2)
    assert shares[3, 2] == pytest.approx(0.25) and shares[3, 3] == pytest.approx(0.75)
    assert np.all(shares[2] == 0)
    cell = {t.get_position(): t.get_text() for t in ax.texts}
    assert cell[(3, 3)] == "15\n75 %"
    assert cell[(0, 0)] == "8\n80 %"
    fused_cells = {t.get_position(): t.get_text() for t in fig.axes[1].texts}
    assert fused_cells[(3, 3)] == "30\n75 %"
    _png(fig, tmp_path)
    empty = plots.plot_confusion_matrices({"radar": np.zeros((4, 4), int)})
    assert empty.axes[0].get_title() == "radar\n(no known cells)"
    with pytest.raises(InputError, match="4 x 4"):
        plots.plot_confusion_matrices({"camera": np.zeros((3, 3))})


def test_curve_panels_keep_data_and_sensor_colours(tmp_path):
    x = np.array([60.0, 10.0, 30.0])
    curves = [plots.Curve("camera", x, np.array([0.1, 0.5, 0.3]), sensor="camera"),
              plots.Curve("fused", x, np.array([0.05, 0.2, 0.1]), sensor="fused",
                          lo=np.array([0.0, 0.1, 0.05]), hi=np.array([0.1, 0.3, 0.2]),
                          linestyle="--")]
    fig = plots.plot_curve_panels([plots.CurvePanel("Missed", "rate", curves)],
                                  xlabel="Sun elevation (deg)")
    ax = fig.axes[0]
    cam, fused = ax.lines
    assert list(cam.get_xdata()) == [10.0, 30.0, 60.0]  # sorted by x, y follows
    assert list(cam.get_ydata()) == [0.5, 0.3, 0.1]
    assert to_rgb(cam.get_color()) == to_rgb(plots.SENSOR_COLORS["camera"])
    assert to_rgb(fused.get_color()) == to_rgb(plots.SENSOR_COLORS["fused"])
    assert fused.get_linestyle() == "--"
    assert ax.get_xlabel() == "Sun elevation (deg)" and ax.get_ylabel() == "rate"
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["camera", "fused"]
    assert len(ax.collections) == 1  # one band, for the curve that has one
    _png(fig, tmp_path)
    with pytest.raises(InputError):
        plots.plot_curve_panels([], xlabel="x")


def test_sensor_colour_of_suite_labels():
    assert plots.sensor_color("fused (lidar+radar)") == plots.SENSOR_COLORS["fused"]
    assert plots.sensor_color("radar") == plots.SENSOR_COLORS["radar"]
    assert len(set(plots.SENSOR_COLORS.values())) == 4


def test_hazard_panel_paper_gray_scale_and_unknown_colour(tmp_path):
    from scenes.grid import GeoGrid

    g = GeoGrid.centered(20, 20, 1.0)
    value = np.zeros((20, 20))
    value[:, 10:] = 255.0  # east half safe (white), west half unsafe (black)
    unknown = np.zeros((20, 20), bool)
    unknown[:5] = True  # north rows UNKNOWN
    xmin, ymin, xmax, ymax = g.bounds
    panel = plots.MapPanel("lidar T-hazard", value, kind="hazard", unknown=unknown,
                           extent=(xmin, xmax, ymin, ymax),
                           markers=[plots.Marker(5.0, -5.0, kind="site", radius_m=2.0),
                                    plots.Marker(0.0, 0.0, kind="target")])
    fig = plots.plot_map_panels([panel], ncols=1)
    ax = fig.axes[0]
    im = ax.images[0]
    arr = im.get_array()
    assert np.array_equal(np.ma.getmaskarray(arr), unknown)
    assert im.get_clim() == (0.0, 255.0)
    rgba_unsafe = im.cmap(im.norm(0.0))
    rgba_safe = im.cmap(im.norm(255.0))
    assert rgba_unsafe[:3] == pytest.approx((0, 0, 0)) and rgba_safe[:3] == pytest.approx((1, 1, 1))
    assert im.cmap.get_bad()[:3] == pytest.approx(plots.UNKNOWN_COLOR)
    assert ax.get_xlabel() == "east (m)" and ax.get_ylabel() == "north (m)"
    img = _png(fig, tmp_path)
    target = np.round(np.array(plots.UNKNOWN_COLOR) * 255)
    near_unknown = np.all(np.abs(img.astype(int) - target) <= 3, axis=-1)
    assert near_unknown.sum() > 100  # the UNKNOWN band is drawn in its own colour
    site = np.round(np.array(to_rgb(plots.SITE_COLOR)) * 255)
    assert np.all(np.abs(img.astype(int) - site) <= 10, axis=-1).sum() > 10


def test_map_panel_kinds_and_bad_kind(tmp_path):
    rgb = np.random.default_rng(0).uniform(0, 1, (8, 8, 3))
    panels = [plots.MapPanel("img", np.arange(64.0).reshape(8, 8), kind="image"),
              plots.MapPanel("rgb", rgb, kind="image-rgb"),
              plots.MapPanel("B", np.full((8, 8), 0.5), kind="certainty"),
              plots.MapPanel("truth", np.eye(8, dtype=bool), kind="safe")]
    fig = plots.plot_map_panels(panels, ncols=2)
    assert [a.get_title() for a in fig.axes if a.get_title()] == ["img", "rgb", "B", "truth"]
    _png(fig, tmp_path)
    with pytest.raises(InputError, match="kind"):
        plots.plot_map_panels([plots.MapPanel("x", np.zeros((2, 2)), kind="nope")])
