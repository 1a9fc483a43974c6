"""Exposure control: a fixed integration time, or auto-exposure on a histogram percentile.

At 5 deg sun a fixed exposure sized for a high sun leaves the frame nearly black and the
camera roughness of Howard & Seraji (2004, eq. 1, docs/method.md section 4) is then pure
quantisation. Auto-exposure scales the integration time so that a target percentile of
the frame's expected signal lands at a target fraction of the usable range (the lower of
the ADC clip level and the full well), like an on-board metering loop settled on the
scene:

    t = target_fraction * (usable_dn - offset_dn) / (gain_dn * L_p),

with ``L_p`` the ``percentile`` of the band radiance over the valid (terrain) pixels, and
``t`` clipped to ``[min_exposure_s, max_exposure_s]``. A frame without any lit pixel
(``L_p = 0``) gets ``max_exposure_s``. Defaults (99th percentile at 80 % of the range,
10 us to 1 s) are this project's choice. The exposure used is recorded in the frame
metadata (``exposure_s``, :func:`landsight.renderers.camera.render_frame`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.renderers.sensor_model import SensorModel

EXPOSURE_MODES = ("fixed", "auto")


@dataclass(frozen=True)
class ExposureControl:
    """How the integration time is chosen.

    Parameters
    ----------
    mode : {"fixed", "auto"}
        ``fixed`` keeps ``SensorModel.exposure_s``; ``auto`` meters the frame.
    percentile : float
        Histogram percentile metered by ``auto``, in (0, 100].
    target_fraction : float
        Where that percentile lands, as a fraction of the usable range, in (0, 1].
    min_exposure_s, max_exposure_s : float
        Limits of the integration time, seconds, 0 < min <= max.
    """

    mode: str = "fixed"
    percentile: float = 99.0
    target_fraction: float = 0.8
    min_exposure_s: float = 1e-5
    max_exposure_s: float = 1.0

    def __post_init__(self) -> None:
        if self.mode not in EXPOSURE_MODES:
            raise InputError("exposure", f"must be fixed or auto, got {self.mode!r}")
        require_range("percentile", self.percentile, 0.0, 100.0, low_inclusive=False)
        require_range("target_fraction", self.target_fraction, 0.0, 1.0, low_inclusive=False)
        require_range("min_exposure_s", self.min_exposure_s, 0.0, None, low_inclusive=False)
        require_range("max_exposure_s", self.max_exposure_s, self.min_exposure_s, None)

    def to_dict(self) -> dict:
        return asdict(self)


def usable_range_dn(sensor: SensorModel, full_well_dn: float | None = None) -> float:
    """The highest signal (DN) before clipping: ADC clip level or full well, the lower."""
    top = float(sensor.clip_dn)
    if full_well_dn is not None:
        top = min(top, sensor.offset_dn + float(full_well_dn))
    return top


def auto_exposure_s(band: np.ndarray, sensor: SensorModel, control: ExposureControl,
                    valid: np.ndarray | None = None,
                    full_well_dn: float | None = None) -> float:
    """The auto-exposure integration time, seconds (see the module docstring).

    Parameters
    ----------
    band : ndarray, shape (H, W)
        Band radiance, W m^-2 sr^-1.
    sensor : SensorModel
        Gain, black level, clip level.
    control : ExposureControl
    valid : ndarray of bool, shape (H, W), optional
        Pixels to meter (default: all).
    full_well_dn : float, optional
        Full well in DN above the black level (:meth:`NoiseModel.full_well_dn`).
    """
    b = np.asarray(band, np.float64)
    vals = b[valid] if valid is not None else b.ravel()
    vals = vals[np.isfinite(vals)]
    lp = float(np.percentile(vals, control.percentile)) if vals.size else 0.0
    if lp <= 0:
        return float(control.max_exposure_s)
    span = usable_range_dn(sensor, full_well_dn) - sensor.offset_dn
    t = control.target_fraction * span / (sensor.gain_dn * lp)
    return float(np.clip(t, control.min_exposure_s, control.max_exposure_s))


def exposed_sensor(band: np.ndarray, sensor: SensorModel, control: ExposureControl | None,
                   valid: np.ndarray | None = None,
                   full_well_dn: float | None = None) -> SensorModel:
    """``sensor`` with the exposure that ``control`` chooses (unchanged for ``fixed``)."""
    if control is None or control.mode == "fixed":
        return sensor
    return replace(sensor, exposure_s=auto_exposure_s(band, sensor, control, valid,
                                                      full_well_dn))
