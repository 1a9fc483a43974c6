"""Regolith reflectance: the Lommel-Seeliger, lunar-Lambert (McEwen) and Hapke laws.

The camera of Howard & Seraji (2004, section II-C) reads terrain roughness from image
intensity, so how the ground scatters light at low sun sets what the camera T-hazard
map sees. Lambert (Mitsuba ``diffuse``) is the skeleton's default; this module adds the
three planetary photometric models - their formulas, parameters, body presets and
checks - registered by name in :mod:`landsight.renderers.reflectance`
(``Surface.reflectance`` = ``"lommel-seeliger"``, ``"lunar-lambert"``, ``"hapke"``).

Notation: ``mu0 = cos i`` (i: incidence, angle normal - direction to the sun),
``mu = cos e`` (e: emission, angle normal - direction to the viewer), ``g`` the phase
angle (sun - surface - viewer). Every function gives the **BRDF** ``f`` in sr^-1, so a
surface under a sun of irradiance ``E`` (on a plane facing the sun) has radiance
``L = f E mu0``; Hapke's bidirectional reflectance is ``r = f mu0``.

* Lommel-Seeliger: ``f = (2 A / pi) / (mu0 + mu)``. ``A`` (``Surface.albedo``) is the
  normal albedo (at ``i = e = 0`` the surface is as bright as a Lambertian of albedo
  ``A``); the single-scattering law ``f = (w / 4 pi) / (mu0 + mu)`` is the same with
  ``w = 8 A``. Its directional-hemispherical albedo tends to ``4 A`` at grazing
  incidence, so physical parameters are ``A <= 1/4``.
* Lunar-Lambert (McEwen 1991, Icarus 92, 298-311, eq. 2 with the limb-darkening
  parameter ``L``): ``f = (A / pi) [2 L / (mu0 + mu) + (1 - L)]``, ``L = 1`` is
  Lommel-Seeliger, ``L = 0`` Lambert. ``L`` may vary with phase as
  ``L(g) = L + L1 g + L2 g^2 + L3 g^3`` (g in degrees, clipped to [0, 1]), the cubic
  of McEwen (1996, LPSC 27, 841, "A precise lunar photometric function").
  Physical parameters: ``A (1 + 3 max L) <= 1`` (the grazing-incidence albedo limit).
* Hapke (Hapke 1981, 1984; "Theory of Reflectance and Emittance Spectroscopy", 2nd ed.,
  Cambridge 2012, eqs. 12.55 and chapter 12.4): with single-scattering albedo ``w``
  (``Surface.albedo``), ``r = (w / 4 pi) mu0e / (mu0e + mue) [p(g) (1 + B(g)) +
  H(mu0e) H(mue) - 1] S(i, e, psi)``. ``p`` is a one-term (``phase="hg1"``,
  ``p = (1 - xi^2) / (1 + 2 xi cos g + xi^2)^1.5``, ``xi < 0`` backscattering) or
  two-term (``phase="hg2"``, ``p = (1 + c)/2 HG_back(b) + (1 - c)/2 HG_fwd(b)``,
  ``c > 0`` backscattering) Henyey-Greenstein function; ``B(g) = B0 / (1 + tan(g/2) / h)``
  the shadow-hiding opposition surge; ``H`` Hapke's (2002) approximation
  ``H(x) = 1 / (1 - w x (r0 + (1 - 2 r0 x) / 2 ln((1 + x) / x)))``, ``r0 = (1 - gamma) /
  (1 + gamma)``, ``gamma = sqrt(1 - w)``; ``mu0e``, ``mue`` and ``S`` the macroscopic
  roughness correction of Hapke (1984) with mean slope angle ``theta_bar``; ``psi`` is
  the azimuth between the planes of incidence and emission. Porosity (``K``) and the
  coherent-backscatter surge are left out (K = 1), a project choice.

The Mitsuba plugins of these models (their sampling and cost) are
:mod:`landsight.renderers.regolith_bsdf`.

The same formulas are exposed for numpy arrays (:func:`lommel_seeliger_brdf`,
:func:`lunar_lambert_brdf`, :func:`hapke_brdf`) for analysis without Mitsuba; they share
one implementation (:func:`lunar_lambert_f`, :func:`hapke_f` over :func:`numpy_ops` or
:func:`drjit_ops`) with the plugins.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from landsight.core.errors import InputError, require_range
from landsight.scenes.surface import Surface


# --- parameters ---------------------------------------------------------------------------
@dataclass(frozen=True)
class LunarLambertParams:
    """Limb-darkening of the lunar-Lambert law, ``L(g) = L + L1 g + L2 g^2 + L3 g^3``.

    Parameters
    ----------
    L : float
        Constant term, in [0, 1] (1: Lommel-Seeliger, 0: Lambert).
    L1, L2, L3 : float
        Phase-angle coefficients per degree, per degree^2, per degree^3 (default 0:
        a constant ``L``).
    """

    L: float = 1.0
    L1: float = 0.0
    L2: float = 0.0
    L3: float = 0.0

    def __post_init__(self) -> None:
        require_range("L", self.L, 0.0, 1.0)
        for k in ("L1", "L2", "L3"):
            v = float(getattr(self, k))
            if not np.isfinite(v):
                raise InputError(k, f"must be finite, got {v!r}")

    def limb_darkening(self, g_deg):
        """``L(g)`` clipped to [0, 1], for g in degrees (numpy)."""
        g = np.asarray(g_deg, np.float64)
        return np.clip(self.L + g * (self.L1 + g * (self.L2 + g * self.L3)), 0.0, 1.0)

    @property
    def max_limb_darkening(self) -> float:
        """Largest ``L(g)`` over g in [0, 180] deg."""
        return float(self.limb_darkening(np.linspace(0.0, 180.0, 1801)).max())


@dataclass(frozen=True)
class HapkeParams:
    """Hapke parameters besides the single-scattering albedo ``w`` (``Surface.albedo``).

    Parameters
    ----------
    phase : {"hg2", "hg1"}
        Two-term (``b``, ``c``) or one-term (``xi``) Henyey-Greenstein phase function.
    b : float
        Two-term HG lobe shape, in [0, 1).
    c : float
        Two-term HG back/forward partition, in [-1, 1] (> 0: backscattering).
    xi : float
        One-term HG asymmetry, in (-1, 1) (< 0: backscattering).
    theta_bar_deg : float
        Macroscopic roughness (mean slope angle), degrees in [0, 60].
    B0 : float
        Shadow-hiding opposition surge amplitude, in [0, 1] (physical range).
    h : float
        Opposition surge angular width, > 0 (<= 1).
    """

    phase: str = "hg2"
    b: float = 0.25
    c: float = 0.4
    xi: float = -0.2
    theta_bar_deg: float = 15.0
    B0: float = 1.0
    h: float = 0.1

    def __post_init__(self) -> None:
        if self.phase not in ("hg1", "hg2"):
            raise InputError("phase", f"must be hg1 or hg2, got {self.phase!r}")
        require_range("b", self.b, 0.0, 1.0, high_inclusive=False)
        require_range("c", self.c, -1.0, 1.0)
        require_range("xi", self.xi, -1.0, 1.0, low_inclusive=False, high_inclusive=False)
        require_range("theta_bar_deg", self.theta_bar_deg, 0.0, 60.0)
        require_range("B0", self.B0, 0.0, 1.0)
        require_range("h", self.h, 0.0, 1.0, low_inclusive=False)

    @property
    def phase_b_c(self) -> tuple[float, float]:
        """``(b, c)`` of the two-term form; one-term HG is ``c = -1, b = xi``."""
        return (float(self.xi), -1.0) if self.phase == "hg1" else (float(self.b), float(self.c))


#: Moon, lunar-Lambert: normal albedo 0.12 (a typical maria-highland mean, project
#: choice) with McEwen's (1996, LPSC 27, 841) phase-dependent limb darkening
#: ``L(g) = 1 - 0.019 g + 2.42e-4 g^2 - 1.46e-6 g^3``.
MOON_LUNAR_LAMBERT = {"albedo": 0.12, "params": {"L": 1.0, "L1": -0.019, "L2": 2.42e-4,
                                                 "L3": -1.46e-6}}
#: Mars, lunar-Lambert: normal albedo 0.25 and a constant ``L = 0.5``. Project default:
#: McEwen (1991, Icarus 92) derives ``L(g)`` from Hapke parameters and finds brighter,
#: multiply scattering surfaces such as Mars' dust more Lambertian than the Moon.
MARS_LUNAR_LAMBERT = {"albedo": 0.25, "params": {"L": 0.5}}
#: Moon, Hapke: parameters representative of the LROC WAC global solution of Sato et al.
#: (2014, JGR Planets 119, 1775-1805; 643 nm): w = 0.25, two-term HG b = 0.25, c = 0.5,
#: theta_bar = 23.657 deg (held fixed by Sato et al.), B0 = 1.0, h = 0.07. Values vary by
#: terrain unit; these are project defaults within the published ranges.
MOON_HAPKE = {"albedo": 0.25, "params": {"phase": "hg2", "b": 0.25, "c": 0.5,
                                         "theta_bar_deg": 23.657, "B0": 1.0, "h": 0.07}}
#: Mars, Hapke: parameters representative of the Spirit/Opportunity Pancam soils of
#: Johnson et al. (2006, JGR 111, E02S14 and E12S16) and the CRISM emission-phase-function
#: retrievals of Fernando et al. (2013, JGR Planets 118, 534-559): w = 0.6, b = 0.25,
#: c = 0.4, theta_bar = 15 deg, B0 = 1.0, h = 0.1 (project defaults within the ranges).
MARS_HAPKE = {"albedo": 0.6, "params": {"phase": "hg2", "b": 0.25, "c": 0.4,
                                        "theta_bar_deg": 15.0, "B0": 1.0, "h": 0.1}}
#: Lommel-Seeliger normal albedos (project defaults, as for lunar-Lambert).
MOON_LOMMEL_SEELIGER = {"albedo": 0.12, "params": {}}
MARS_LOMMEL_SEELIGER = {"albedo": 0.25, "params": {}}

PRESETS = {("moon", "lommel-seeliger"): MOON_LOMMEL_SEELIGER,
           ("mars", "lommel-seeliger"): MARS_LOMMEL_SEELIGER,
           ("moon", "lunar-lambert"): MOON_LUNAR_LAMBERT,
           ("mars", "lunar-lambert"): MARS_LUNAR_LAMBERT,
           ("moon", "hapke"): MOON_HAPKE, ("mars", "hapke"): MARS_HAPKE,
           ("moon", "lambert"): {"albedo": 0.12, "params": {}},
           ("mars", "lambert"): {"albedo": 0.25, "params": {}}}


def preset_surface(body: str, reflectance: str, albedo_map: np.ndarray | None = None) -> Surface:
    """The documented default :class:`Surface` of a model for ``body`` ("moon" or "mars")."""
    key = (body, reflectance)
    if key not in PRESETS:
        bodies = sorted({b for b, _ in PRESETS})
        raise InputError("body", f"must be one of {', '.join(bodies)} with a reflectance in "
                                 f"{sorted({m for _, m in PRESETS})}, got {key!r}")
    p = PRESETS[key]
    return Surface(reflectance, p["albedo"], albedo_map, dict(p["params"]))


def make_surface(reflectance: str = "lambert", albedo: float | None = None,
                 params: dict | None = None, preset: str | None = None,
                 albedo_map: np.ndarray | None = None) -> Surface:
    """A checked :class:`Surface` from a model name, an optional body preset and overrides.

    Parameters
    ----------
    reflectance : str
        Model name (:data:`landsight.scenes.surface.REFLECTANCE_MODELS`).
    albedo : float, optional
        Overrides the preset's albedo (default: the preset's, else 0.25).
    params : dict, optional
        Override single model parameters of the preset.
    preset : {"moon", "mars"}, optional
        Start from the documented parameter set (:data:`PRESETS`).
    """
    base_albedo, base = 0.25, {}
    if preset is not None:
        if (preset, reflectance) not in PRESETS:
            raise InputError("regolith_preset", f"must be moon or mars, got {preset!r}")
        base_albedo = PRESETS[(preset, reflectance)]["albedo"]
        base = dict(PRESETS[(preset, reflectance)]["params"])
    base.update(params or {})
    surface = Surface(reflectance, base_albedo if albedo is None else albedo, albedo_map, base)
    check_surface(surface)
    return surface


def _known(params: dict, allowed: tuple[str, ...], model: str) -> dict:
    extra = sorted(set(params) - set(allowed))
    if extra:
        raise InputError("reflectance_params", f"unknown {model} parameter(s) {extra}; "
                                               f"allowed: {', '.join(allowed)}")
    return dict(params)


def lunar_lambert_params(surface: Surface) -> LunarLambertParams:
    """Parameters of a lunar-Lambert :class:`Surface`, checked (energy bound included)."""
    p = LunarLambertParams(**_known(surface.params, ("L", "L1", "L2", "L3"), "lunar-lambert"))
    _check_albedo_bound(surface, 1.0 / (1.0 + 3.0 * p.max_limb_darkening), "lunar-lambert")
    return p


def hapke_params(surface: Surface) -> HapkeParams:
    """Parameters of a Hapke :class:`Surface`, checked."""
    names = ("phase", "b", "c", "xi", "theta_bar_deg", "B0", "h")
    return HapkeParams(**_known(surface.params, names, "hapke"))


def check_surface(surface: Surface) -> None:
    """Check a surface's parameters (names, ranges, energy bound) without Mitsuba.

    Raises
    ------
    InputError
        Naming the parameter (``albedo``, ``reflectance_params`` or the parameter's name).
    """
    if surface.reflectance == "lommel-seeliger":
        _known(surface.params, (), "lommel-seeliger")
        _check_albedo_bound(surface, 0.25, "lommel-seeliger")
    elif surface.reflectance == "lunar-lambert":
        lunar_lambert_params(surface)
    elif surface.reflectance == "hapke":
        hapke_params(surface)
    else:  # Lambert has no parameter beyond its albedo
        _known(surface.params, (), surface.reflectance)


def _check_albedo_bound(surface: Surface, bound: float, model: str) -> None:
    top = surface.albedo if surface.albedo_map is None else float(np.max(surface.albedo_map))
    if top > bound + 1e-9:
        raise InputError("albedo", f"{model} with these parameters reflects more than it "
                                   f"receives at grazing sun unless albedo <= {bound:.4g}, "
                                   f"got {top:.4g}")


# --- the formulas, written once for numpy and drjit ---------------------------------------
def numpy_ops() -> SimpleNamespace:
    """The array operations of the formulas, for numpy arrays."""
    return SimpleNamespace(
        select=np.where, sqrt=lambda x: np.sqrt(np.maximum(x, 0.0)), exp=np.exp, log=np.log,
        tan=np.tan, cos=np.cos, sin=np.sin, acos=lambda x: np.arccos(np.clip(x, -1.0, 1.0)),
        maximum=np.maximum, minimum=np.minimum, pi=np.pi)


def drjit_ops() -> SimpleNamespace:
    """The array operations of the formulas, for Dr.Jit arrays (inside a kernel)."""
    import drjit as dr

    return SimpleNamespace(
        select=dr.select, sqrt=dr.safe_sqrt, exp=dr.exp, log=dr.log, tan=dr.tan, cos=dr.cos,
        sin=dr.sin, acos=dr.safe_acos, maximum=dr.maximum, minimum=dr.minimum, pi=np.pi)


def lunar_lambert_f(ops, mu0, mu, cos_g, albedo, p: LunarLambertParams):
    """Lunar-Lambert BRDF (sr^-1), 0 where the sun or the viewer is below the surface."""
    g_deg = ops.acos(cos_g) * (180.0 / np.pi)
    limb = ops.minimum(ops.maximum(p.L + g_deg * (p.L1 + g_deg * (p.L2 + g_deg * p.L3)), 0.0),
                       1.0)
    f = (albedo / np.pi) * (2.0 * limb / ops.maximum(mu0 + mu, 1e-12) + (1.0 - limb))
    return ops.select((mu0 > 0) & (mu > 0), f, 0.0)


def _h_function(ops, x, w):
    """Hapke's (2002) approximation of Chandrasekhar's H function."""
    gamma = ops.sqrt(1.0 - w)
    r0 = (1.0 - gamma) / (1.0 + gamma)
    x = ops.maximum(x, 1e-6)
    return 1.0 / (1.0 - w * x * (r0 + (1.0 - 2.0 * r0 * x) * 0.5 * ops.log((1.0 + x) / x)))


def hapke_f(ops, mu0, mu, cos_g, w, p: HapkeParams):
    """Hapke BRDF (sr^-1) with roughness; 0 where the sun or the viewer is below."""
    b, c = p.phase_b_c
    tb = float(np.tan(np.radians(p.theta_bar_deg)))
    lit = (mu0 > 0) & (mu > 0)
    mu0 = ops.minimum(ops.maximum(mu0, 1e-6), 1.0)
    mu = ops.minimum(ops.maximum(mu, 1e-6), 1.0)
    # phase function and opposition surge (half-angle identities instead of acos/tan:
    # the kernel's cost is its transcendental functions)
    d_back = 1.0 - 2.0 * b * cos_g + b * b
    d_fwd = 1.0 + 2.0 * b * cos_g + b * b
    phase = (0.5 * (1.0 + c) * (1.0 - b * b) / (d_back * ops.sqrt(d_back))
             + 0.5 * (1.0 - c) * (1.0 - b * b) / (d_fwd * ops.sqrt(d_fwd)))
    tan_half_g = ops.sqrt((1.0 - cos_g) / ops.maximum(1.0 + cos_g, 1e-7))
    surge = p.B0 / (1.0 + tan_half_g / p.h)
    # macroscopic roughness (Hapke 1984): effective cosines and the shadowing function
    sin_i = ops.sqrt(1.0 - mu0 * mu0)
    sin_e = ops.sqrt(1.0 - mu * mu)
    if tb > 0:
        chi = float(1.0 / np.sqrt(1.0 + np.pi * tb * tb))
        denom = sin_i * sin_e
        cos_psi = ops.select(denom > 1e-6, (cos_g - mu0 * mu) / ops.maximum(denom, 1e-6), 1.0)
        cos_psi = ops.minimum(ops.maximum(cos_psi, -1.0), 1.0)
        psi = ops.acos(cos_psi)
        f_psi = ops.exp(-2.0 * ops.sqrt((1.0 - cos_psi) / ops.maximum(1.0 + cos_psi, 1e-7)))
        sin2_half = 0.5 * (1.0 - cos_psi)
        tan_i = ops.maximum(sin_i / mu0, 1e-6)
        tan_e = ops.maximum(sin_e / mu, 1e-6)
        e1_i = ops.exp(-2.0 / (np.pi * tb * tan_i))
        e1_e = ops.exp(-2.0 / (np.pi * tb * tan_e))
        e2_i = ops.exp(-1.0 / (np.pi * tb * tb * tan_i * tan_i))
        e2_e = ops.exp(-1.0 / (np.pi * tb * tb * tan_e * tan_e))
        eta_i = chi * (mu0 + sin_i * tb * e2_i / (2.0 - e1_i))
        eta_e = chi * (mu + sin_e * tb * e2_e / (2.0 - e1_e))
        i_le_e = mu0 >= mu
        d1 = 2.0 - e1_e - (psi / np.pi) * e1_i  # case i <= e
        d2 = 2.0 - e1_i - (psi / np.pi) * e1_e  # case e < i
        mu0e = chi * (mu0 + sin_i * tb * ops.select(
            i_le_e, (cos_psi * e2_e + sin2_half * e2_i) / d1, (e2_i - sin2_half * e2_e) / d2))
        mue = chi * (mu + sin_e * tb * ops.select(
            i_le_e, (e2_e - sin2_half * e2_i) / d1, (cos_psi * e2_i + sin2_half * e2_e) / d2))
        tail = ops.select(i_le_e, mu0 / eta_i, mu / eta_e)
        s = (mue / eta_e) * (mu0 / eta_i) * chi / (1.0 - f_psi + f_psi * chi * tail)
    else:
        mu0e, mue, s = mu0, mu, 1.0
    hh = _h_function(ops, mu0e, w) * _h_function(ops, mue, w)
    r = (w / (4.0 * np.pi)) * mu0e / (mu0e + mue) * (phase * (1.0 + surge) + hh - 1.0) * s
    return ops.select(lit, r / mu0, 0.0)


def _angles(i_deg, e_deg, g_deg):
    i, e, g = (np.radians(np.asarray(x, np.float64)) for x in (i_deg, e_deg, g_deg))
    return np.cos(i), np.cos(e), np.cos(g)


def lommel_seeliger_brdf(i_deg, e_deg, g_deg, albedo: float = 0.25) -> np.ndarray:
    """Lommel-Seeliger BRDF, sr^-1 (numpy, broadcasting; see the module docstring)."""
    mu0, mu, cos_g = _angles(i_deg, e_deg, g_deg)
    return lunar_lambert_f(numpy_ops(), mu0, mu, cos_g, albedo, LunarLambertParams(L=1.0))


def lunar_lambert_brdf(i_deg, e_deg, g_deg, albedo: float = 0.25,
                       params: LunarLambertParams | None = None) -> np.ndarray:
    """Lunar-Lambert BRDF, sr^-1 (numpy, broadcasting)."""
    mu0, mu, cos_g = _angles(i_deg, e_deg, g_deg)
    return lunar_lambert_f(numpy_ops(), mu0, mu, cos_g, albedo, params or LunarLambertParams())


def hapke_brdf(i_deg, e_deg, g_deg, w: float = 0.6,
               params: HapkeParams | None = None) -> np.ndarray:
    """Hapke BRDF, sr^-1 (numpy, broadcasting); ``g`` must be reachable from ``i, e``."""
    mu0, mu, cos_g = _angles(i_deg, e_deg, g_deg)
    with np.errstate(over="ignore", divide="ignore"):
        return hapke_f(numpy_ops(), mu0, mu, cos_g, w, params or HapkeParams())
