"""Beam casting: the fast Dr.Jit kernel against Mitsuba's own surface interaction, a numpy
reimplementation over per-ray intersections, and closed-form ranges in scalar_rgb."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from landsight.renderers.range_measurement import RANGE_MODES
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

ROOT = Path(__file__).resolve().parents[2]


def _wavy_terrain(n=96, cell=0.5):
    """Smooth sines plus a few bumps: a non-trivial normal everywhere, no near-ties."""
    g = GeoGrid.centered(n, n, cell)
    x, y = g.meshgrid()
    z = 1.5 * np.sin(x / 3.0) * np.cos(y / 4.0) + 0.4 * np.sin(0.9 * x + 0.4 * y)
    return Terrain(z.astype(np.float32), g)


def _scene(terrain, albedo_map=None):
    from landsight.renderers.scene import build_scene

    return build_scene(terrain, surface=Surface(albedo_map=albedo_map))


def test_face_normals_are_the_mesh_triangle_normals(variant):
    if not variant.startswith(("llvm", "cuda")):
        pytest.skip(f"face normal table is a JIT-variant path, not {variant}")
    from landsight.renderers.mesh import mesh_arrays
    from landsight.renderers.ray_trace import face_normals

    terrain = _wavy_terrain(24)
    ts = _scene(terrain)
    got = np.stack([np.asarray(c) for c in face_normals(ts)], axis=-1)
    verts, faces = mesh_arrays(terrain, ts.frame)
    p = verts.astype(np.float64)[faces]
    want = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    want /= np.linalg.norm(want, axis=-1, keepdims=True)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, atol=2e-6)
    assert np.all(got[:, 2] > 0)  # wound upward (renderers.mesh)
    assert face_normals(ts) is face_normals(ts)  # cached on the scene


@pytest.mark.parametrize("range_mode", RANGE_MODES)
def test_face_normal_kernel_equals_mitsuba_surface_interaction(variant, range_mode):
    if not variant.startswith(("llvm", "cuda")):
        pytest.skip(f"JIT kernel only, not {variant}")
    from landsight.renderers.beam_pattern import flash_tangents, subray_pattern
    from landsight.renderers.ray_trace import _cast_jit

    rng = np.random.default_rng(3)
    terrain = _wavy_terrain()
    ts = _scene(terrain, rng.uniform(0.1, 0.5, terrain.shape).astype(np.float32))
    tr, tu = flash_tangents(12, 10, 20.0, 24.0)
    off, w = subray_pattern(32, 0.02, lambda psi: np.exp(-2.0 * (psi / 0.02) ** 2))
    pose = Pose(1.0, -2.0, 40.0, Attitude(3.0, -2.0, 15.0))
    kw = dict(min_range_m=1.0, max_range_m=500.0, max_incidence_deg=60.0,
              range_mode=range_mode, threshold_rel=0.3)
    fast = _cast_jit(ts, pose, tr, tu, off, w, **kw)
    ref = _cast_jit(ts, pose, tr, tu, off, w, use_face_normals=False, **kw)
    np.testing.assert_array_equal(fast.returned, ref.returned)
    np.testing.assert_allclose(fast.range_m, ref.range_m, rtol=1e-6)
    np.testing.assert_allclose(fast.power, ref.power, rtol=1e-5)
    assert fast.returned.all()


@pytest.mark.parametrize("range_mode", RANGE_MODES)
def test_jit_kernel_matches_numpy_per_ray_model(variant, range_mode):
    from landsight.renderers.beam_pattern import flash_tangents, subray_pattern
    from landsight.renderers.ray_trace import _cast_numpy, cast_beams

    rng = np.random.default_rng(4)
    terrain = _wavy_terrain()
    amap = rng.uniform(0.1, 0.5, terrain.shape).astype(np.float32)
    ts = _scene(terrain, amap)
    tr, tu = flash_tangents(6, 5, 16.0, 18.0)
    off, w = subray_pattern(16, 0.01, lambda psi: np.exp(-2.0 * (psi / 0.01) ** 2))
    pose = Pose(0.5, 1.0, 30.0, Attitude(-4.0, 2.0, 30.0))
    kw = dict(min_range_m=1.0, max_range_m=500.0, max_incidence_deg=90.0,
              range_mode=range_mode, threshold_rel=0.5)
    got = cast_beams(ts, pose, tr, tu, off, w, **kw)
    want = _cast_numpy(ts, pose, tr, tu, off, w, **kw)
    np.testing.assert_array_equal(got.returned, want.returned)
    assert got.returned.all()
    # float32 kernel vs float64 numpy on the same float32 rays
    np.testing.assert_allclose(got.range_m, want.range_m, rtol=2e-5)
    np.testing.assert_allclose(got.power, want.power, rtol=1e-4)
    np.testing.assert_allclose(got.directions, want.directions, atol=1e-6)


_SCALAR_SCRIPT = r"""
import json, sys
import numpy as np
from landsight.renderers.backend import set_variant
variant = set_variant()
from landsight.renderers.lidar import LidarModel, scan_lidar
from landsight.renderers.radar import RadarModel, scan_radar
from landsight.renderers.scene import build_scene
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.scenes.terrain import Terrain
ideal = {"noise_m": 0.0, "range_resolution_m": 0.0}
g = GeoGrid.centered(16, 16, 2.0)
ts = build_scene(Terrain(np.zeros((16, 16), np.float32), g))
lid = scan_lidar(ts, Pose(0.0, 0.0, 20.0),
                 LidarModel(rows=3, cols=4, fov_x_deg=40.0, fov_y_deg=30.0, subrays=1,
                            **ideal))
g2 = GeoGrid.centered(16, 16, 40.0)
ts2 = build_scene(Terrain(np.zeros((16, 16), np.float32), g2))
rad = scan_radar(ts2, Pose(0.0, 0.0, 300.0),
                 RadarModel(rows=2, cols=2, subrays=48, range_mode="centroid", **ideal))
print(json.dumps({"variant": variant,
                  "lidar": {"range": lid.range_m.tolist(), "valid": lid.valid.tolist(),
                            "x": lid.x_m.tolist(), "intensity": lid.intensity.tolist(),
                            "tan_right": lid.tan_right.tolist(), "tan_up": lid.tan_up.tolist()},
                  "radar": {"range": rad.range_m.tolist(), "valid": rad.valid.tolist()}}))
"""


def test_scalar_variant_scans_through_per_ray_intersections(variant):
    env = dict(os.environ, LANDSIGHT_VARIANT="scalar_rgb",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    env.pop("DRJIT_LIBLLVM_PATH", None)
    proc = subprocess.run([sys.executable, "-c", _SCALAR_SCRIPT], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["variant"] == "scalar_rgb"
    lid = out["lidar"]
    tr, tu = np.asarray(lid["tan_right"]), np.asarray(lid["tan_up"])
    # a nadir sensor's beam (tr, tu, -1) meets z = 0 at range h sqrt(1 + tr^2 + tu^2)
    h = 20.0
    assert np.all(lid["valid"])
    np.testing.assert_allclose(lid["range"], h * np.sqrt(1 + tr**2 + tu**2), rtol=1e-5)
    np.testing.assert_allclose(lid["x"], h * tr, atol=1e-4)
    cos_t = 1.0 / np.sqrt(1 + tr**2 + tu**2)
    np.testing.assert_allclose(lid["intensity"], 0.25 * cos_t / (h / cos_t) ** 2, rtol=1e-4)
    # the radar: the same model in the JIT kernel of this process (a peer implementation)
    from landsight.renderers.radar import RadarModel, scan_radar
    from landsight.renderers.scene import build_scene

    ts2 = build_scene(Terrain(np.zeros((16, 16), np.float32), GeoGrid.centered(16, 16, 40.0)))
    rad = scan_radar(ts2, Pose(0.0, 0.0, 300.0),
                     RadarModel(rows=2, cols=2, subrays=48, range_mode="centroid",
                                noise_m=0.0, range_resolution_m=0.0))
    assert np.all(out["radar"]["valid"]) and rad.valid.all()
    np.testing.assert_allclose(out["radar"]["range"], rad.range_m, rtol=1e-5)
    # and the centroid lies beyond the beam-centre range (footprint on a plane)
    assert np.all(rad.range_m > 300.0 / -rad.directions[..., 2])


def test_sensor_frame_subrays_rotate_into_the_world_construction(variant):
    """The cached sensor-frame sub-ray directions, rotated by a tilted pose, are the
    directions the numpy path builds in the world (Pose.directions + beam_bases)."""
    if not variant.startswith(("llvm", "cuda")):
        pytest.skip(f"device arrays of a JIT variant, not {variant}")
    from landsight.renderers.beam_pattern import beam_bases, flash_tangents, subray_pattern
    from landsight.renderers.ray_trace import sensor_subray_directions

    ts = _scene(_wavy_terrain(16))
    tr, tu = flash_tangents(5, 7, 30.0, 20.0)
    off, _ = subray_pattern(9, 0.02, lambda psi: np.exp(-psi))
    pose = Pose(1.0, 2.0, 50.0, Attitude(7.0, -11.0, 33.0))
    rot = pose.rotation()
    s = np.stack([np.asarray(c) for c in sensor_subray_directions(
        ts, tr, tu, off, float(np.sign(np.linalg.det(rot))))], axis=-1).astype(np.float64)
    db = pose.directions(tr.ravel(), tu.ravel())
    u, v = beam_bases(db, pose)
    want = (db[:, None, :] + off[None, :, 0, None] * u[:, None, :]
            + off[None, :, 1, None] * v[:, None, :])
    want = (want / np.linalg.norm(want, axis=-1, keepdims=True)).reshape(-1, 3)
    np.testing.assert_allclose(s @ rot.T, want, atol=2e-7)
    # kept on the scene: the same arrays for the same pattern, a few patterns at most
    again = sensor_subray_directions(ts, tr, tu, off, float(np.sign(np.linalg.det(rot))))
    assert again is sensor_subray_directions(ts, tr, tu, off,
                                             float(np.sign(np.linalg.det(rot))))
    for k in range(2, 8):
        sensor_subray_directions(ts, tr, tu, subray_pattern(k, 0.02, np.cos)[0])
    assert len(ts.extra["landsight.renderers.ray_trace.sensor_subrays"]) <= 4
