"""ML-ready frame metadata: K and camera-to-world project the hit points onto their own
pixel centres, the quaternion agrees with scipy, the sun's camera-frame vector with a direct
computation; typed header attributes read by plain OpenEXR equal the sidecar JSON; old
files (no truth channels, no attributes) still read, new ones round-trip."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import OpenEXR
import pytest
from scipy.spatial.transform import Rotation

from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Attitude, Pose
from landsight.scenes.sun import Sun
from landsight.scenes.terrain import Terrain

N_PX = 64
# projected coordinates and an elevation large enough that the scene frame is offset
X0, Y0, Z0 = 612_345.0, 4_012_345.0, 1500.0
CRS = "EPSG:32633"
SUN = Sun(35.0, 200.0)
POSE = Pose(X0 + 3.0, Y0 - 2.0, Z0 + 40.0, Attitude(roll_deg=8.0, pitch_deg=-5.0,
                                                    yaw_deg=30.0))


@pytest.fixture(scope="module")
def written(variant, tmp_path_factory):
    """A tilted 64^2 frame of an offset, georeferenced terrain, written to camera.exr."""
    from rasterio.crs import CRS as RasterioCRS

    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.frame import write_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    n = 160
    yy, xx = np.mgrid[0:n, 0:n]
    z = (Z0 + 1.5 * np.sin(xx / 9.0) * np.cos(yy / 7.0)).astype(np.float32)
    terrain = Terrain(z, GeoGrid.centered(n, n, 0.5, X0, Y0), name="offset",
                      metadata={"crs": CRS, "crs_wkt": RasterioCRS.from_string(CRS).to_wkt()})
    tscene = build_scene(terrain, SUN, robust=True)
    frame = render_frame(tscene, CameraModel.from_fov(50.0, N_PX, N_PX), POSE,
                         settings=RenderSettings(spp=1, seed=11))
    assert np.any(frame.scene_frame.offset != 0) and frame.valid.mean() > 0.95
    path = write_frame(frame, tmp_path_factory.mktemp("frame") / "camera.exr")
    with OpenEXR.File(str(path), header_only=True) as f:
        header = dict(f.header())  # the live header is emptied on close
    sidecar = json.loads(path.with_suffix(".json").read_text())
    return frame, path, header, sidecar, terrain


def test_k_and_camera_to_world_project_hit_points_onto_their_pixel_centres(written):
    from landsight.renderers.frame import read_frame

    _, path, header, _, _ = written
    frame = read_frame(path)
    k, c2w, offset = header["K"], header["camera_to_world"], header["scene_frame_offset_m"]
    # world = P + offset (float64), then camera = c2w^-1 world, then pixels = K camera
    world = frame.position_m.astype(np.float64) + offset
    cam = (world - c2w[:3, 3]) @ c2w[:3, :3]
    uvw = cam @ k.T
    u, v = uvw[..., 0] / uvw[..., 2], uvw[..., 1] / uvw[..., 2]
    rows, cols = np.mgrid[0:N_PX, 0:N_PX]
    ok = frame.valid
    assert ok.sum() > 0.95 * N_PX * N_PX and (cam[..., 2][ok] > 0).all()
    err = np.hypot(u - (cols + 0.5), v - (rows + 0.5))[ok]
    assert err.max() < 0.01, err.max()
    # closed form of K: f = (W / 2) / tan(fov / 2), principal point at the image centre
    f = 0.5 * N_PX / np.tan(np.radians(25.0))
    np.testing.assert_allclose(k, [[f, 0, 32], [0, f, 32], [0, 0, 1]], rtol=1e-12)
    # the OpenGL / Blender pose: the camera looks along its -z, image up is +y
    gl = header["camera_to_world_opengl"]
    cg = (world - gl[:3, 3]) @ gl[:3, :3]
    u_gl = k[0, 2] + k[0, 0] * cg[..., 0] / -cg[..., 2]
    v_gl = k[1, 2] - k[1, 1] * cg[..., 1] / -cg[..., 2]
    assert np.hypot(u_gl - (cols + 0.5), v_gl - (rows + 0.5))[ok].max() < 0.01


def test_quaternion_agrees_with_scipy(written):
    from landsight.renderers.frame_meta import rotation_quaternion

    _, _, header, sidecar, _ = written
    rot = np.asarray(sidecar["camera_to_world"])[:3, :3]
    assert np.linalg.det(rot) == pytest.approx(1.0)
    x, y, z, w = Rotation.from_matrix(rot).as_quat()
    want = np.array([w, x, y, z]) * np.sign(w)
    np.testing.assert_allclose(sidecar["quaternion_wxyz"], want, atol=1e-12)
    np.testing.assert_allclose(header["quaternion_wxyz"], want, atol=1e-6)  # float32
    # random rotations and the half turns (w = 0) of nadir views
    rng = np.random.default_rng(5)
    mats = [*Rotation.random(200, random_state=rng).as_matrix(), np.diag([1.0, -1, -1]),
            np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]
    for m in mats:
        q = rotation_quaternion(m)
        x, y, z, w = Rotation.from_matrix(m).as_quat()
        ref = np.array([w, x, y, z])
        assert q[0] >= 0 and np.linalg.norm(q) == pytest.approx(1.0)
        assert min(np.abs(q - ref).max(), np.abs(q + ref).max()) < 1e-12
        np.testing.assert_allclose(Rotation.from_quat([*q[1:], q[0]]).as_matrix(), m,
                                   atol=1e-12)


def test_sun_in_camera_frame_against_the_pose_axes(written):
    _, _, header, sidecar, _ = written
    s = SUN.direction
    # camera axes straight from the pose: image right, image down (= -up), boresight
    direct = [s @ POSE.right, -(s @ POSE.up), s @ POSE.boresight]
    np.testing.assert_allclose(sidecar["sun_camera"], direct, atol=1e-12)
    np.testing.assert_allclose(header["sun_world"], s, atol=1e-15)
    np.testing.assert_allclose(header["sun_camera"], direct, atol=1e-12)


def test_sun_in_camera_frame_closed_form_at_nadir():
    from landsight.renderers.frame_meta import frame_geometry

    sun = Sun(30.0, 90.0)  # due east, 30 deg up: (cos 30, 0, sin 30)
    meta = {"pose": Pose(0, 0, 100.0).to_dict(), "sun": sun.to_dict(),
            "camera": {"width_px": 8, "height_px": 6, "ifov_mrad": 1.0}}
    g = frame_geometry(meta, np.zeros(3))
    # nadir, north up: camera x = east, y = south (image down), z = down
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    np.testing.assert_allclose(g["sun_camera"], [c, 0.0, -s], atol=1e-12)
    np.testing.assert_allclose(np.asarray(g["camera_to_world"])[:3, :3],
                               np.diag([1.0, -1.0, -1.0]), atol=1e-15)
    assert g["quaternion_wxyz"] == [0.0, 1.0, 0.0, 0.0]  # half turn about east
    assert g["image_size_px"] == [8, 6] and g["crs"] == "" and "body" not in g


def test_header_attributes_are_typed_and_equal_the_sidecar(written):
    frame, path, header, sidecar, terrain = written
    assert header["K"].dtype == np.float64 and header["K"].shape == (3, 3)
    for name in ("camera_to_world", "camera_to_world_opengl"):
        assert header[name].dtype == np.float64 and header[name].shape == (4, 4)
    for name in ("sun_world", "sun_camera", "scene_frame_offset_m"):
        assert header[name].dtype == np.float64 and header[name].shape == (3,)
    assert list(header["image_size_px"]) == [N_PX, N_PX]
    assert header["crs"] == CRS and header["crs_wkt"] == terrain.metadata["crs_wkt"]
    assert header["seed"] == 11 and header["spp"] == 1
    np.testing.assert_array_equal(header["scene_frame_offset_m"], frame.scene_frame.offset)
    np.testing.assert_array_equal(header["camera_to_world"][:3, 3], POSE.position)
    assert sidecar["image"] == "camera.exr" and sidecar["version"] == 1
    with OpenEXR.File(str(path), separate_channels=True) as f:
        assert sorted(sidecar["channels"]) == sorted(f.channels())
    shared = set(sidecar) - {"image", "version", "channels"}
    assert shared <= set(header), shared - set(header)
    for key in shared:
        h, s = header[key], sidecar[key]
        if key == "quaternion_wxyz":  # a float32 vector in the header
            np.testing.assert_allclose(h, s, atol=1e-7)
        elif isinstance(h, np.ndarray):
            np.testing.assert_array_equal(h, np.asarray(s), err_msg=key)
        else:
            assert h == s, key


def test_old_files_still_read_and_truth_channels_round_trip(written, tmp_path):
    from landsight.core.exr import write_exr
    from landsight.renderers.frame import CHANNELS, frame_channels, read_frame, write_frame

    frame = written[0]
    # a file as written before the truth channels and typed attributes existed
    meta = {**frame.metadata, "scene_frame": frame.scene_frame.to_dict(),
            "dn_dtype": frame.dn.dtype.name}
    old = {k: v for k, v in frame_channels(frame).items() if k in CHANNELS}
    write_exr(tmp_path / "old.exr", old, {"camera_frame": meta})
    back = read_frame(tmp_path / "old.exr")
    assert back == frame and back.truth_safe is None and back.truth_hazard is None
    # with truth: 1 / 0 / NaN and 0..255 / NaN, bit-exact through the file
    safe = np.where(frame.valid, (np.arange(frame.valid.size).reshape(frame.shape) % 2),
                    np.nan)
    hazard = np.where(frame.valid, np.linspace(0, 255, frame.valid.size).reshape(frame.shape),
                      np.nan)
    with_truth = dataclasses.replace(frame, truth_safe=safe, truth_hazard=hazard)
    assert with_truth != frame
    path = write_frame(with_truth, tmp_path / "new.exr")
    back = read_frame(path)
    assert back == with_truth
    assert back.truth_safe.tobytes() == with_truth.truth_safe.tobytes()
    assert back.truth_hazard.dtype == np.float32


def test_frame_without_pose_metadata_gets_no_sidecar(written, tmp_path):
    from landsight.renderers.frame import write_frame

    bare = dataclasses.replace(written[0], metadata={"note": "hand-made"})
    path = write_frame(bare, tmp_path / "bare.exr")
    assert not path.with_suffix(".json").exists()
    with OpenEXR.File(str(path), header_only=True) as f:
        assert "K" not in f.header()
    write_frame(written[0], tmp_path / "nosidecar.exr", sidecar=False)
    assert not (tmp_path / "nosidecar.json").exists()
