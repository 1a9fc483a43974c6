"""Loading the rule bases shipped in ``hazard/rules/`` (or a user's TOML file).

``table1`` is Howard & Seraji 2004 Table I (slope x roughness, lidar and radar),
``camera`` the camera rules of section II-C. Their input sets are written in units
of lander or image parameters (``scale`` keys), resolved here from a
:class:`landsight.hazard.lander.LanderSpec` and, for the camera, an intensity scale.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from landsight.core.errors import InputError
from landsight.hazard.fuzzy.rules import RuleBase
from landsight.hazard.lander import LanderSpec

#: Folder of the shipped rule-base files.
RULES_DIR = Path(__file__).resolve().parent / "rules"


def available_rule_bases() -> list[str]:
    """Names of the shipped rule bases (``table1``, ``camera``...)."""
    return sorted(p.stem for p in RULES_DIR.glob("*.toml"))


def rule_base_path(name_or_path: str | Path) -> Path:
    """The TOML file of a shipped rule base name, or the given path."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise InputError(str(p), "rule base file does not exist")
        return p
    shipped = RULES_DIR / f"{name_or_path}.toml"
    if not shipped.is_file():
        raise InputError("rule base", f"no shipped rule base {str(name_or_path)!r} "
                                      f"(available: {available_rule_bases()}) and no such file")
    return shipped


def load_rule_base(name_or_path: str | Path = "table1", lander: LanderSpec | None = None,
                   intensity_scale: float | None = None, **params: float) -> RuleBase:
    """Load a shipped rule base by name or a TOML file by path.

    Parameters
    ----------
    name_or_path : str or Path
        ``"table1"``, ``"camera"`` or a path to a TOML file (format in
        :mod:`landsight.hazard.fuzzy.rules`).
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
    path = rule_base_path(name_or_path).resolve()
    st = path.stat()
    # a rule base is immutable: a study's samples share one per file version and
    # parameter set instead of parsing and checking the TOML for every map
    return _load_cached(str(path), st.st_mtime_ns, st.st_size,
                        tuple(sorted((k, float(v)) for k, v in values.items())))


@lru_cache(maxsize=64)
def _load_cached(path: str, mtime_ns: int, size: int, values: tuple) -> RuleBase:
    return RuleBase.from_toml(Path(path), params=dict(values))
