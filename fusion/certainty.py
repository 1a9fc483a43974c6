"""Certainty factors: how much each sensor's T-hazard map is trusted, per cell.

Howard & Seraji 2004, section II-E (docs/method.md section 6). Each sensor carries its own
certainty rule set - data, one TOML file per sensor in ``fusion/rules/`` - fuzzy on the
spacecraft's distance to the surface (``altitude_m``: NEAR / DISTANT / FAR) with the
certainty ``beta`` as output (LOW / MEDIUM / HIGH), defuzzified by the paper's
peak/area weighted average (the hazard engine's :class:`landsight.hazard.fuzzy.rules.RuleBase`
with ``defuzz = "peak_area"``):

=========  ========  =======  =======
distance   camera    lidar    radar
=========  ========  =======  =======
NEAR       HIGH      MEDIUM   LOW
DISTANT    MEDIUM    HIGH     MEDIUM
FAR        LOW       MEDIUM   HIGH
=========  ========  =======  =======

plus the unknown-cell rule: ``beta_k(cell) = 0`` where sensor k's map is UNKNOWN.
All breakpoints in the TOML files are defaults of this project, not the paper's values.

Beyond the paper (its second stated limitation), ``camera_sun.toml`` is a sun-aware
camera rule set: the paper's camera rules under a high sun on a surface facing it,
LOW certainty at low sun elevation and where the surface faces away from the sun
(local incidence near or past 90 deg). Its inputs are ``altitude_m``,
``sun_elevation_deg`` and ``incidence_deg``; without a per-cell incidence the
flat-ground value ``90 - sun_elevation_deg`` is used, and with a high sun on flat
ground it gives the paper's camera certainty, so the two rule sets are comparable in
a study. A study picks the family with :func:`rule_set_name` (``"paper"`` or
``"sun-aware"``).

Adding a sensor adds its own TOML file (any rule base whose output is ``certainty`` on
[0, 1]); its name, or a path, goes in
:attr:`landsight.fusion.sensors.SensorMapInput.certainty_rules`.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path

import numpy as np

from landsight.core.errors import InputError
from landsight.hazard.fuzzy.rules import RuleBase

#: Folder of the shipped certainty rule sets.
RULES_DIR = Path(__file__).resolve().parent / "rules"
#: Rule-set families a study can choose between.
RULE_FAMILIES = ("paper", "sun-aware")
#: Input names with a built-in source.
ALTITUDE_INPUT = "altitude_m"
SUN_ELEVATION_INPUT = "sun_elevation_deg"
INCIDENCE_INPUT = "incidence_deg"


def available_rule_sets() -> list[str]:
    """Names of the shipped certainty rule sets (``fusion/rules/*.toml``)."""
    return sorted(p.stem for p in RULES_DIR.glob("*.toml"))


def rule_set_path(name_or_path: str | Path) -> Path:
    """The TOML file of a rule set given by name (shipped) or path."""
    p = Path(name_or_path)
    if p.suffix == ".toml":
        if not p.is_file():
            raise InputError("certainty_rules", f"file {p} does not exist")
        return p
    p = RULES_DIR / f"{name_or_path}.toml"
    if not p.is_file():
        raise InputError("certainty_rules", f"no rule set {str(name_or_path)!r} (shipped: "
                                            f"{available_rule_sets()}; or give a .toml path)")
    return p


@lru_cache(maxsize=64)
def _load(path: str, mtime: float) -> RuleBase:
    rb = RuleBase.from_toml(Path(path))
    lo, hi = rb.output.range
    if lo < 0 or hi > 1:
        raise InputError(f"{path}: output.range", f"certainty must lie in [0, 1], got {(lo, hi)}")
    return rb


def load_certainty_rules(name_or_path: str | Path) -> RuleBase:
    """Load (and cache) a certainty rule set by name (``"camera"``...) or TOML path."""
    p = rule_set_path(name_or_path).resolve()
    return _load(str(p), p.stat().st_mtime)


def rule_set_name(sensor: str, family: str = "paper") -> str:
    """The rule set a sensor uses in a rule-set family.

    ``"paper"``: the sensor's own name (``camera``, ``lidar``, ``radar``...).
    ``"sun-aware"``: ``camera_sun`` for the camera, the sensor's own name otherwise.
    """
    if family not in RULE_FAMILIES:
        raise InputError("certainty_rules", f"must be one of {RULE_FAMILIES}, got {family!r}")
    if family == "sun-aware" and sensor == "camera":
        return "camera_sun"
    return sensor


def local_incidence_deg(slope_deg, aspect_deg, sun_elevation_deg: float,
                        sun_azimuth_deg: float) -> np.ndarray:
    """Angle (deg) between the surface normal and the direction toward the sun.

    ``cos i = cos(slope) sin(el) + sin(slope) cos(el) cos(az - aspect)``, with the
    aspect the compass direction the slope faces (downhill), clockwise from north, and
    the sun's azimuth likewise (:mod:`landsight.scenes.sun`). 0 = sun straight above the facet,
    90 = grazing, > 90 = facing away (self-shadowed).

    Parameters
    ----------
    slope_deg, aspect_deg : array_like
        Surface slope and aspect, degrees (from the active sensors' elevation maps).
    sun_elevation_deg, sun_azimuth_deg : float
        Sun direction, degrees.

    Returns
    -------
    ndarray, float64, degrees in [0, 180]
    """
    s = np.radians(np.asarray(slope_deg, dtype=np.float64))
    a = np.radians(np.asarray(aspect_deg, dtype=np.float64))
    el, az = np.radians(float(sun_elevation_deg)), np.radians(float(sun_azimuth_deg))
    c = np.cos(s) * np.sin(el) + np.sin(s) * np.cos(el) * np.cos(az - a)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def certainty_inputs(rules: RuleBase, altitude_m: float, context: Mapping | None = None,
                     layers: Mapping | None = None) -> dict:
    """Gather the inputs a certainty rule set needs.

    Sources, in order: ``altitude_m`` from the on-board altitude; ``context`` (scalars
    or arrays on the map's grid, e.g. ``sun_elevation_deg``); ``layers`` of the aligned
    map (per-cell, e.g. ``incidence_deg``); and, for ``incidence_deg`` alone, the
    flat-ground value ``90 - sun_elevation_deg``.

    Raises
    ------
    InputError
        When an input has no source, naming it.
    """
    context = dict(context or {})
    layers = dict(layers or {})
    out = {}
    for name in rules.input_names:
        if name == ALTITUDE_INPUT and name not in context:
            out[name] = float(altitude_m)
        elif name in context:
            out[name] = context[name]
        elif name in layers:
            out[name] = layers[name]
        elif name == INCIDENCE_INPUT and SUN_ELEVATION_INPUT in context:
            out[name] = 90.0 - np.asarray(context[SUN_ELEVATION_INPUT], dtype=np.float64)
        else:
            raise InputError(name, f"certainty rule set {rules.name!r} needs input {name!r}: "
                                   "give it in the sensor's context (e.g. --sun-elevation) "
                                   "or as a map layer")
    return out


def certainty_factor(rules: RuleBase, inputs: Mapping, unknown: np.ndarray | None = None,
                     shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Certainty factor ``beta`` per cell from a rule set, with the unknown-cell rule.

    Parameters
    ----------
    rules : RuleBase
        A certainty rule set (output on [0, 1]).
    inputs : dict of input name to float or ndarray
        Scalars or arrays broadcastable to ``shape``.
    unknown : ndarray of bool, optional
        The sensor's UNKNOWN cells: ``beta = 0`` there.
    shape : tuple of int, optional
        Result shape (default: ``unknown.shape``, else the broadcast of the inputs).

    Returns
    -------
    ndarray, float32, in [0, 1]
        ``beta``; also 0 where an input is NaN or no certainty rule fired.
    """
    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in inputs.items()}
    if shape is None:
        shape = unknown.shape if unknown is not None else np.broadcast_shapes(
            *(a.shape for a in arrays.values()))
    if all(a.ndim == 0 for a in arrays.values()):
        # Scalar inputs (the paper's altitude rules): infer once, broadcast.
        inf = rules.infer({k: a.reshape(1) for k, a in arrays.items()}, keep_strengths=False)
        value = 0.0 if inf.unknown[0] else float(np.clip(inf.output[0], 0.0, 1.0))
        if unknown is None:
            return np.full(shape, value, dtype=np.float32)
        return np.where(np.asarray(unknown, dtype=bool), np.float32(0.0), np.float32(value))
    full = {k: np.broadcast_to(a, shape) for k, a in arrays.items()}
    inf = rules.infer(full, unknown=unknown, keep_strengths=False)
    beta = np.where(inf.unknown, 0.0, np.clip(inf.output, 0.0, 1.0))
    if unknown is not None:
        beta = np.where(np.asarray(unknown, dtype=bool), 0.0, beta)
    return beta.astype(np.float32)
