"""EXR files: named float32/uint32 channels plus JSON metadata in the header.

Every landsight product (camera frames, range scans, hazard and fused maps) is an
EXR file written here. Channel names are the contract documented by each product;
metadata (pose, sun, grid, seed, versions, ...) is one JSON document stored in the
header attribute ``landsight`` so that any EXR reader can see it, and the grid of a
map product additionally as ``grid`` so that alignment never depends on array shape.
A product may add typed attributes (double matrices and vectors, ints, strings) that
EXR tools read without parsing JSON (a camera frame's intrinsics and pose).
Writes are atomic: a temporary file in the same folder is renamed into place.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import OpenEXR

from landsight.core.atomic import atomic_path
from landsight.core.errors import InputError

META_ATTRIBUTE = "landsight"

#: EXR compressions by name (all lossless for float32 and uint32 channels). On a camera
#: frame's float noise "none" writes fastest and largest, "zstd" smallest; the ZIP and PIZ
#: kinds cost about as much as rendering the frame (times: ``benchmarks/README.md``).
COMPRESSIONS = {"none": "NO_COMPRESSION", "rle": "RLE_COMPRESSION", "zips": "ZIPS_COMPRESSION",
                "zip": "ZIP_COMPRESSION", "piz": "PIZ_COMPRESSION",
                "zstd": "ZSTD_COMPRESSION"}
#: Header attribute names :func:`write_exr` sets itself or OpenEXR requires.
RESERVED_ATTRIBUTES = frozenset({
    META_ATTRIBUTE, "channels", "compression", "dataWindow", "displayWindow", "lineOrder",
    "pixelAspectRatio", "screenWindowCenter", "screenWindowWidth", "type", "tiles", "name",
    "version", "chunkCount"})
#: The compression of :func:`write_exr` unless told otherwise (single products: small
#: files matter more than a fraction of a second); studies choose theirs
#: (``output.exr_compression``).
DEFAULT_COMPRESSION = "zip"


def write_exr(path: str | os.PathLike, channels: dict[str, np.ndarray],
              metadata: dict | None = None, compression: str = DEFAULT_COMPRESSION,
              attributes: dict | None = None) -> Path:
    """Write 2-D channels and a JSON metadata document to ``path`` atomically.

    Parameters
    ----------
    path : path-like
        Destination ``.exr`` file; its folder must exist.
    channels : dict of str to ndarray, each shape (H, W)
        float32 (float64 and bool are converted to float32) or uint32 arrays.
    metadata : dict, optional
        JSON-serialisable document stored in the ``landsight`` header attribute.
    compression : str
        One of :data:`COMPRESSIONS` (default :data:`DEFAULT_COMPRESSION`); readers need
        not know it.
    attributes : dict, optional
        Extra typed header attributes, name -> value, as the OpenEXR bindings store them:
        float64 arrays of shape (4, 4), (3, 3), (3,) become ``m44d``, ``m33d``, ``v3d``,
        int32 shape (2,) ``v2i``, ``str`` ``string``, ``int`` ``int``, a list of floats
        ``floatvector`` (float32). Names must not be :data:`RESERVED_ATTRIBUTES`.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    if compression not in COMPRESSIONS:
        raise InputError("compression", f"must be one of {', '.join(COMPRESSIONS)}, "
                                        f"got {compression!r}")
    if not channels:
        raise InputError("channels", "at least one channel is required")
    shape = None
    out = {}
    for name, arr in channels.items():
        a = np.asarray(arr)
        if a.ndim != 2:
            raise InputError(f"channel {name!r}", f"must be 2-D, got shape {a.shape}")
        if shape is None:
            shape = a.shape
        elif a.shape != shape:
            raise InputError(f"channel {name!r}", f"shape {a.shape} differs from {shape}")
        # no copy of a channel that is already contiguous and of its file type
        if a.dtype == np.uint32:
            out[name] = np.ascontiguousarray(a)
        elif a.dtype.kind in "iu":
            if a.size and (a.min() < 0 or a.max() > np.iinfo(np.uint32).max):
                raise InputError(f"channel {name!r}", "integer channel values must fit uint32")
            out[name] = np.ascontiguousarray(a, dtype=np.uint32)
        else:
            out[name] = np.ascontiguousarray(a, dtype=np.float32)
    header = {"compression": getattr(OpenEXR, COMPRESSIONS[compression]),
              "type": OpenEXR.scanlineimage,
              META_ATTRIBUTE: json.dumps(metadata or {}, sort_keys=True, default=_json_default)}
    for name, value in (attributes or {}).items():
        if name in RESERVED_ATTRIBUTES:
            raise InputError(f"attribute {name!r}", "is reserved by OpenEXR or landsight")
        if isinstance(value, int | np.integer) and not -2**31 <= value < 2**31:
            # the bindings wrap it around silently
            raise InputError(f"attribute {name!r}", f"an EXR int is int32, got {value}")
        header[name] = value
    _use_all_cores()
    with atomic_path(path, suffix=".tmp.exr") as tmp:
        OpenEXR.File(header, out).write(tmp)
    return path


def _use_all_cores() -> None:
    """Let OpenEXR compress line blocks on every core (its default is one thread): ZIP
    compression of a camera frame otherwise costs about as much as rendering it."""
    if OpenEXR.global_thread_count() == 0:
        OpenEXR.set_global_thread_count(len(os.sched_getaffinity(0)) if hasattr(
            os, "sched_getaffinity") else (os.cpu_count() or 1))


def read_exr(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict]:
    """Read an EXR file written by :func:`write_exr`.

    Returns
    -------
    channels : dict of str to ndarray (H, W)
    metadata : dict
        The JSON document of the ``landsight`` header attribute (empty if absent).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "file does not exist")
    try:
        with OpenEXR.File(str(path), separate_channels=True) as f:
            raw = f.header().get(META_ATTRIBUTE, "{}")
            channels = {name: np.array(ch.pixels) for name, ch in f.channels().items()}
    except InputError:
        raise
    except Exception as exc:  # OpenEXR raises bare RuntimeError/OSError
        raise InputError(str(path), f"not a readable EXR file ({exc})") from None
    if isinstance(raw, bytes):
        raw = raw.decode(errors="replace")
    try:
        meta = json.loads(raw)
    except json.JSONDecodeError as exc:
        raise InputError(str(path), f"its {META_ATTRIBUTE!r} header is not valid JSON "
                                    f"({exc.msg} at character {exc.pos})") from None
    if not isinstance(meta, dict):
        raise InputError(str(path), f"its {META_ATTRIBUTE!r} header is not a JSON object")
    return channels, meta


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
