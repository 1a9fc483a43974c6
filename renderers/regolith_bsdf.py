"""The regolith reflectance models as Mitsuba BSDF plugins.

The Lommel-Seeliger, lunar-Lambert and Hapke laws of :mod:`landsight.renderers.regolith`
(formulas, parameters and checks there, shared with its numpy functions) as one Python
``mi.BSDF`` class, registered for the current variant under :data:`PLUGIN_NAMES`
(:func:`ensure_registered`), and the descriptions that
:mod:`landsight.renderers.reflectance` hands to ``mi.load_dict``
(:func:`lommel_seeliger_bsdf`, :func:`lunar_lambert_bsdf`, :func:`hapke_bsdf`).

Sampling: the plugins sample a mixture of the cosine-weighted hemisphere (weight
``1 - UNIFORM_FRACTION``) and the uniform hemisphere (``UNIFORM_FRACTION``). Cosine
sampling alone gives Lommel-Seeliger-like laws sample weights ``f mu / pdf ~ 1 /
(mu0 + mu)`` that blow up when the light grazes and the sampled direction does too; the
uniform part keeps every weight below ``f_max mu 2 pi / UNIFORM_FRACTION``, bounded at
grazing angles (tested). The sun is a delta light sampled by the emitter, so camera
images with the ``direct`` integrator are noise-free on flat lit ground whatever the
sampling; it matters for the sky term and for the ``path`` integrator.

Performance: the BSDFs are Python ``mi.BSDF`` subclasses; in llvm/cuda variants they are
traced into the render kernel (no cost beyond the arithmetic), in scalar variants they
run per ray in Python, about 40x slower (docs/rendering.md).
"""

from __future__ import annotations

from landsight.renderers.albedo import albedo_texture
from landsight.renderers.backend import current_variant, mitsuba
from landsight.renderers.regolith import (
    HapkeParams,
    LunarLambertParams,
    check_surface,
    drjit_ops,
    hapke_f,
    hapke_params,
    lunar_lambert_f,
    lunar_lambert_params,
)
from landsight.scenes.surface import Surface

#: Probability of drawing a uniform-hemisphere direction in the sampling mixture.
UNIFORM_FRACTION = 0.5
#: Mitsuba plugin names, per reflectance model name.
PLUGIN_NAMES = {"lommel-seeliger": "landsight_lommel_seeliger",
                "lunar-lambert": "landsight_lunar_lambert", "hapke": "landsight_hapke"}


# --- the plugin class --------------------------------------------------------------------
_registered: set[tuple[str, str]] = set()


def _make_plugin_class(mi, dr):
    """The one Python BSDF class of the regolith models, built against the current variant."""

    class RegolithBSDF(mi.BSDF):
        """Lommel-Seeliger / lunar-Lambert / Hapke, chosen by the ``model`` property."""

        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.m_model = str(props.get("model"))
            self.m_albedo = props.get_texture("albedo")
            if self.m_model == "hapke":
                self.m_params = HapkeParams(phase=str(props.get("phase")), b=props.get("b"),
                                            c=props.get("c"), xi=props.get("xi"),
                                            theta_bar_deg=props.get("theta_bar_deg"),
                                            B0=props.get("B0"), h=props.get("h"))
            else:
                self.m_params = LunarLambertParams(props.get("L"), props.get("L1"),
                                                   props.get("L2"), props.get("L3"))
            self.m_flags = mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide
            self.m_components = [self.m_flags]
            self.m_ops = drjit_ops()

        def _value(self, si, wo, active):
            """BRDF times cos(theta_o) (what Mitsuba's eval returns), as Color3f."""
            mu0 = mi.Frame3f.cos_theta(wo)
            mu = mi.Frame3f.cos_theta(si.wi)
            cos_g = dr.clip(dr.dot(si.wi, wo), -1.0, 1.0)
            a = self.m_albedo.eval(si, active)
            alb = (a[0] + a[1] + a[2]) * (1.0 / 3.0)  # the albedo maps are gray
            if self.m_model == "hapke":
                f = hapke_f(self.m_ops, mu0, mu, cos_g, dr.clip(alb, 0.0, 1.0), self.m_params)
            else:
                f = lunar_lambert_f(self.m_ops, mu0, mu, cos_g, alb, self.m_params)
            v = dr.select(active & (mu0 > 0) & (mu > 0), f * mu0, 0.0)
            return mi.Color3f(v)

        @staticmethod
        def _pdf(wo):
            cos_t = mi.Frame3f.cos_theta(wo)
            pdf = ((1.0 - UNIFORM_FRACTION) * dr.maximum(cos_t, 0.0) / dr.pi
                   + UNIFORM_FRACTION / (2.0 * dr.pi))
            return dr.select(cos_t > 0, pdf, 0.0)

        def sample(self, ctx, si, sample1, sample2, active=True):
            uniform = sample1 < UNIFORM_FRACTION
            wo = dr.select(uniform, mi.warp.square_to_uniform_hemisphere(sample2),
                           mi.warp.square_to_cosine_hemisphere(sample2))
            bs = dr.zeros(mi.BSDFSample3f)
            bs.wo = wo
            bs.pdf = self._pdf(wo)
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.DiffuseReflection)
            bs.sampled_component = mi.UInt32(0)
            ok = active & (mi.Frame3f.cos_theta(si.wi) > 0) & (bs.pdf > 0)
            value = self._value(si, wo, ok)
            return bs, dr.select(ok, value / dr.maximum(bs.pdf, 1e-12), 0.0)

        def eval(self, ctx, si, wo, active=True):
            return self._value(si, wo, active)

        def pdf(self, ctx, si, wo, active=True):
            return dr.select(active & (mi.Frame3f.cos_theta(si.wi) > 0), self._pdf(wo), 0.0)

        def eval_pdf(self, ctx, si, wo, active=True):
            return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

        def to_string(self):
            return f"RegolithBSDF[model={self.m_model}, params={self.m_params}]"

    return RegolithBSDF


def ensure_registered() -> str:
    """Register the regolith plugins for the current Mitsuba variant (idempotent)."""
    import drjit as dr

    mi = mitsuba()
    variant = current_variant()
    cls = None
    for plugin in PLUGIN_NAMES.values():
        if (variant, plugin) not in _registered:
            cls = cls or _make_plugin_class(mi, dr)
            mi.register_bsdf(plugin, lambda props, cls=cls: cls(props))
            _registered.add((variant, plugin))
    return variant


def _common(surface: Surface, model: str) -> dict:
    ensure_registered()
    return {"type": PLUGIN_NAMES[model], "model": model, "albedo": albedo_texture(surface)}


def lommel_seeliger_bsdf(surface: Surface) -> dict:
    """Mitsuba description of a Lommel-Seeliger surface (normal albedo = ``albedo``)."""
    check_surface(surface)
    return {**_common(surface, "lommel-seeliger"), "L": 1.0, "L1": 0.0, "L2": 0.0, "L3": 0.0}


def lunar_lambert_bsdf(surface: Surface) -> dict:
    """Mitsuba description of a lunar-Lambert surface (``params``: L, L1, L2, L3)."""
    p = lunar_lambert_params(surface)
    return {**_common(surface, "lunar-lambert"), "L": p.L, "L1": float(p.L1),
            "L2": float(p.L2), "L3": float(p.L3)}


def hapke_bsdf(surface: Surface) -> dict:
    """Mitsuba description of a Hapke surface (w = ``albedo``; ``params`` as HapkeParams)."""
    p = hapke_params(surface)
    return {**_common(surface, "hapke"), "phase": p.phase, "b": float(p.b), "c": float(p.c),
            "xi": float(p.xi), "theta_bar_deg": float(p.theta_bar_deg), "B0": float(p.B0),
            "h": float(p.h)}

