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
