"""The report's drawing functions on small hand-made arrays (studies.figures)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.container import ErrorbarContainer

from landsight.core.errors import InputError
from landsight.studies.report.figures import counts, curves, maps, style, tracks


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


def test_rate_bars_heights_intervals_n_and_absent_series(tmp_path):
    nan = np.nan
    panel = counts.RateBarPanel("Missed-hazard rate", "rate",
                                value=np.array([[0.3, nan], [0.0, 0.25]]),
                                ci_low=np.array([[0.1, nan], [nan, 0.11]]),
                                ci_high=np.array([[0.6, nan], [nan, 0.47]]),
                                n=np.array([[10, 0], [1, 20]]))
    fig = counts.plot_rate_bars([panel], ["camera+lidar", "lidar"], ["camera", "fused"])
    ax = fig.axes[0]
    bars = sorted((round(p.get_x() + p.get_width() / 2, 6), p.get_height())
                  for p in ax.patches)
    assert [h for _, h in bars] == pytest.approx([0.3, 0.0, 0.25])  # no bar where n = 0
    cols = [to_rgb(p.get_facecolor()) for p in sorted(ax.patches, key=lambda p: p.get_x())]
    assert cols == [to_rgb(style.SENSOR_COLORS["camera"]), to_rgb(style.SENSOR_COLORS["camera"]),
                    to_rgb(style.SENSOR_COLORS["fused"])]
    segs = sorted((float(s[:, 1].min()), float(s[:, 1].max()))
                  for c in ax.containers if isinstance(c, ErrorbarContainer)
                  for s in c.lines[2][0].get_segments())
    # the bar over a single sample has no interval: two error bars for three bars
    assert segs == [pytest.approx((0.1, 0.6)), pytest.approx((0.11, 0.47))]
    texts = {t.get_text() for t in ax.texts}
    assert {"30\nn=10", "0.0\nn=1", "25\nn=20"} <= texts
    # the lone bar of group 0 sits on its tick; group 1's two bars straddle theirs
    assert bars[0][0] == pytest.approx(0.0)
    assert bars[1][0] + bars[2][0] == pytest.approx(2.0)
    assert style.count_series(fig)[0] == 2  # camera and fused
    _png(fig, tmp_path)
    with pytest.raises(InputError, match="value"):
        counts.plot_rate_bars([panel], ["a"], ["camera", "fused"])
    with pytest.raises(InputError, match="n"):
        counts.plot_rate_bars([counts.RateBarPanel("x", "y", *(np.array([[0.1]]),) * 3,
                                                   n=np.array([[-1]]))], ["a"], ["fused"])


def test_rate_bars_of_differences_span_zero():
    panel = counts.RateBarPanel("d", "difference", value=np.array([[-0.2], [0.1]]),
                                ci_low=np.array([[-0.3], [0.0]]),
                                ci_high=np.array([[-0.1], [0.2]]), n=np.array([[4], [4]]))
    ax = counts.plot_rate_bars([panel], ["a", "b"], ["fused"]).axes[0]
    lo, hi = ax.get_ylim()
    assert lo < -0.3 and hi > 0.2
    assert sorted(p.get_height() for p in ax.patches) == pytest.approx([-0.2, 0.1])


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


def test_bootstrap_interval_of_the_mean():
    from landsight.studies.experiment.metrics import bootstrap_mean_interval

    assert all(np.isnan(bootstrap_mean_interval([0.3])))  # one sample: no interval
    assert all(np.isnan(bootstrap_mean_interval([np.nan, 0.3])))
    # two values: resampled means are a, (a+b)/2, b with chances 1/4, 1/2, 1/4, so the
    # 2.5 % and 97.5 % quantiles are the two values themselves
    assert bootstrap_mean_interval([0.2, 0.6]) == pytest.approx((0.2, 0.6))
    assert bootstrap_mean_interval([0.4, 0.4, 0.4]) == pytest.approx((0.4, 0.4))
    # many normal values: close to mean +- 1.96 sd / sqrt(n)
    v = np.random.default_rng(5).normal(10.0, 2.0, 400)
    lo, hi = bootstrap_mean_interval(v)
    half = 1.959964 * v.std(ddof=1) / np.sqrt(v.size)
    assert lo == pytest.approx(v.mean() - half, abs=0.03)
    assert hi == pytest.approx(v.mean() + half, abs=0.03)
    assert bootstrap_mean_interval(v) == (lo, hi)  # seeded: the same every time
    assert bootstrap_mean_interval(v, level=0.5)[1] - bootstrap_mean_interval(v, level=0.5)[0] \
        < hi - lo
    with pytest.raises(InputError):
        bootstrap_mean_interval(v, level=1.0)


def test_count_series_counts_labelled_series_per_axes():
    x = np.array([1.0, 2.0, 3.0])
    many = [curves.Curve(f"s{k}", x, x * k / 10, sensor="lidar", lo=x * 0, hi=x * k / 5)
            for k in range(5)]
    fig = curves.plot_curve_panels([curves.CurvePanel("a", "y", many),
                                    curves.CurvePanel("b", "y", many[:2])], xlabel="x")
    assert style.count_series(fig) == (5, 2)  # a line and its band are one series
    bars = [curves.Curve("p", x, x / 4, lo=x / 8, hi=x / 3, interval="bars")]
    fig = curves.plot_curve_panels([curves.CurvePanel("c", "y", bars)], xlabel="x")
    assert style.count_series(fig) == (1,)


def test_curve_panels_write_n_row_notes_and_row_titles(tmp_path):
    x = np.array([10.0, 20.0, 30.0])
    a = curves.Curve("camera", x, np.array([0.1, np.nan, 0.3]), sensor="camera",
                     n=np.array([2, 0, 1]))
    b = curves.Curve("fused", x, np.array([0.2, np.nan, 0.4]), n=np.array([3, 0, 1]),
                     point_labels=["5 cells", "0 cells", "7 cells"])
    empty = curves.Curve("lidar", x, np.full(3, np.nan), sensor="lidar", n=np.zeros(3, int))
    fig = curves.plot_curve_panels([curves.CurvePanel("p", "y", [a, b]),
                                    curves.CurvePanel("q", "y", [empty])], xlabel="x",
                                   ncols=1, row_titles=["row one", "row two"])
    top, bottom = fig.axes[:2]
    texts = [t.get_text() for t in top.texts]
    assert {"n=2-3", "n=0", "n=1", "5 cells", "0 cells", "7 cells"} <= set(texts)
    assert "no point: nothing scored here (n = 0)" in [t.get_text() for t in bottom.texts]
    assert top.get_xlim() == bottom.get_xlim()  # an all-NaN panel keeps the others' x axis
    assert [sf._suptitle.get_text() for sf in fig.subfigs] == ["row one", "row two"]
    _png(fig, tmp_path)
    with pytest.raises(InputError, match="row_titles"):
        curves.plot_curve_panels([curves.CurvePanel("p", "y", [a])], xlabel="x",
                                 row_titles=["a", "b"])


def test_error_bar_curves_are_dodged_apart():
    x = np.array([10.0, 20.0])
    same = [curves.Curve(f"g{k}", x, np.array([0.5, 0.5]), lo=np.array([0.4, 0.4]),
                         hi=np.array([0.6, 0.6]), interval="bars") for k in range(3)]
    ax = curves.plot_curve_panels([curves.CurvePanel("p", "y", same)], xlabel="x").axes[0]
    firsts = sorted(float(line.get_xdata()[0]) for line in ax.lines
                    if line.get_label().startswith("g"))
    assert firsts[0] < 10.0 < firsts[2] and firsts[1] == pytest.approx(10.0)


def test_heatmap_cells_values_text_and_empty_cells(tmp_path):
    from landsight.studies.report.figures import grids

    value = np.array([[0.1, np.nan], [0.9, 0.5]])
    text = [["0.10\nn=2", "no sample"], ["0.90\nn=2", "0.50\nn=1"]]
    fig = grids.plot_heatmap_panels([grids.HeatmapPanel("missed", value, text, "rate")],
                                    ["15", "45"], ["50", "70"], "Sun elevation (deg)",
                                    "Altitude (m)")
    ax = fig.axes[0]
    arr = ax.images[0].get_array()
    assert np.ma.getmaskarray(arr).tolist() == [[False, True], [False, False]]
    cells = {t.get_position(): (t.get_text(), to_rgb(t.get_color())) for t in ax.texts}
    # positions are (column, row); the first row is drawn at the bottom
    assert cells[(1, 0)] == ("no sample", (0.0, 0.0, 0.0))
    assert cells[(0, 0)] == ("0.10\nn=2", (1.0, 1.0, 1.0))  # dark viridis cell: white text
    assert cells[(0, 1)] == ("0.90\nn=2", (0.0, 0.0, 0.0))  # yellow cell: black text
    _png(fig, tmp_path)
    with pytest.raises(InputError, match="value"):
        grids.plot_heatmap_panels([grids.HeatmapPanel("m", value[:1], text, "r")],
                                  ["a", "b"], ["c", "d"], "x", "y")
