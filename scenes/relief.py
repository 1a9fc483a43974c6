"""Fractal base relief: spectral (FFT) synthesis scaled to a requested RMS slope.

The base relief of every procedural terrain (issue 2, section 2; the paper's
testbed terrains of docs/method.md section 9) is a fractional-Brownian surface made
by filtering white noise in the Fourier domain. A surface with Hurst exponent
``H`` has a radially averaged power spectrum ``P(k) ~ k^-(2H + 2)`` (Voss 1988,
"Fractals in nature: from characterization to simulation", in *The Science of
Fractal Images*), so the noise amplitudes are multiplied by ``k^-(H + 1)``.
An optional corner wavelength flattens the spectrum at long wavelengths (a
roll-off, so that the domain size does not set the relief amplitude).

The amplitude is then fixed by the **RMS slope measured with the plain
gradient**: with ``(gx, gy) = numpy.gradient(z, cell_size_m)`` (central
differences inside, one-sided at the edges),

    rms_slope_deg = degrees(arctan(sqrt(mean(gx**2 + gy**2)))),

the usual RMS-slope definition of surface-roughness studies at a baseline of
one cell (Shepard et al. 2001, JGR 106(E12), "The roughness of natural
terrain"). The gradient is linear in ``z``, so one scale factor hits the
request exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landsight.core.errors import InputError, require_range


@dataclass(frozen=True)
class FractalRelief:
    """Parameters of the spectral fractal base relief.

    Parameters
    ----------
    rms_slope_deg : float
        RMS slope at a one-cell baseline, degrees, in [0, 60). Default 4 deg:
        this project's choice for gently rough Mars-like plains (HiRISE DEMs
        of landing sites show RMS slopes of a few degrees at metre baselines).
    hurst : float
        Hurst exponent ``H`` in (0, 1]; higher is smoother at short scale.
        Default 0.8, this project's choice (planetary surfaces are commonly
        measured at 0.7-0.9).
    corner_wavelength_m : float or None
        Wavelength (m) above which the spectrum is flat; ``None`` (default)
        keeps the power law up to the domain size.
    """

    rms_slope_deg: float = 4.0
    hurst: float = 0.8
    corner_wavelength_m: float | None = None

    def __post_init__(self) -> None:
        require_range("relief.rms_slope_deg", self.rms_slope_deg, 0.0, 60.0,
                      high_inclusive=False)
        require_range("relief.hurst", self.hurst, 0.0, 1.0, low_inclusive=False)
        if self.corner_wavelength_m is not None:
            require_range("relief.corner_wavelength_m", self.corner_wavelength_m, 0.0, None,
                          low_inclusive=False)


def rms_slope_deg(elevation_m: np.ndarray, cell_size_m: float) -> float:
    """RMS slope (degrees) of a DEM by the plain gradient, as defined in the module docstring.

    Parameters
    ----------
    elevation_m : ndarray, shape (rows, cols)
        Elevation, metres; rows, cols >= 2.
    cell_size_m : float
        Cell edge, metres.

    Returns
    -------
    float
        ``degrees(arctan(sqrt(mean(gx**2 + gy**2))))``.
    """
    gy, gx = np.gradient(np.asarray(elevation_m, dtype=np.float64), float(cell_size_m))
    return float(np.degrees(np.arctan(np.sqrt(np.mean(gx * gx + gy * gy)))))


def fractal_relief(shape: tuple[int, int], cell_size_m: float, relief: FractalRelief,
                   rng: np.random.Generator) -> np.ndarray:
    """Spectral fractal relief with exactly the requested RMS slope and zero mean.

    Parameters
    ----------
    shape : (int, int)
        ``(rows, cols)``, each >= 2.
    cell_size_m : float
        Cell edge, metres, > 0.
    relief : FractalRelief
        Spectrum and amplitude.
    rng : numpy.random.Generator
        Source of the white noise (the result is a pure function of its state).

    Returns
    -------
    ndarray, shape ``shape``, float64
        Elevation in metres, mean 0, periodic across the edges (FFT synthesis).
    """
    rows, cols = (int(shape[0]), int(shape[1]))
    if rows < 2 or cols < 2:
        raise InputError("shape", f"relief needs at least 2 x 2 cells, got {(rows, cols)}")
    cell_size_m = require_range("cell_size_m", cell_size_m, 0.0, None, low_inclusive=False)
    noise = rng.standard_normal((rows, cols))
    if relief.rms_slope_deg == 0.0:
        return np.zeros((rows, cols))
    ky = np.fft.fftfreq(rows, d=cell_size_m)[:, None]  # cycles per metre
    kx = np.fft.rfftfreq(cols, d=cell_size_m)[None, :]
    k2 = kx * kx + ky * ky
    if relief.corner_wavelength_m is not None:
        k2 = k2 + (1.0 / relief.corner_wavelength_m) ** 2
    spectrum = np.fft.rfft2(noise)
    del noise  # large grids: keep the peak memory to a few arrays
    with np.errstate(divide="ignore"):
        amplitude = np.power(k2, -(relief.hurst + 1.0) / 2.0, out=k2)
    amplitude[0, 0] = 0.0  # zero mean
    spectrum *= amplitude
    del amplitude, k2
    z = np.fft.irfft2(spectrum, s=(rows, cols))
    del spectrum
    gy, gx = np.gradient(z, cell_size_m)
    rms_gradient = float(np.sqrt(np.mean(gx * gx + gy * gy)))
    if rms_gradient == 0.0:  # only for degenerate 2 x 2 grids with a flat draw
        return np.zeros((rows, cols))
    z *= np.tan(np.radians(relief.rms_slope_deg)) / rms_gradient
    z -= z.mean()
    return z
