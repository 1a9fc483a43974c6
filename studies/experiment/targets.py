"""Landing targets of a sample and the outcome of landing from each.

A study's endpoint is "did the lander end on truly safe ground?". With one fixed target
that measures the target: on a terrain that is 92 % safe, a lander without sensors
scores 92 %. ``[site] targets`` draws targets instead (:func:`draw_targets`):

``"fixed"`` (default)
    the one target ``(target_x_m, target_y_m)``;
``"random"``
    ``target_count`` targets uniform over the disc of ``target_radius_m`` about it
    (unsafe ground included, as often as it occurs);
``"hazardous"``
    ``target_count`` targets drawn among the truly unsafe truth cells of that disc: every
    one needs the sensors to divert.

Draws come from the named stream ``site.targets`` of the sample's seed and
``target_seed`` (:mod:`landsight.core.rng`): samples that differ only in the suite, the
rules or the site policy (the paired keys) land from the same targets.

Each target gets a site on the one fused map of the step (:func:`site_outcome`);
:func:`summarise` gives the sample's endpoints: ``safe_landing_rate`` (share of targets
whose site is truly safe), ``meets_threshold_rate``, ``mean_divert_m`` (from the
original targets) and ``sensorless_safe_rate`` (share of targets that are themselves
truly safe: what a lander without sensors scores, the baseline an endpoint must beat).
"""

from __future__ import annotations

import math

import numpy as np

from landsight.core.errors import InputError
from landsight.core.rng import derived_seed, rng_stream
from landsight.hazard.truth import TruthMaps


def draw_targets(site, truth: TruthMaps, seed: int) -> list[tuple[float, float]]:
    """The sample's targets (module docstring), world metres.

    Parameters
    ----------
    site : SiteConfig
        The sample's ``[site]`` section, positions already in world metres.
    truth : TruthMaps
        The world's lander-contact truth (``"hazardous"`` draws on its unsafe cells).
    seed : int
        The sample's seed.

    Raises
    ------
    InputError
        ``"hazardous"`` and no truly unsafe cell within ``target_radius_m``.
    """
    cx, cy = float(site.target_x_m), float(site.target_y_m)
    if site.targets == "fixed":
        return [(cx, cy)]
    rng = rng_stream(derived_seed(seed, "site.targets", int(site.target_seed)), "site.targets")
    r = float(site.target_radius_m)
    n = int(site.target_count)
    if site.targets == "random":
        rho = r * np.sqrt(rng.random(n))  # uniform over the disc
        phi = 2.0 * np.pi * rng.random(n)
        return [(cx + float(a * math.cos(b)), cy + float(a * math.sin(b)))
                for a, b in zip(rho, phi, strict=True)]
    xs, ys = truth.grid.meshgrid()
    pick = ~truth.safe & ~truth.unknown & ((xs - cx) ** 2 + (ys - cy) ** 2 <= r * r)
    cells = np.flatnonzero(pick)
    if cells.size == 0:
        raise InputError("site.targets", f"'hazardous': no truly unsafe ground within "
                                         f"target_radius_m = {r:g} m of the target")
    k = rng.choice(cells, size=n, replace=cells.size < n)
    return [(float(xs.flat[i]), float(ys.flat[i])) for i in k]


def target_truly_safe(truth: TruthMaps, x_m: float, y_m: float) -> bool:
    """Whether a lander set down at the target itself (no sensors) stands safely."""
    from landsight.studies.experiment.metrics import site_truly_safe

    return site_truly_safe(truth, x_m, y_m)


def summarise(outcomes: list[dict]) -> dict:
    """The sample's endpoints over its targets' outcomes (module docstring); rates over
    all targets, the divert over the targets with a site (NaN without one)."""
    n = len(outcomes)
    found = [o for o in outcomes if o["found"]]
    diverts = [o["divert_m"] for o in found]
    return {"n_targets": n,
            "safe_landing_rate": sum(bool(o["truly_safe"]) for o in outcomes) / n,
            "meets_threshold_rate": sum(bool(o["meets_threshold"]) for o in outcomes) / n,
            "found_rate": len(found) / n,
            "mean_divert_m": float(np.mean(diverts)) if diverts else math.nan,
            "sensorless_safe_rate": sum(bool(o["target_truly_safe"]) for o in outcomes) / n}
