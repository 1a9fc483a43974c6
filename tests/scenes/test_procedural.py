"""Procedural terrains: determinism, composition, label raster, hazard content, input checks."""

import json

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.craters import crater_profile
from landsight.scenes.grid import GeoGrid
from landsight.scenes.procedural import (
    TERRAIN_KINDS,
    CliffWall,
    CraterPopulation,
    FractalRelief,
    RockPopulation,
    compose,
    generate,
)
from landsight.scenes.terrain import CRATER_LABEL_BASE, ROCK_LABEL_BASE, Terrain

#: What each kind promises (kind_components): rocks, craters, scarp height (m) or None.
KIND_PROMISES = {
    "default": (True, True, 2.0),
    "rockfield": (True, False, None),
    "craters": (False, True, None),
    "cliff": (False, False, 8.0),
    "flat": (False, False, None),
}


def _slope_deg(t: Terrain) -> np.ndarray:
    gy, gx = np.gradient(t.elevation_m.astype(float), t.grid.cell_size_m)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


@pytest.mark.parametrize("kind", TERRAIN_KINDS)
def test_each_kind_has_the_hazards_it_promises(kind):
    rocks, craters, scarp_m = KIND_PROMISES[kind]  # a new kind needs its promise here
    t = generate(kind, seed=1, size_cells=128, cell_size_m=0.5)
    assert t.shape == (128, 128) and t.grid.cell_size_m == 0.5
    assert (len(t.rocks) > 0) == rocks == bool((t.labels >= ROCK_LABEL_BASE).any())
    crater_cells = (t.labels >= CRATER_LABEL_BASE) & (t.labels < ROCK_LABEL_BASE)
    assert (len(t.craters) > 0) == craters == bool(crater_cells.any())
    cliff = t.metadata["cliff"]
    assert (None if cliff is None else cliff["height_m"]) == scarp_m


def test_cliff_kind_is_a_scarp_rising_east():
    t = generate("cliff", seed=1, size_cells=128, cell_size_m=0.5)
    z = t.elevation_m.astype(float)
    assert z[:, -10:].mean() - z[:, :10].mean() == pytest.approx(8.0, abs=0.5)
    assert _slope_deg(t).max() > 60.0  # 8 m over a 3 m wide face


def test_flat_kind_has_no_slope_a_lander_minds():
    # docs/method.md section 9: slopes above 10-15 deg matter
    assert _slope_deg(generate("flat", seed=1, size_cells=128, cell_size_m=0.5)).max() < 10.0


def test_rockfield_kind_is_rockier_than_default():
    for seed in (1, 2):
        assert len(generate("rockfield", seed=seed, size_cells=128).rocks) > \
            len(generate("default", seed=seed, size_cells=128).rocks)


@pytest.mark.parametrize("kind", TERRAIN_KINDS)
def test_deterministic_per_seed(kind):
    a = generate(kind, seed=4, size_cells=96)
    b = generate(kind, seed=4, size_cells=96)
    c = generate(kind, seed=5, size_cells=96)
    assert isinstance(a, Terrain)
    assert a.elevation_m.dtype == np.float32 and a.elevation_m.shape == (96, 96)
    np.testing.assert_array_equal(a.elevation_m, b.elevation_m)
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_array_equal(a.rocks, b.rocks)
    np.testing.assert_array_equal(a.craters, b.craters)
    assert not np.array_equal(a.elevation_m, c.elevation_m)
    assert a.name == f"procedural:{kind} seed=4"
    json.dumps(a.metadata)  # provenance is JSON-ready (EXR headers)
    assert a.metadata["kind"] == kind and a.metadata["seed"] == 4


def test_centred_on_origin_near_zero():
    t = generate("default", seed=1, size_cells=200, cell_size_m=0.5)
    assert t.grid.center_m == (0.0, 0.0)
    assert t.grid.bounds == (-50.0, -50.0, 50.0, 50.0)
    assert abs(float(t.elevation_m.mean())) < 1.0
    assert not t.nodata_mask.any()


def test_flat_without_relief_is_a_plane():
    t = generate("flat", seed=0, size_cells=16, relief=None)
    np.testing.assert_array_equal(t.elevation_m, 0.0)
    np.testing.assert_array_equal(t.labels, 0)


def test_components_draw_from_independent_streams():
    full = generate("default", seed=3, size_cells=128)
    no_rocks = generate("default", seed=3, size_cells=128, rocks=None)
    np.testing.assert_array_equal(full.craters, no_rocks.craters)
    assert len(no_rocks.rocks) == 0
    # Rocks only ever raise the surface, and exactly on rock-labelled cells.
    dz = full.elevation_m.astype(float) - no_rocks.elevation_m.astype(float)
    rock = full.labels >= ROCK_LABEL_BASE
    assert np.all(dz[rock] > 0)
    np.testing.assert_allclose(dz[~rock], 0.0, atol=1e-5)


def test_overrides():
    t = generate("rockfield", seed=0, size_cells=128, rocks={"k": 0.40})
    base = generate("rockfield", seed=0, size_cells=128)
    assert t.metadata["rocks"]["k"] == 0.40
    assert len(t.rocks) > len(base.rocks)
    t2 = generate("flat", seed=0, size_cells=64, cliff=CliffWall(height_m=3.0, width_m=1.0))
    assert t2.metadata["cliff"]["height_m"] == 3.0
    t3 = generate("flat", seed=0, size_cells=64, craters={"density_per_km2": 20000.0})
    assert len(t3.craters) > 0


def test_label_raster_against_brute_force():
    t = generate("default", seed=2, size_cells=128, cell_size_m=0.5,
                 rocks={"k": 0.3}, craters={"density_per_km2": 3000.0})
    assert len(t.rocks) > 20 and len(t.craters) > 5
    x, y = t.grid.meshgrid()
    expected = np.zeros(t.shape, np.int64)
    for j, c in enumerate(t.craters):  # later craters relabel earlier ones
        expected[np.hypot(x - c["x_m"], y - c["y_m"]) <= c["diameter_m"] / 2] = \
            CRATER_LABEL_BASE + j
    best = np.zeros(t.shape)
    for i, r in enumerate(t.rocks):  # the highest rock top owns the cell
        s2 = ((x - r["x_m"]) ** 2 + (y - r["y_m"]) ** 2) / (r["diameter_m"] / 2) ** 2
        h = np.where(s2 < 1, r["height_m"] * np.sqrt(np.clip(1 - s2, 0, None)), 0.0)
        wins = (h > 0) & (h >= best)
        best[wins] = h[wins]
        expected[wins] = ROCK_LABEL_BASE + i
    np.testing.assert_array_equal(t.labels, expected)
    # The cell holding each rock's centre is under a rock.
    rr, cc = t.grid.rc_of(t.rocks["x_m"], t.rocks["y_m"])
    ok = (rr >= 0) & (rr < t.shape[0]) & (cc >= 0) & (cc < t.shape[1])
    assert np.all(t.labels[rr[ok], cc[ok]] >= ROCK_LABEL_BASE)


def test_compose_crater_profile_on_plane():
    g = GeoGrid.centered(128, 128, 0.5)
    pop = CraterPopulation(density_per_km2=4000.0, d_min_m=3.0, d_max_m=10.0)
    t = compose(g, seed=1, craters=pop)
    x, y = g.meshgrid()
    expected = np.zeros(g.shape)
    for c in t.craters:
        expected += crater_profile(np.hypot(x - c["x_m"], y - c["y_m"]), c["diameter_m"])
    np.testing.assert_allclose(t.elevation_m, expected, atol=1e-5)
    np.testing.assert_allclose(t.craters["depth_m"], 0.2 * t.craters["diameter_m"])


def test_default_terrain_has_lander_hazards_and_safe_ground():
    # docs/method.md section 9: rocks taller than 0.3-0.55 m and slopes above 10-15 deg matter.
    t = generate("default", seed=0)
    assert t.shape == (256, 256) and t.grid.cell_size_m == 0.5
    tall = t.rocks["height_m"] > 0.5
    assert tall.sum() >= 30
    z = t.elevation_m.astype(float)
    gy, gx = np.gradient(z, 0.5)
    slope = np.degrees(np.arctan(np.hypot(gx, gy)))
    assert (slope > 15.0).mean() > 0.005
    assert len(t.craters) >= 3
    safe = (slope < 10.0) & (t.labels < ROCK_LABEL_BASE)
    assert safe.mean() > 0.7


def test_coarse_grid_keeps_only_resolvable_hazards():
    t = generate("default", seed=0, size_cells=128, cell_size_m=2.0,
                 rocks={"k": 0.4}, craters={"density_per_km2": 50000.0})
    assert len(t.craters) > 0 and len(t.rocks) > 0
    assert t.craters["diameter_m"].min() >= 4 * 2.0  # four cells
    assert t.rocks["diameter_m"].min() >= 2 * 2.0  # two cells


def test_compose_all_blocks_explicitly():
    g = GeoGrid.centered(64, 80, 1.0, center_x_m=100.0, center_y_m=-20.0)
    t = compose(g, seed=7, relief=FractalRelief(rms_slope_deg=2.0),
                craters=CraterPopulation(density_per_km2=5000.0), rocks=RockPopulation(k=0.2),
                cliff=CliffWall(height_m=5.0, azimuth_deg=0.0, offset_m=0.0, width_m=2.0))
    assert t.shape == (64, 80) and t.grid == g
    z = t.elevation_m.astype(float)
    # Scarp rises to the north through the grid centre: north rows ~5 m above south rows.
    assert z[:5].mean() - z[-5:].mean() == pytest.approx(5.0, abs=1.0)


def test_unknown_kind_message():
    with pytest.raises(InputError) as err:
        generate("x")
    assert err.value.field == "--terrain"
    assert err.value.message == "must be one of default, rockfield, craters, cliff, flat, got 'x'"


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"size_cells": 1}, "size_cells"), ({"size_cells": 2.5}, "size_cells"),
    ({"cell_size_m": 0.0}, "cell_size_m"), ({"cell_size_m": float("nan")}, "cell_size_m"),
    ({"seed": -1}, "--seed"), ({"seed": 1.5}, "--seed"),
    ({"wind": 3}, "wind"), ({"rocks": {"kk": 0.1}}, "rocks.kk"),
    ({"rocks": {"k": 0.9}}, "rocks.k"), ({"relief": 5}, "relief"),
    ({"cliff": {"width_m": -1.0}}, "cliff.width_m"),
])
def test_bad_inputs(kwargs, field):
    with pytest.raises(InputError) as err:
        generate("default", **{"size_cells": 32, **kwargs})
    assert err.value.field == field


def test_compose_rejects_wrong_types():
    g = GeoGrid.centered(8, 8, 1.0)
    with pytest.raises(InputError) as err:
        compose(g, seed=0, rocks=CraterPopulation())
    assert err.value.field == "rocks"
