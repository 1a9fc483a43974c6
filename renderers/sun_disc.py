"""The sun as a disc: its directions and emitters, for penumbrae in the rendered image.

Howard & Seraji (2004) name shadows misread as rocks as the camera's weakness; the
edge of a real shadow is a penumbra, because the sun is a disc of angular diameter
``d = 0.533 deg / distance_au`` (:attr:`landsight.scenes.sun.Sun.angular_diameter_deg`; 0.35 deg at
Mars). Behind a vertical step of height ``h`` with the sun at elevation ``el`` the
penumbra is ``h (1 / tan(el - d/2) - 1 / tan(el + d/2))`` wide.

Emitter choice. Mitsuba has no disc-at-infinity emitter. The options were (a) an
environment map holding a small bright disc, (b) a Python ``mi.Emitter`` sampling the
disc, (c) several ``directional`` emitters over the disc. (a) needs an equirectangular
map of tens of thousands of pixels per side to resolve a 0.35 deg disc (or it blurs the
disc and the penumbra), and its importance sampling then spends memory and time on a
map that is black but for a few texels. (b) adds the 40x Python cost in scalar variants
and re-implements the emitter interface. (c) is Mitsuba's own, exact radiometry: the
disc is cut into :data:`DISC_SAMPLES` cells of equal solid angle (a sunflower pattern
in ``cos`` of the angular radius, so the disc is uniformly covered and its rim reached
to within ``1 / (2 N)`` of the area), each cell's centre is a directional emitter of
irradiance ``E / N`` and sampling weight ``1 / N``. Mitsuba's direct integrator draws
one emitter per sample, so a sample costs what it costs with one directional sun (the
benchmark measures it), a fully lit or fully shadowed pixel is exactly as noise-free as
before, and the penumbra is resolved in steps of ``1 / N`` (1.6 % at N = 64, below the
noise of a 16-spp frame). Limb darkening is neglected (a uniform disc, project choice).

Ground truth. The ``shadow_fraction`` channel, the share of the disc each hit point sees,
is traced by :func:`landsight.renderers.truth_trace.visible_fraction`: it probes the disc
with the :data:`PROBE_COUNT` directions of :func:`probe_directions` and traces the
:func:`disc_directions` only where the probes disagree.
"""

from __future__ import annotations

import numpy as np

from landsight.core.errors import InputError
from landsight.renderers.backend import mitsuba
from landsight.renderers.beam_pattern import GOLDEN_ANGLE
from landsight.scenes.sun import Sun

#: Directional emitters that represent the disc in the render, project default.
DISC_SAMPLES = 64
#: Probe rings as (radius / disc radius, count, phase): 8 inside, and the 8 vertices of
#: the octagon circumscribed about the disc (radius 1 / cos(pi / 8)); plus the centre.
PROBE_RINGS = ((0.55, 8, np.pi / 8), (1.0 / np.cos(np.pi / 8), 8, 0.0))
PROBE_COUNT = 1 + sum(n for _, n, _ in PROBE_RINGS)


def _basis(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to ``s`` and each other (``u`` horizontal)."""
    up = np.array([0.0, 0.0, 1.0])
    u = np.cross(up, s) if abs(s[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    return u, np.cross(s, u)


def _cone(s: np.ndarray, cos_rho: np.ndarray, phi: np.ndarray) -> np.ndarray:
    u, v = _basis(s)
    sin_rho = np.sqrt(np.maximum(0.0, 1.0 - cos_rho**2))
    d = (cos_rho[:, None] * s[None, :]
         + sin_rho[:, None] * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def disc_directions(sun: Sun, n: int = DISC_SAMPLES) -> np.ndarray:
    """Unit vectors toward the centres of ``n`` equal-solid-angle cells of the disc.

    Returns
    -------
    ndarray, shape (n, 3), float64 (world ENU)
    """
    if int(n) != n or n < 1:
        raise InputError("disc_samples", f"must be an integer >= 1, got {n!r}")
    radius = np.radians(0.5 * sun.angular_diameter_deg)
    k = np.arange(int(n)) + 0.5
    cos_rho = 1.0 - (1.0 - np.cos(radius)) * k / n
    return _cone(sun.direction, cos_rho, k * GOLDEN_ANGLE)


def probe_directions(sun: Sun) -> np.ndarray:
    """The :data:`PROBE_COUNT` probe directions (centre first), shape (P, 3)."""
    radius = np.radians(0.5 * sun.angular_diameter_deg)
    rho, phi = [0.0], [0.0]
    for frac, count, offset in PROBE_RINGS:
        rho += [frac * radius] * count
        phi += list(offset + 2.0 * np.pi * np.arange(count) / count)
    return _cone(sun.direction, np.cos(np.array(rho)), np.array(phi))


def emitter_dicts(sun: Sun, n: int = DISC_SAMPLES) -> dict[str, dict]:
    """The disc's directional emitters for ``mi.load_dict``, keyed ``sun_000`` ..."""
    mi = mitsuba()
    out = {}
    for k, d in enumerate(disc_directions(sun, n)):
        out[f"sun_{k:03d}"] = {
            "type": "directional", "direction": mi.ScalarVector3f(*map(float, -d)),
            "irradiance": {"type": "rgb", "value": float(sun.irradiance_w_m2) / n},
            "sampling_weight": 1.0 / n}
    return out
