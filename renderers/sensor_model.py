"""The camera's sensor: from linear radiance to digital numbers (DN).

The chain is split into small steps so that the radiometric-fidelity stages slot in
between them without touching callers (:func:`landsight.renderers.camera.sensor_dn`): the PSF
and jitter blur of :mod:`landsight.renderers.optics` act on the band radiance, auto-exposure
(:mod:`landsight.renderers.exposure`) sets ``exposure_s``, and
:mod:`landsight.renderers.detector_noise` replaces step 3 by shot/read/dark noise, fixed
pattern and the full well before the ADC:

1. :func:`band_radiance` - RGB radiance (W m^-2 sr^-1) to the sensor's single band
   (a weighted sum; default equal weights, a project choice for a panchromatic camera).
2. :func:`expected_signal_dn` - exposure and gain: ``S = gain * exposure * L + offset``.
3. :func:`digitize` - saturation and the ADC: round to the nearest count, clip to
   ``[0, saturation]`` with ``saturation <= 2**adc_bits - 1``.

The defaults (10 ms, 6000 DN per W m^-2 sr^-1 s, 12 bits) are this project's
choice, not values from Howard & Seraji (2004): they put a sunlit Lambertian plane
of albedo 0.25 under the Mars mean solar irradiance, sun at zenith (46.6 W m^-2 sr^-1),
near 2800 DN, about 70 % of the 12-bit range.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from landsight.core.errors import InputError, require_range


@dataclass(frozen=True)
class SensorModel:
    """Exposure, gain and ADC of the camera sensor.

    Parameters
    ----------
    exposure_s : float
        Integration time, seconds, > 0.
    gain_dn : float
        DN per unit of radiance-time, DN / (W m^-2 sr^-1 s), > 0.
    adc_bits : int
        ADC bit depth, 1..32 (default 12).
    saturation_dn : int, optional
        Clip level in DN (full well or ADC limit), default ``2**adc_bits - 1``.
    offset_dn : float
        Black level added before digitising, DN, >= 0.
    band_weights : tuple of 3 floats
        Weights of R, G, B in the sensor band, each >= 0, summing to > 0.
    """

    exposure_s: float = 0.01
    gain_dn: float = 6000.0
    adc_bits: int = 12
    saturation_dn: int | None = None
    offset_dn: float = 0.0
    band_weights: tuple[float, float, float] = (1 / 3, 1 / 3, 1 / 3)

    def __post_init__(self) -> None:
        require_range("exposure_s", self.exposure_s, 0.0, None, low_inclusive=False)
        require_range("gain_dn", self.gain_dn, 0.0, None, low_inclusive=False)
        require_range("adc_bits", self.adc_bits, 1, 32)
        if int(self.adc_bits) != self.adc_bits:
            raise InputError("adc_bits", f"must be an integer in [1, 32], got {self.adc_bits!r}")
        object.__setattr__(self, "adc_bits", int(self.adc_bits))
        full = self.full_scale_dn
        if self.saturation_dn is not None:
            require_range("saturation_dn", self.saturation_dn, 1, full)
            object.__setattr__(self, "saturation_dn", int(self.saturation_dn))
        require_range("offset_dn", self.offset_dn, 0.0, full)
        w = tuple(float(x) for x in self.band_weights)
        if len(w) != 3 or min(w) < 0 or sum(w) <= 0:
            raise InputError("band_weights", f"must be 3 values >= 0 with a positive sum, "
                                             f"got {self.band_weights!r}")
        object.__setattr__(self, "band_weights", w)

    @property
    def full_scale_dn(self) -> int:
        """Largest ADC output, ``2**adc_bits - 1``."""
        return (1 << self.adc_bits) - 1

    @property
    def clip_dn(self) -> int:
        """Effective saturation level, DN."""
        return self.full_scale_dn if self.saturation_dn is None else self.saturation_dn

    @property
    def dn_dtype(self) -> np.dtype:
        """``uint16`` up to 16 bits, else ``uint32``."""
        return np.dtype(np.uint16) if self.adc_bits <= 16 else np.dtype(np.uint32)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["band_weights"] = list(self.band_weights)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> SensorModel:
        d = dict(d)
        d["band_weights"] = tuple(d.get("band_weights", (1 / 3, 1 / 3, 1 / 3)))
        return cls(**d)


def band_radiance(radiance: np.ndarray, weights: tuple[float, float, float]) -> np.ndarray:
    """Single-band radiance from RGB.

    Parameters
    ----------
    radiance : ndarray, shape (H, W, 3), W m^-2 sr^-1
    weights : 3 floats

    Returns
    -------
    ndarray, shape (H, W), float64
    """
    rgb = np.asarray(radiance, dtype=np.float64)
    return rgb @ np.asarray(weights, dtype=np.float64)


def expected_signal_dn(band: np.ndarray, sensor: SensorModel) -> np.ndarray:
    """Noise-free analogue signal in DN (before saturation and quantisation), float64."""
    return sensor.gain_dn * sensor.exposure_s * np.asarray(band, np.float64) + sensor.offset_dn


def digitize(signal_dn: np.ndarray, sensor: SensorModel) -> np.ndarray:
    """Saturate and quantise: nearest count (round half to even), clipped to ``[0, clip_dn]``."""
    s = np.nan_to_num(np.asarray(signal_dn, np.float64), nan=0.0, posinf=sensor.clip_dn)
    return np.clip(np.rint(s), 0, sensor.clip_dn).astype(sensor.dn_dtype)


def radiance_to_dn(radiance: np.ndarray, sensor: SensorModel | None = None) -> np.ndarray:
    """The sensor image in DN from linear RGB radiance.

    Parameters
    ----------
    radiance : ndarray, shape (H, W, 3), float, W m^-2 sr^-1
    sensor : SensorModel, optional

    Returns
    -------
    ndarray, shape (H, W), ``sensor.dn_dtype``
    """
    sensor = sensor or SensorModel()
    return digitize(expected_signal_dn(band_radiance(radiance, sensor.band_weights), sensor),
                    sensor)
