"""ML-ready geometry of a camera frame: intrinsics ``K``, camera-to-world pose, quaternion, sun.

A camera frame (:mod:`landsight.renderers.frame`) records its pose, camera, sun and scene
frame in the JSON header. :func:`frame_geometry` turns them into the matrices that image
models and multi-view tools (OpenCV, COLMAP, NeRF-style loaders) read, and
:func:`header_attributes` into typed EXR header attributes (``m33d``, ``m44d``, ``v3d``,
``string``) that any OpenEXR reader sees without parsing JSON; :func:`write_sidecar` writes
the same document as ``<stem>.json`` beside the EXR. Pinhole model of
:mod:`landsight.renderers.intrinsics`; sensor axes of :mod:`landsight.scenes.pose`.

Conventions (stated once, here):

* **Camera frame** (``K``, ``camera_to_world``, ``quaternion_wxyz``, ``sun_camera``):
  OpenCV / COLMAP, x right (increasing column), y down (increasing row), z forward (the
  boresight). In the sensor axes of :mod:`landsight.scenes.pose`: x = right, y = -up,
  z = boresight. ``camera_to_world_opengl`` is the same pose in the OpenGL / Blender
  camera frame (x right, y up, z backward): ``camera_to_world @ diag(1, -1, -1, 1)``.
* **Pixels**: the centre of pixel ``(row, col)`` is at ``u = col + 0.5``,
  ``v = row + 0.5`` (the image's top-left corner at ``(0, 0)``);
  ``K = [[f, 0, W/2], [0, f, H/2], [0, 0, 1]]`` with ``f = (W/2) / tan(fov_x/2)`` pixels
  (square pixels). For OpenCV's integer pixel centres subtract 0.5 from ``cx``, ``cy``.
* **World frame**: east-north-up metres of the terrain (:mod:`landsight.scenes.grid`): x, y
  in the DEM's CRS (``crs``, empty for a procedural terrain), z its elevation. The frame's
  ``P.*`` channels are in the *scene frame*: ``P = world - scene_frame_offset_m``.
* ``camera_to_world = [[R, t], [0, 1]]``: ``world = R cam + t``, ``t`` the camera centre.
  A world point ``X`` projects to ``u = fx x/z + cx``, ``v = fy y/z + cy`` with
  ``(x, y, z) = R^T (X - t)``.
* ``quaternion_wxyz``: the rotation ``R``, scalar first, ``w >= 0``
  (scipy's ``Rotation.as_quat()`` is ``x, y, z, w``).
* ``sun_world``: unit vector from the ground toward the sun (:mod:`landsight.scenes.sun`);
  ``sun_camera = R^T sun_world``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from landsight.core.atomic import atomic_write_bytes
from landsight.renderers.intrinsics import CameraModel
from landsight.scenes.pose import Pose
from landsight.scenes.sun import Sun

#: Layout version of the sidecar document.
SIDECAR_VERSION = 1
#: The camera-frame convention, as written into the header and the sidecar.
CAMERA_CONVENTION = ("opencv: x right (+column), y down (+row), z forward (boresight); "
                     "camera_to_world_opengl: x right, y up, z backward")
#: Where pixel centres lie in the coordinates of ``K``.
PIXEL_CENTERS = "pixel (row, col) centre at u = col + 0.5, v = row + 0.5"
#: The world frame of ``camera_to_world`` and the sun vector.
WORLD_FRAME = ("ENU metres: x east, y north (in the crs), z up (elevation); "
               "P.* = world - scene_frame_offset_m")
# OpenCV camera axes from the OpenGL / Blender ones (and back): y and z flip
_GL_FROM_CV = np.diag([1.0, -1.0, -1.0, 1.0])


def intrinsics_matrix(camera: CameraModel) -> np.ndarray:
    """The pinhole matrix ``K`` of ``camera`` (module docstring), pixels.

    Returns
    -------
    ndarray, shape (3, 3), float64
    """
    f = 0.5 * camera.width_px / camera.tan_half_fov_x
    return np.array([[f, 0.0, 0.5 * camera.width_px], [0.0, f, 0.5 * camera.height_px],
                     [0.0, 0.0, 1.0]])


def camera_rotation(pose: Pose) -> np.ndarray:
    """World-from-camera rotation ``R`` in the OpenCV camera frame: columns are the world
    directions of image right, image down and the boresight.

    Returns
    -------
    ndarray, shape (3, 3), float64, a proper rotation (det +1)
    """
    rot = pose.rotation()  # columns: right, up, boresight
    return np.stack([rot[:, 0], -rot[:, 1], rot[:, 2]], axis=1)


def camera_to_world(pose: Pose) -> np.ndarray:
    """The 4 x 4 camera-to-world matrix (OpenCV camera frame, world ENU metres).

    Returns
    -------
    ndarray, shape (4, 4), float64
    """
    m = np.eye(4)
    m[:3, :3] = camera_rotation(pose)
    m[:3, 3] = pose.position
    return m


def opengl_camera_to_world(c2w: np.ndarray) -> np.ndarray:
    """``c2w`` (OpenCV camera frame) for an OpenGL / Blender camera (x right, y up,
    z backward), shape (4, 4)."""
    return np.asarray(c2w, dtype=np.float64) @ _GL_FROM_CV


def rotation_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a 3 x 3 rotation matrix, ``w >= 0``.

    Shepperd's method (Shepperd 1978, J. Guidance Control 1(3)): the largest of
    ``w, x, y, z`` is taken from the diagonal, the others from off-diagonal sums, so no
    branch divides by a small number. ``w == 0`` (half turns) keeps the first non-zero
    vector component positive.

    Returns
    -------
    ndarray, shape (4,), float64
    """
    m = np.asarray(rotation, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q) / np.linalg.norm(q)
    lead = next((v for v in q if v != 0.0), 1.0)  # w first, then x, y, z
    return -q if lead < 0 else q


def frame_geometry(metadata: dict, scene_offset_m: np.ndarray) -> dict | None:
    """The ML geometry of a frame from its metadata (JSON-ready, the sidecar document).

    Parameters
    ----------
    metadata : dict
        A :class:`landsight.renderers.frame.CameraFrame`'s metadata: ``pose``, ``camera``
        and ``sun`` are needed; ``crs``, ``crs_wkt``, ``body``, ``seed`` and ``spp`` are
        taken when present.
    scene_offset_m : array_like, shape (3,)
        The scene frame's offset in the world, metres.

    Returns
    -------
    dict or None
        Keys ``K``, ``image_size_px`` ``[W, H]``, ``camera_to_world``,
        ``camera_to_world_opengl``, ``quaternion_wxyz``, ``sun_world``, ``sun_camera``,
        ``scene_frame_offset_m``, ``crs``, ``crs_wkt``, ``camera_convention``,
        ``pixel_centers``, ``world_frame``, and ``body``, ``seed``, ``spp`` when the
        metadata has them (matrices as nested lists, float64). None when the metadata
        lacks the pose, camera or sun (a frame not rendered by
        :func:`landsight.renderers.camera.render_frame`).
    """
    if not all(isinstance(metadata.get(k), dict) for k in ("pose", "camera", "sun")):
        return None
    cam = metadata["camera"]
    camera = CameraModel(int(cam["width_px"]), int(cam["height_px"]), float(cam["ifov_mrad"]))
    pose = Pose.from_dict(metadata["pose"])
    sun = Sun(float(metadata["sun"]["elevation_deg"]), float(metadata["sun"]["azimuth_deg"]))
    c2w = camera_to_world(pose)
    s = sun.direction
    doc = {
        "K": intrinsics_matrix(camera).tolist(),
        "image_size_px": [camera.width_px, camera.height_px],
        "camera_to_world": c2w.tolist(),
        "camera_to_world_opengl": opengl_camera_to_world(c2w).tolist(),
        "quaternion_wxyz": rotation_quaternion(c2w[:3, :3]).tolist(),
        "sun_world": s.tolist(),
        "sun_camera": (c2w[:3, :3].T @ s).tolist(),
        "scene_frame_offset_m": np.asarray(scene_offset_m, dtype=np.float64).tolist(),
        "crs": str(metadata.get("crs") or ""),
        "crs_wkt": str(metadata.get("crs_wkt") or ""),
        "camera_convention": CAMERA_CONVENTION,
        "pixel_centers": PIXEL_CENTERS,
        "world_frame": WORLD_FRAME,
    }
    for key in ("body", "seed", "spp"):
        if metadata.get(key) is not None:
            doc[key] = metadata[key]
    return doc


def header_attributes(geometry: dict) -> dict:
    """Typed EXR header attributes of a :func:`frame_geometry` document, same names.

    Matrices and vectors become double attributes (``m33d`` ``K``, ``m44d``
    ``camera_to_world*``, ``v3d`` ``sun_*`` and ``scene_frame_offset_m``), ``image_size_px``
    a ``v2i``, ``quaternion_wxyz`` a ``floatvector`` (float32: EXR has no double
    4-vector), ``spp`` an ``int``, ``seed`` an ``int`` (a decimal ``string`` from 2**31
    on: EXR ints are int32), ``body`` a ``string`` (JSON text unless it is a string), the
    rest strings.
    """
    out: dict = {}
    for key, value in geometry.items():
        if key in ("K", "camera_to_world", "camera_to_world_opengl", "sun_world",
                   "sun_camera", "scene_frame_offset_m"):
            out[key] = np.asarray(value, dtype=np.float64)
        elif key == "image_size_px":
            out[key] = np.asarray(value, dtype=np.int32)
        elif key == "quaternion_wxyz":
            out[key] = [float(v) for v in value]
        elif key in ("seed", "spp"):
            out[key] = int(value) if -2**31 <= int(value) < 2**31 else str(int(value))
        elif isinstance(value, str):
            out[key] = value
        else:
            out[key] = json.dumps(value, sort_keys=True)
    return out


def sidecar_path(exr_path: str | os.PathLike) -> Path:
    """The sidecar JSON of a frame file: ``camera.exr`` -> ``camera.json``."""
    return Path(exr_path).with_suffix(".json")


def write_sidecar(exr_path: str | os.PathLike, geometry: dict,
                  channels: list[str] | None = None) -> Path:
    """Write :func:`sidecar_path` of ``exr_path`` (atomically): ``geometry`` plus
    ``version``, ``image`` (the EXR's file name) and ``channels`` (its channel names)."""
    doc = {"version": SIDECAR_VERSION, "image": Path(exr_path).name, **geometry}
    if channels is not None:
        doc["channels"] = list(channels)
    text = json.dumps(doc, indent=1, sort_keys=True) + "\n"
    return atomic_write_bytes(sidecar_path(exr_path), text.encode())
