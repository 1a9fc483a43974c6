"""The report's drawing functions on small hand-made arrays (studies.figures)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.container import ErrorbarContainer

from landsight.core.errors import InputError
from landsight.studies.figures import counts, curves, maps, style, tracks


def _png(fig, tmp_path, name="f.png") -> np.ndarray:
    path = style.save_png(fig, tmp_path / name, dpi=80)
    img = cv2.imdecode(np.frombuffer(path.read_bytes(), np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.size > 0
    return img[:, :, ::-1]  # RGB


def test_proportions_error_bars_are_wilson_intervals(tmp_path):
    # 95 % Wilson score intervals worked by hand (z = 1.96, z^2/n = 0.38415):
    # 3/10 -> centre 0.35551 +- 0.24772 = (0.1078, 0.6032); 10/10 -> 0.86124 +- 0.13877.
    fig = counts.plot_proportions(["camera+lidar+radar", "lidar+radar"], [3, 10], [10, 10],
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
        counts.plot_proportions(["a"], [5], [4], ylabel="x")
    with pytest.raises(InputError, match="labels"):
        counts.plot_proportions(["a", "b"], [1], [4], ylabel="x")


def test_confusion_matrix_shows_counts_and_row_shares(tmp_path):
    c = np.array([[8, 2, 0, 0], [1, 3, 0, 0], [0, 0, 0, 0], [0, 0, 5, 15]])
    fig = counts.plot_confusion_matrices({"lidar": c, "fused": 2 * c})
    ax = fig.axes[0]
    assert ax.get_title() == "lidar"
    assert to_rgb(ax.title.get_color()) == to_rgb(style.SENSOR_COLORS["lidar"])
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
    empty = counts.plot_confusion_matrices({"radar": np.zeros((4, 4), int)})
    assert empty.axes[0].get_title() == "radar\n(no known cells)"
    with pytest.raises(InputError, match="4 x 4"):
        counts.plot_confusion_matrices({"camera": np.zeros((3, 3))})


def test_curve_panels_keep_data_and_sensor_colours(tmp_path):
    x = np.array([60.0, 10.0, 30.0])
    lines = [curves.Curve("camera", x, np.array([0.1, 0.5, 0.3]), sensor="camera"),
             curves.Curve("fused", x, np.array([0.05, 0.2, 0.1]), sensor="fused",
                          lo=np.array([0.0, 0.1, 0.05]), hi=np.array([0.1, 0.3, 0.2]),
                          linestyle="--")]
    fig = curves.plot_curve_panels([curves.CurvePanel("Missed", "rate", lines)],
                                   xlabel="Sun elevation (deg)")
    ax = fig.axes[0]
    cam, fused = ax.lines
    assert list(cam.get_xdata()) == [10.0, 30.0, 60.0]  # sorted by x, y follows
    assert list(cam.get_ydata()) == [0.5, 0.3, 0.1]
    assert to_rgb(cam.get_color()) == to_rgb(style.SENSOR_COLORS["camera"])
    assert to_rgb(fused.get_color()) == to_rgb(style.SENSOR_COLORS["fused"])
    assert fused.get_linestyle() == "--"
    assert ax.get_xlabel() == "Sun elevation (deg)" and ax.get_ylabel() == "rate"
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["camera", "fused"]
    assert len(ax.collections) == 1  # one band, for the curve that has one
    _png(fig, tmp_path)
    with pytest.raises(InputError):
        curves.plot_curve_panels([], xlabel="x")


def test_sensor_colour_of_suite_labels():
    assert style.sensor_color("fused (lidar+radar)") == style.SENSOR_COLORS["fused"]
    assert style.sensor_color("radar") == style.SENSOR_COLORS["radar"]
    assert len(set(style.SENSOR_COLORS.values())) == 4


def test_hazard_panel_paper_gray_scale_and_unknown_colour(tmp_path):
    from landsight.scenes.grid import GeoGrid

    g = GeoGrid.centered(20, 20, 1.0)
    value = np.zeros((20, 20))
    value[:, 10:] = 255.0  # east half safe (white), west half unsafe (black)
    unknown = np.zeros((20, 20), bool)
    unknown[:5] = True  # north rows UNKNOWN
    xmin, ymin, xmax, ymax = g.bounds
    panel = maps.MapPanel("lidar T-hazard", value, kind="hazard", unknown=unknown,
                          extent=(xmin, xmax, ymin, ymax),
                          markers=[maps.Marker(5.0, -5.0, kind="site", radius_m=2.0),
                                   maps.Marker(0.0, 0.0, kind="target")])
    fig = maps.plot_map_panels([panel], ncols=1)
    ax = fig.axes[0]
    im = ax.images[0]
    arr = im.get_array()
    assert np.array_equal(np.ma.getmaskarray(arr), unknown)
    assert im.get_clim() == (0.0, 255.0)
    rgba_unsafe = im.cmap(im.norm(0.0))
    rgba_safe = im.cmap(im.norm(255.0))
    assert rgba_unsafe[:3] == pytest.approx((0, 0, 0)) and rgba_safe[:3] == pytest.approx((1, 1, 1))
    assert im.cmap.get_bad()[:3] == pytest.approx(style.UNKNOWN_COLOR)
    assert ax.get_xlabel() == "east (m)" and ax.get_ylabel() == "north (m)"
    img = _png(fig, tmp_path)
    target = np.round(np.array(style.UNKNOWN_COLOR) * 255)
    near_unknown = np.all(np.abs(img.astype(int) - target) <= 3, axis=-1)
    assert near_unknown.sum() > 100  # the UNKNOWN band is drawn in its own colour
    site = np.round(np.array(to_rgb(style.SITE_COLOR)) * 255)
    assert np.all(np.abs(img.astype(int) - site) <= 10, axis=-1).sum() > 10


def test_map_panel_kinds_and_bad_kind(tmp_path):
    rgb = np.random.default_rng(0).uniform(0, 1, (8, 8, 3))
    panels = [maps.MapPanel("img", np.arange(64.0).reshape(8, 8), kind="image"),
              maps.MapPanel("rgb", rgb, kind="image-rgb"),
              maps.MapPanel("B", np.full((8, 8), 0.5), kind="certainty"),
              maps.MapPanel("truth", np.eye(8, dtype=bool), kind="safe")]
    fig = maps.plot_map_panels(panels, ncols=2)
    assert [a.get_title() for a in fig.axes if a.get_title()] == ["img", "rgb", "B", "truth"]
    _png(fig, tmp_path)
    with pytest.raises(InputError, match="kind"):
        maps.plot_map_panels([maps.MapPanel("x", np.zeros((2, 2)), kind="nope")])


def test_rate_bars_heights_wilson_bars_and_absent_series(tmp_path):
    # Wilson 95 % by hand (z = 1.96): 3/10 -> (0.1078, 0.6032); 5/20 -> p = 0.25,
    # centre (0.25 + 0.09604) / 1.19207 = 0.29028, half 1.96 * 0.10852 / 1.19207 = 0.17842
    # -> (0.1119, 0.4687); 0/8 -> centre = half = (1.96^2 / 16) / (1 + 1.96^2 / 8) = 0.1622.
    panel = counts.RateBarPanel("Missed-hazard rate", "rate",
                                errors=np.array([[3, 0], [0, 5]]),
                                cells=np.array([[10, 0], [8, 20]]))
    fig = counts.plot_rate_bars([panel], ["camera+lidar", "lidar"], ["camera", "fused"])
    ax = fig.axes[0]
    bars = sorted((round(p.get_x() + p.get_width() / 2, 6), p.get_height())
                  for p in ax.patches)
    assert [h for _, h in bars] == pytest.approx([0.3, 0.0, 0.25])  # no bar for 0 cells
    cols = [to_rgb(p.get_facecolor()) for p in sorted(ax.patches, key=lambda p: p.get_x())]
    assert cols == [to_rgb(style.SENSOR_COLORS["camera"]), to_rgb(style.SENSOR_COLORS["camera"]),
                    to_rgb(style.SENSOR_COLORS["fused"])]
    segs = sorted((float(s[:, 1].min()), float(s[:, 1].max()))
                  for c in ax.containers if isinstance(c, ErrorbarContainer)
                  for s in c.lines[2][0].get_segments())
    assert segs[0] == pytest.approx((0.0, 0.3244), abs=1e-4)
    assert segs[1] == pytest.approx((0.1078, 0.6032), abs=1e-4)
    assert segs[2] == pytest.approx((0.1119, 0.4687), abs=1e-4)
    # the lone bar of group 0 sits on its tick; group 1's two bars straddle theirs
    assert bars[0][0] == pytest.approx(0.0)
    assert bars[1][0] + bars[2][0] == pytest.approx(2.0)
    _png(fig, tmp_path)
    with pytest.raises(InputError, match="errors"):
        counts.plot_rate_bars([counts.RateBarPanel("x", "y", np.array([[5]]), np.array([[4]]))],
                              ["a"], ["fused"])
    with pytest.raises(InputError, match="errors"):
        counts.plot_rate_bars([panel], ["a"], ["camera", "fused"])


def test_curve_panels_log_inverted_axis_and_rows(tmp_path):
    x = np.array([1000.0, 500.0, 60.0])
    panels = [curves.CurvePanel(f"p{k}", "rate", [curves.Curve("lidar", x, x / 1000.0,
                                                               sensor="lidar", linewidth=3.0,
                                                               zorder=1.5)])
              for k in range(4)]
    fig = curves.plot_curve_panels(panels, xlabel="Altitude (m)", ncols=3, xscale="log",
                                   invert_x=True)
    visible = [a for a in fig.axes if a.get_visible()]
    assert len(fig.axes) == 6 and len(visible) == 4  # 2 rows of 3, two left empty
    ax = visible[0]
    assert ax.get_xscale() == "log"
    lo, hi = ax.get_xlim()
    assert lo > hi  # decreasing to the right
    assert ax.lines[0].get_linewidth() == 3.0 and ax.lines[0].get_zorder() == 1.5
    _png(fig, tmp_path)
    labels = {t.get_text() for t in ax.get_xticklabels()}
    assert {"100", "200", "500", "1000"} <= labels  # plain numbers, not 10^2
    with pytest.raises(InputError, match="xscale"):
        curves.plot_curve_panels(panels, xlabel="x", xscale="symlog")


def test_track_panels_mark_final_site_by_truth(tmp_path):
    from landsight.scenes.grid import GeoGrid

    g = GeoGrid.centered(20, 20, 1.0)
    xmin, ymin, xmax, ymax = g.bounds
    bg = maps.MapPanel("F", np.full((20, 20), 255.0), kind="hazard",
                       extent=(xmin, xmax, ymin, ymax))
    safe = tracks.TrackPanel("a", np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 2.0]),
                             np.array([300.0, 200.0, 100.0]), (0.0, 0.0), True,
                             background=bg, view=(-5.0, 5.0, -5.0, 5.0))
    unsafe = tracks.TrackPanel("b", np.array([np.nan, 3.0]), np.array([np.nan, -3.0]),
                               np.array([300.0, 100.0]), (1.0, 1.0), False,
                               nadir_x_m=np.array([0.0, 2.0]), nadir_y_m=np.array([0.0, 0.0]))
    fig = tracks.plot_track_panels([safe, unsafe])
    a, b = fig.axes[:2]
    assert a.get_xlim() == (-5.0, 5.0)
    assert len(a.collections[0].get_offsets()) == 3
    assert len(b.collections[0].get_offsets()) == 1  # the step without a site is skipped
    assert b.collections[0].get_array().tolist() == [100.0]  # coloured by altitude
    final_a = [ln for ln in a.lines if ln.get_marker() == "o"]
    final_b = [ln for ln in b.lines if ln.get_marker() == "X"]
    assert to_rgb(final_a[-1].get_color()) == to_rgb(style.SAFE_SITE_COLOR)
    assert to_rgb(final_b[-1].get_color()) == to_rgb(style.UNSAFE_SITE_COLOR)
    assert list(final_b[-1].get_xdata()) == [3.0]
    assert [ln for ln in b.lines if ln.get_marker() == "^"]  # the drifting nadir track
    assert not [ln for ln in a.lines if ln.get_marker() == "^"]
    _png(fig, tmp_path)
