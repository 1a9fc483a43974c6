"""The terrain rule bases shipped in ``hazard/rules/`` (or a user's TOML file).

A terrain rule base turns terrain characteristics into T-hazard: ``table1`` is Howard &
Seraji 2004 Table I (slope x roughness, lidar and radar), ``camera`` the camera rules of
section II-C, ``slope`` the slope column alone (a coarse radar); ``table1-paper`` and
``camera-paper`` keep the paper-reading set shapes. (Not to be confused with the fusion's
certainty rules, :mod:`landsight.fusion.certainty`, which ship a ``camera`` file too.)
Their input sets are written in units of lander or image parameters (``scale`` keys),
resolved here from a :class:`landsight.hazard.lander.LanderSpec` and, for the camera, an
intensity scale. Files are found and read by :mod:`landsight.core.rulefiles`.
"""

from __future__ import annotations

from pathlib import Path

from landsight.core.rulefiles import RuleFile, RuleFolder
from landsight.hazard.fuzzy.rules import RuleBase
from landsight.hazard.lander import LanderSpec

#: The shipped terrain rule bases.
TERRAIN_RULES = RuleFolder("landsight.hazard.rules", kind="terrain rule base",
                           field="rule base")
#: Their folder (a study's input-file digests cover every file in it).
RULES_DIR = TERRAIN_RULES.path


def available_rule_bases() -> list[str]:
    """Names of the shipped terrain rule bases (``table1``, ``camera``...)."""
    return TERRAIN_RULES.names()


def rule_base_path(name_or_path: str | Path) -> Path:
    """The TOML file of a shipped terrain rule base name, or the given path."""
    return TERRAIN_RULES.resolve(name_or_path)


def rule_base_file(name_or_path: str | Path) -> RuleFile:
    """The parsed TOML document of a terrain rule base, by shipped name or path."""
    return TERRAIN_RULES.load(name_or_path)


def load_rule_base(name_or_path: str | Path = "table1", lander: LanderSpec | None = None,
                   intensity_scale: float | None = None, **params: float) -> RuleBase:
    """Load a shipped terrain rule base by name or a TOML file by path.

    Parameters
    ----------
    name_or_path : str or Path
        ``"table1"``, ``"camera"`` (:func:`available_rule_bases`) or a path to a TOML
        file (format in :mod:`landsight.hazard.fuzzy.rules`).
    lander : LanderSpec, optional
        Resolves ``scale = "slope_limit_deg"``/``"obstacle_limit_m"``/``"footprint_m"``;
        default ``LanderSpec()``.
    intensity_scale : float, optional
        Resolves ``scale = "intensity_scale"`` (camera rules); default 1.0, i.e. the set
        points are read as absolute intensities.
    **params : float
        Further parameters for ``scale`` keys of user files.
    """
    lander = lander or LanderSpec()
    values = dict(lander.params())
    values["intensity_scale"] = 1.0 if intensity_scale is None else float(intensity_scale)
    values.update(params)
    return RuleBase.from_dict(rule_base_file(name_or_path).data,
                              params={k: float(v) for k, v in values.items()})
