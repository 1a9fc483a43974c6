"""EXR reading: what a broken file gives (one input error, never a traceback)."""

from __future__ import annotations

import numpy as np
import pytest

from landsight.core.exr import read_exr


def test_malformed_header_json_is_one_input_error(tmp_path):
    import OpenEXR

    from landsight.core.errors import InputError
    from landsight.core.exr import META_ATTRIBUTE

    path = tmp_path / "bad.exr"
    header = {"compression": OpenEXR.NO_COMPRESSION, "type": OpenEXR.scanlineimage,
              META_ATTRIBUTE: "{not json"}
    OpenEXR.File(header, {"T": np.zeros((4, 4), np.float32)}).write(str(path))
    with pytest.raises(InputError, match="header is not valid JSON"):
        read_exr(path)


def test_typed_attributes_reach_the_header_and_bad_ones_are_refused(tmp_path):
    import OpenEXR

    from landsight.core.errors import InputError
    from landsight.core.exr import write_exr

    m = np.arange(16, dtype=np.float64).reshape(4, 4) + 612_345.123456789
    v = np.array([0.1, 0.2, 0.3])
    path = write_exr(tmp_path / "a.exr", {"T": np.zeros((2, 3), np.float32)}, {"k": 1},
                     attributes={"pose": m, "vec": v, "label": "x", "n": 7})
    with OpenEXR.File(str(path), header_only=True) as f:
        h = dict(f.header())
    assert h["pose"].dtype == np.float64 and np.array_equal(h["pose"], m)  # m44d: exact
    assert np.array_equal(h["vec"], v) and h["label"] == "x" and h["n"] == 7
    assert read_exr(path)[1] == {"k": 1}
    chan = {"T": np.zeros((2, 2), np.float32)}
    with pytest.raises(InputError, match="reserved"):
        write_exr(tmp_path / "b.exr", chan, attributes={"compression": "x"})
    with pytest.raises(InputError, match="int32"):  # the bindings would wrap it around
        write_exr(tmp_path / "c.exr", chan, attributes={"seed": 3_000_000_000})
    assert not (tmp_path / "b.exr").exists() and not (tmp_path / "c.exr").exists()
