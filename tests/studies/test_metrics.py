"""Metrics on hand-counted grids, and the Wilson interval against a tabulated value."""

import numpy as np
import pytest

from landsight.scenes.grid import GeoGrid
from landsight.studies.experiment.metrics import (
    cell_metrics,
    confusion_matrix,
    footprint_truly_safe,
    hazard_class,
    shadow_misclassification,
    wilson_interval,
)


def test_hazard_class_edges():
    # 0.25 below the crossovers of the default triangles (42.5, 127.5, 212.5)
    assert hazard_class([0, 42.2, 42.25, 127.2, 127.25, 212.2, 212.25, 255]).tolist() == [
        0, 0, 1, 1, 2, 2, 3, 3]
    # a value at a crossover (equal membership) goes to the safer class
    assert hazard_class([42.5, 127.5, 212.5]).tolist() == [1, 2, 3]


def test_cell_metrics_hand_counted():
    pred = np.array([[255, 255, 0, 0], [255, 170, 255, 0]], float)
    unknown = np.array([[0, 0, 0, 0], [0, 0, 0, 1]], bool)
    truth = np.array([[1, 0, 1, 0], [1, 1, 0, 0]], bool)
    m = cell_metrics(pred, unknown, truth)
    # known cells: 7. truly unsafe known: (0,1),(0,3),(1,2) -> 3; called safe: (0,1),(1,2) -> 2
    assert m["missed_hazard_rate"] == pytest.approx(2 / 3)
    # truly safe known: (0,0),(0,2),(1,0),(1,1) -> 4; called not safe: (0,2),(1,1) -> 2
    assert m["false_alarm_rate"] == pytest.approx(2 / 4)
    assert m["coverage"] == pytest.approx(7 / 8)
    assert m["accuracy"] == pytest.approx(3 / 7)


def test_confusion_counts():
    t = np.array([0, 0, 3, 3, 2, 1])
    p = np.array([0, 3, 3, 3, 1, 1])
    cm = confusion_matrix(p, t)
    assert cm[0, 0] == 1 and cm[0, 3] == 1 and cm[3, 3] == 2 and cm[2, 1] == 1 and cm[1, 1] == 1
    assert cm.sum() == 6


def test_shadow_misclassification():
    pred = np.array([0, 0, 255, 255, 0, 255], float)
    truth = np.array([1, 1, 1, 1, 1, 0], bool)
    shadow = np.array([1, 1, 1, 0, 0, 1], bool)
    r = shadow_misclassification(pred, np.zeros(6, bool), truth, shadow)
    assert r["shadowed_safe_called_unsafe"] == pytest.approx(2 / 3)
    assert r["lit_safe_called_unsafe"] == pytest.approx(1 / 2)


def test_footprint_truly_safe():
    g = GeoGrid.centered(20, 20, 1.0)
    safe = np.ones(g.shape, bool)
    safe[5, 5] = False  # centre of cell (5,5): x = -4.5, y = 4.5
    assert not footprint_truly_safe(safe, g, -4.5, 4.5, 2.0)
    assert footprint_truly_safe(safe, g, 3.0, -3.0, 4.0)
    assert not footprint_truly_safe(safe, g, 9.5, 0.0, 4.0)  # reaches past the edge


def test_wilson_interval_tabulated():
    # 45 successes out of 50, 95 %: (0.7864, 0.9565) (Wilson 1927; e.g. Newcombe 1998 method 3)
    lo, hi = wilson_interval(45, 50)
    assert lo == pytest.approx(0.7864, abs=5e-4) and hi == pytest.approx(0.9565, abs=5e-4)
