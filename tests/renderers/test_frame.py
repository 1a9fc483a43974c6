"""Camera frame EXR: channel contract, bit-exact round trip, header, PNG preview."""

from __future__ import annotations

import numpy as np
import OpenEXR
import pytest

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.pose import Pose
from landsight.scenes.sun import Sun
from landsight.scenes.terrain import Terrain

EXPECTED_CHANNELS = {"R", "G", "B", "DN", "range", "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z",
                     "incidence_deg", "shadow", "label", "valid"}


@pytest.fixture(scope="module")
def frame(variant):
    from landsight.renderers.camera import RenderSettings, render_frame
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene

    n = 48
    z = np.zeros((n, n), np.float32)
    z[20:28, 20:28] = 3.0  # a box boulder: cast shadow, walls, labels
    labels = np.zeros((n, n), np.int32)
    labels[20:28, 20:28] = 1_000_000
    nodata = np.zeros((n, n), bool)
    nodata[2:5, 40:44] = True  # a hole: missed pixels inside the image
    terrain = Terrain(z, GeoGrid.centered(n, n, 0.5), nodata_mask=nodata, labels=labels,
                      name="boulder")
    tscene = build_scene(terrain, Sun(20.0, 250.0))
    return render_frame(tscene, CameraModel.from_fov(70.0, 40, 32), Pose(0, 0, 20.0),
                        settings=RenderSettings(spp=2, seed=3))


def test_round_trip_is_bit_exact(frame, tmp_path):
    from landsight.renderers.frame import read_frame, write_frame

    assert frame.shadow.any() and (~frame.valid).any() and (frame.label == 1_000_000).any()
    path = write_frame(frame, tmp_path / "camera.exr")
    back = read_frame(path)
    assert back == frame
    for name in ("radiance", "dn", "range_m", "position_m", "normal", "incidence_deg",
                 "shadow", "label", "valid"):
        a, b = getattr(frame, name), getattr(back, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name


def test_channels_and_header_as_seen_by_openexr(frame, tmp_path):
    from landsight.renderers.frame import write_frame

    path = write_frame(frame, tmp_path / "f.exr")
    with OpenEXR.File(str(path), separate_channels=True) as f:
        ch = {k: np.array(v.pixels) for k, v in f.channels().items()}
        header = dict(f.header())  # the live header is emptied on close
    assert set(ch) == EXPECTED_CHANNELS
    assert ch["label"].dtype == np.uint32 and ch["DN"].dtype == np.uint32
    assert ch["R"].dtype == np.float32 and ch["R"].shape == (32, 40)
    missed = ~frame.valid
    assert (ch["label"][missed] == 2**32 - 1).all()
    np.testing.assert_array_equal(ch["G"], frame.radiance[..., 1])
    import json

    meta = json.loads(header["landsight"])["camera_frame"]
    for key in ("pose", "sun", "camera", "sensor", "seed", "spp", "variant", "versions",
                "terrain", "scene_frame"):
        assert key in meta, key
    assert meta["seed"] == 3 and meta["spp"] == 2 and meta["terrain"] == "boulder"
    assert set(meta["versions"]) == {"landsight", "mitsuba", "drjit", "numpy"}
    assert meta["pose"]["z_m"] == 20.0 and meta["sun"]["elevation_deg"] == 20.0


def test_frame_equality_sees_a_one_bit_change(frame):
    import dataclasses

    rad = frame.radiance.copy()
    rad.view(np.uint32)[0, 0, 0] ^= 1
    assert dataclasses.replace(frame, radiance=rad) != frame


def test_preview_png(frame, tmp_path):
    import cv2

    from landsight.renderers.frame import write_preview_png

    path = write_preview_png(frame, tmp_path / "camera.png")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert img.shape == (32, 40) and img.dtype == np.uint8
    # a monotone stretch of DN: bright lit ground, dark shadows (edge pixels are part lit)
    by_dn = img.ravel()[np.argsort(frame.dn.ravel(), kind="stable")].astype(int)
    assert np.all(np.diff(by_dn) >= 0)
    assert img.max() >= 250 and np.median(img[frame.shadow]) < 0.05 * 255


def test_reading_bad_files_raises_input_error(tmp_path):
    from landsight.core.exr import write_exr
    from landsight.renderers.frame import read_frame

    with pytest.raises(InputError):
        read_frame(tmp_path / "missing.exr")
    (tmp_path / "junk.exr").write_bytes(b"not an exr")
    with pytest.raises(InputError):
        read_frame(tmp_path / "junk.exr")
    write_exr(tmp_path / "other.exr", {"Z": np.zeros((2, 2), np.float32)})
    with pytest.raises(InputError):
        read_frame(tmp_path / "other.exr")
