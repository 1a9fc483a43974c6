"""Regolith BSDFs: closed forms on a flat plane, energy over a parameter grid, sampling.

The reference values are computed here from the published equations with scalar
``math`` code (Hapke 1984's roughness correction written case by case, the relative
azimuth taken directly from the geometry instead of from the phase angle), not with
the module's shared implementation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from landsight.core.errors import InputError
from landsight.scenes.grid import GeoGrid
from landsight.scenes.sun import Sun
from landsight.scenes.surface import Surface
from landsight.scenes.terrain import Terrain

# (incidence, emission, relative azimuth) in degrees; azimuth 0 puts the viewer on the
# sun's side (small phase angles), 180 opposite.
GEOMETRIES = [(30.0, 0.0, 0.0), (60.0, 40.0, 0.0), (60.0, 40.0, 90.0), (45.0, 60.0, 180.0),
              (75.0, 20.0, 30.0), (20.0, 70.0, 120.0), (80.0, 80.0, 10.0)]


# --- independent references ----------------------------------------------------------------
def phase_angle(i, e, daz):
    i, e, daz = map(math.radians, (i, e, daz))
    c = math.cos(i) * math.cos(e) + math.sin(i) * math.sin(e) * math.cos(daz)
    return math.acos(max(-1.0, min(1.0, c)))


def ref_lunar_lambert(i, e, daz, a, L0=1.0, L1=0.0, L2=0.0, L3=0.0):
    """McEwen (1991): r/mu0 = (A/pi) [2L/(mu0 + mu) + 1 - L]."""
    g = math.degrees(phase_angle(i, e, daz))
    L = min(1.0, max(0.0, L0 + L1 * g + L2 * g**2 + L3 * g**3))
    mu0, mu = math.cos(math.radians(i)), math.cos(math.radians(e))
    return a / math.pi * (2 * L / (mu0 + mu) + 1 - L)


def ref_hapke(i_deg, e_deg, daz_deg, w, b, c, tbar_deg, B0, h):
    """Hapke (1984) rough-surface bidirectional reflectance divided by mu0 (the BRDF)."""
    i, e, psi = map(math.radians, (i_deg, e_deg, daz_deg))
    g = phase_angle(i_deg, e_deg, daz_deg)
    p = ((1 + c) / 2 * (1 - b * b) / (1 - 2 * b * math.cos(g) + b * b) ** 1.5
         + (1 - c) / 2 * (1 - b * b) / (1 + 2 * b * math.cos(g) + b * b) ** 1.5)
    bg = B0 / (1 + math.tan(g / 2) / h)

    def H(x):
        gam = math.sqrt(1 - w)
        r0 = (1 - gam) / (1 + gam)
        return 1 / (1 - w * x * (r0 + (1 - 2 * r0 * x) / 2 * math.log((1 + x) / x)))

    mu0, mu = math.cos(i), math.cos(e)
    if tbar_deg == 0:
        return w / (4 * math.pi) / (mu0 + mu) * (p * (1 + bg) + H(mu0) * H(mu) - 1)
    t = math.tan(math.radians(tbar_deg))
    chi = (1 + math.pi * t * t) ** -0.5

    def E1(x):
        return math.exp(-2 / math.pi / t / math.tan(x)) if x > 0 else 0.0

    def E2(x):
        return math.exp(-1 / math.pi / t**2 / math.tan(x) ** 2) if x > 0 else 0.0

    def eta(x):
        return chi * (math.cos(x) + math.sin(x) * t * E2(x) / (2 - E1(x)))

    fpsi = math.exp(-2 * math.tan(psi / 2)) if psi < math.pi else 0.0
    s2 = math.sin(psi / 2) ** 2
    if i <= e:
        den = 2 - E1(e) - psi / math.pi * E1(i)
        mu0e = chi * (math.cos(i) + math.sin(i) * t * (math.cos(psi) * E2(e) + s2 * E2(i)) / den)
        mue = chi * (math.cos(e) + math.sin(e) * t * (E2(e) - s2 * E2(i)) / den)
        S = mue / eta(e) * mu0 / eta(i) * chi / (1 - fpsi + fpsi * chi * mu0 / eta(i))
    else:
        den = 2 - E1(i) - psi / math.pi * E1(e)
        mu0e = chi * (math.cos(i) + math.sin(i) * t * (E2(i) - s2 * E2(e)) / den)
        mue = chi * (math.cos(e) + math.sin(e) * t * (math.cos(psi) * E2(i) + s2 * E2(e)) / den)
        S = mue / eta(e) * mu0 / eta(i) * chi / (1 - fpsi + fpsi * chi * mu / eta(e))
    r = w / (4 * math.pi) * mu0e / (mu0e + mue) * (p * (1 + bg) + H(mu0e) * H(mue) - 1) * S
    return r / mu0


# --- rendering a flat plane ------------------------------------------------------------------
@pytest.fixture(scope="module")
def flat():
    return Terrain(np.zeros((8, 8), np.float32), GeoGrid.centered(8, 8, 10.0), name="flat")


def radiance_along(tscene, e_deg, view_az_deg):
    """Radiance seen by a one-ray radiancemeter at emission e, azimuth az (spp 1)."""
    from landsight.renderers.backend import mitsuba

    mi = mitsuba()
    e, az = math.radians(e_deg), math.radians(view_az_deg)
    v = np.array([math.sin(az) * math.sin(e), math.cos(az) * math.sin(e), math.cos(e)])
    sensor = mi.load_dict({
        "type": "radiancemeter", "origin": mi.ScalarPoint3f(*(20.0 * v)),
        "direction": mi.ScalarVector3f(*(-v)),
        "film": {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"},
                 "pixel_format": "rgb"}})
    img = mi.render(tscene.scene, sensor=sensor, integrator=mi.load_dict({"type": "direct"}),
                    spp=1)
    return float(np.array(img).ravel()[0])


CASES = {
    "lommel-seeliger": (Surface("lommel-seeliger", 0.2), lambda i, e, d: ref_lunar_lambert(
        i, e, d, 0.2, 1.0)),
    "lunar-lambert-moon": (Surface("lunar-lambert", 0.12, params={
        "L": 1.0, "L1": -0.019, "L2": 2.42e-4, "L3": -1.46e-6}),
        lambda i, e, d: ref_lunar_lambert(i, e, d, 0.12, 1.0, -0.019, 2.42e-4, -1.46e-6)),
    "lunar-lambert-const": (Surface("lunar-lambert", 0.3, params={"L": 0.4}),
                            lambda i, e, d: ref_lunar_lambert(i, e, d, 0.3, 0.4)),
    "hapke-mars": (Surface("hapke", 0.6, params={"b": 0.25, "c": 0.4, "theta_bar_deg": 15.0,
                                                 "B0": 1.0, "h": 0.1}),
                   lambda i, e, d: ref_hapke(i, e, d, 0.6, 0.25, 0.4, 15.0, 1.0, 0.1)),
    "hapke-hg1-rough": (Surface("hapke", 0.3, params={"phase": "hg1", "xi": -0.3,
                                                      "theta_bar_deg": 30.0, "B0": 0.5,
                                                      "h": 0.05}),
                        lambda i, e, d: ref_hapke(i, e, d, 0.3, -0.3, -1.0, 30.0, 0.5, 0.05)),
    "hapke-smooth": (Surface("hapke", 0.9, params={"b": 0.4, "c": 0.8, "theta_bar_deg": 0.0,
                                                   "B0": 0.0, "h": 0.1}),
                     lambda i, e, d: ref_hapke(i, e, d, 0.9, 0.4, 0.8, 0.0, 0.0, 0.1)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_flat_plane_matches_closed_form(variant, flat, case):
    from landsight.renderers.scene import build_scene

    surface, ref = CASES[case]
    irradiance = 100.0
    tscene = build_scene(flat, Sun(90.0 - GEOMETRIES[0][0], 90.0, irradiance), surface)
    for i, e, daz in GEOMETRIES:
        tscene.set_sun(Sun(90.0 - i, 90.0, irradiance))
        got = radiance_along(tscene, e, 90.0 + daz)
        want = ref(i, e, daz) * irradiance * math.cos(math.radians(i))
        assert got == pytest.approx(want, rel=1e-3), (case, i, e, daz)


def test_lambert_limits(variant, flat):
    """lunar-Lambert with L = 0 is Lambert; the registry's Lambert is albedo / pi."""
    from landsight.renderers.scene import build_scene

    for surface in (Surface("lunar-lambert", 0.3, params={"L": 0.0}), Surface("lambert", 0.3)):
        tscene = build_scene(flat, Sun(50.0, 90.0, 10.0), surface)
        got = radiance_along(tscene, 35.0, 200.0)
        assert got == pytest.approx(0.3 / math.pi * 10.0 * math.sin(math.radians(50.0)),
                                    rel=1e-4)


# --- the BSDF evaluated directly: energy and sampling -------------------------------------
def bsdf_of(surface):
    from landsight.renderers.backend import mitsuba
    from landsight.renderers.reflectance import bsdf_dict

    return mitsuba().load_dict(bsdf_dict(surface))


def local_vectors(mi, v):
    v = np.ascontiguousarray(np.asarray(v, np.float32).T)
    return mi.Vector3f(mi.Float(v[0]), mi.Float(v[1]), mi.Float(v[2]))


def interaction(mi, wi):
    import drjit as dr

    si = dr.zeros(mi.SurfaceInteraction3f, wi.shape[0])
    si.wi = local_vectors(mi, wi)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
    return si


def hemisphere_grid(n=64):
    """Midpoint quadrature over the hemisphere in (cos theta, phi): nodes and weights."""
    mu = (np.arange(n) + 0.5) / n
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    m, p = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(1 - m**2)
    dirs = np.stack([s * np.cos(p), s * np.sin(p), m], -1).reshape(-1, 3)
    return dirs, np.full(dirs.shape[0], (1.0 / n) * (np.pi / n))


def hemispherical_albedo(bsdf, incidence_deg):
    """Directional-hemispherical albedo: integral of f cos(e) over the view hemisphere."""
    from landsight.renderers.backend import mitsuba

    mi = mitsuba()
    views, wts = hemisphere_grid()
    t = math.radians(incidence_deg)
    sun = np.broadcast_to([math.sin(t), 0.0, math.cos(t)], views.shape)
    val = bsdf.eval(mi.BSDFContext(), interaction(mi, views), local_vectors(mi, sun))
    f_cos_i = np.array(val)[0]  # eval returns f * cos(i)
    return float(np.sum(f_cos_i / math.cos(t) * views[:, 2] * wts))


def test_quadrature_reproduces_lommel_seeliger_albedo(variant):
    """Closed form: albedo(mu0) = 4 A [1 - mu0 ln((1 + mu0) / mu0)] for f = (2A/pi)/(mu0+mu)."""
    bsdf = bsdf_of(Surface("lommel-seeliger", 0.2))
    for i in (0.0, 45.0, 80.0):
        mu0 = math.cos(math.radians(i))
        want = 4 * 0.2 * (1 - mu0 * math.log((1 + mu0) / mu0))
        assert hemispherical_albedo(bsdf, i) == pytest.approx(want, rel=2e-3)


def test_energy_never_above_one_on_parameter_grid(variant):
    surfaces = [Surface("lommel-seeliger", 0.25)]
    surfaces += [Surface("lunar-lambert", 1 / (1 + 3 * L), params={"L": L})
                 for L in (0.0, 0.3, 0.7, 1.0)]
    surfaces += [Surface("lunar-lambert", 0.25, params={"L": 1.0, "L1": -0.019,
                                                       "L2": 2.42e-4, "L3": -1.46e-6})]
    # Hapke: the physical ranges reported for planetary regoliths (w <= 0.95, b <= 0.6)
    for w in (0.1, 0.5, 0.95):
        for b, c in ((0.0, 0.0), (0.3, 0.5), (0.6, 1.0), (0.6, -0.5)):
            for tb in (0.0, 20.0, 45.0):
                for b0, h in ((0.0, 0.1), (1.0, 0.02), (1.0, 0.2)):
                    surfaces.append(Surface("hapke", w, params={
                        "b": b, "c": c, "theta_bar_deg": tb, "B0": b0, "h": h}))
    worst = 0.0
    for s in surfaces:
        bsdf = bsdf_of(s)
        for i in (0.0, 30.0, 60.0, 80.0, 89.0):
            a = hemispherical_albedo(bsdf, i)
            assert 0.0 <= a <= 1.0 + 1e-4, (s.reflectance, s.albedo, s.params, i, a)
            worst = max(worst, a)
    assert worst > 0.7  # the grid reaches bright cases, the check is not vacuous


def test_sampling_is_consistent_and_bounded_at_grazing_angles(variant):
    import drjit as dr

    from landsight.renderers.backend import mitsuba
    from landsight.renderers.regolith_bsdf import UNIFORM_FRACTION

    mi = mitsuba()
    a = 0.25
    bsdf = bsdf_of(Surface("lommel-seeliger", a))
    n = 200_000
    rng = np.random.default_rng(1)
    t = math.radians(89.0)  # grazing view
    wi = np.broadcast_to([math.sin(t), 0.0, math.cos(t)], (n, 3))
    si = interaction(mi, wi)
    u = rng.random((n, 3)).astype(np.float32)
    bs, weight = bsdf.sample(mi.BSDFContext(), si, mi.Float(u[:, 0]),
                             mi.Point2f(mi.Float(u[:, 1]), mi.Float(u[:, 2])))
    dr.eval(bs, weight)
    wgt = np.array(weight)[0]
    # the estimator of the albedo equals the quadrature (BSDF reciprocity: f(i,e) = f(e,i))
    mc = wgt.mean()
    assert mc == pytest.approx(hemispherical_albedo(bsdf, 89.0), rel=0.02)
    # closed-form bound of the mixture: f cos / pdf <= (2A/pi) / (alpha / 2 pi) = 4A/alpha,
    # while cosine sampling alone reaches 2A / (mu0 + mu) (29x larger here)
    assert wgt.max() <= 4 * a / UNIFORM_FRACTION * (1 + 1e-5)
    wo = np.stack([np.array(bs.wo)[k] for k in range(3)], -1)
    cos_o = wo[:, 2]
    cosine_only = 2 * a / (math.cos(t) + cos_o)
    assert cosine_only.max() > 10 * wgt.max()
    # pdf integrates to one over the hemisphere
    dirs, wts = hemisphere_grid()
    pdf = np.array(bsdf.pdf(mi.BSDFContext(), interaction(mi, np.broadcast_to(
        [0.0, 0.0, 1.0], dirs.shape)), local_vectors(mi, dirs)))
    assert float(np.sum(pdf * wts)) == pytest.approx(1.0, rel=1e-3)


# --- registry, parameters, presets ---------------------------------------------------------
def test_registry_and_input_checks(variant):
    from landsight.renderers.reflectance import available_reflectances, bsdf_dict

    assert set(available_reflectances()) >= {"lambert", "lommel-seeliger", "lunar-lambert",
                                             "hapke"}
    assert bsdf_dict(Surface("hapke", 0.5))["type"] == "landsight_hapke"
    with pytest.raises(InputError) as exc:
        bsdf_dict(Surface("hapke", 0.5, params={"theta_bar_deg": 75.0}))
    assert exc.value.field == "theta_bar_deg"
    with pytest.raises(InputError) as exc:
        bsdf_dict(Surface("hapke", 0.5, params={"roughness": 1.0}))
    assert exc.value.field == "reflectance_params"
    with pytest.raises(InputError) as exc:  # lunar-Lambert brighter than energy allows
        bsdf_dict(Surface("lunar-lambert", 0.5, params={"L": 1.0}))
    assert exc.value.field == "albedo"


def test_presets_are_physical(variant):
    from landsight.renderers.regolith import preset_surface

    for body in ("moon", "mars"):
        for model in ("lambert", "lommel-seeliger", "lunar-lambert", "hapke"):
            s = preset_surface(body, model)
            if model != "lambert":
                assert hemispherical_albedo(bsdf_of(s), 85.0) <= 1.0
    with pytest.raises(InputError):
        preset_surface("venus", "hapke")


def test_terrain_frame_with_every_model_and_an_albedo_map(variant):
    from landsight.renderers.camera import RenderSettings, render_radiance
    from landsight.renderers.intrinsics import CameraModel
    from landsight.renderers.scene import build_scene
    from landsight.scenes.pose import Pose
    from landsight.scenes.procedural import generate

    terrain = generate("default", seed=2, size_cells=48, cell_size_m=0.5)
    amap = np.linspace(0.05, 0.2, terrain.grid.rows * terrain.grid.cols,
                       dtype=np.float32).reshape(terrain.grid.rows, terrain.grid.cols)
    cam = CameraModel.from_fov(40.0, 24, 24)
    means = {}
    for model in ("lommel-seeliger", "lunar-lambert", "hapke"):
        tscene = build_scene(terrain, Sun(25.0, 135.0), Surface(model, 0.2, amap))
        img = render_radiance(tscene, cam, Pose(0, 0, 40.0), RenderSettings(spp=2))
        assert np.isfinite(img).all() and (img >= 0).all()
        means[model] = float(img.mean())
    assert min(means.values()) > 0
