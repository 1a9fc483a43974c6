"""Provenance: what produced an output (config hash, versions, git commit, variant)."""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

_PACKAGES = ("landsight", "mitsuba", "drjit", "numpy", "scipy", "opencv-contrib-python-headless",
             "OpenEXR", "rasterio", "pydantic", "dask", "distributed")


_CANONICAL = json.JSONEncoder(sort_keys=True, separators=(",", ":"), default=str)


def canonical_json(obj) -> str:
    """Key-sorted, compact JSON: the form that is hashed (one encoder, built once: a
    sweep hashes the overrides of every sample)."""
    return _CANONICAL.encode(obj)


def config_hash(obj) -> str:
    """SHA-256 (hex, first 16 characters) of the canonical JSON of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:16]


@lru_cache(maxsize=1)
def package_versions() -> dict[str, str]:
    out = {}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    out["python"] = platform.python_version()
    return out


@lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The project's git commit (with ``-dirty`` when the tree has changes), or None."""
    root = Path(__file__).resolve().parents[1]
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, timeout=10)
        if sha.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True, timeout=10)
        return sha.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.TimeoutExpired):
        return None


def provenance(variant: str | None = None) -> dict:
    """Versions, git commit and Mitsuba variant, for output headers and records."""
    return {"versions": package_versions(), "git_commit": git_commit(), "variant": variant}


def input_file_digests(study) -> dict[str, str]:
    """SHA-256 of the shipped rule bases, certainty rules, fused landing decisions and lander
    presets, and of every
    ``.toml`` path the config or its sweep names (``rules.*``, ``lander.preset``), and of
    the albedo map (``surface.albedo_map``, also where swept), and of the rule files of the
    plugin sensors the study has sections for, keyed by its path.

    ``study`` is a :class:`landsight.studies.config.study.StudyConfig` (not imported here: the
    config imports this module for its hash)."""
    from landsight.fusion.certainty import RULES_DIR as CERTAINTY_DIR
    from landsight.fusion.decision import DECISIONS_DIR
    from landsight.hazard.lander import LANDERS_DIR
    from landsight.hazard.rulebases import RULES_DIR

    shipped = (RULES_DIR, CERTAINTY_DIR, LANDERS_DIR, DECISIONS_DIR)
    paths = {p for d in shipped for p in d.glob("*.toml")}
    named = [study.rules.lidar, study.rules.radar, study.rules.camera, study.lander.preset]
    for key, spec in study.sweep.items():
        if key.startswith(("rules.", "lander.")) and isinstance(spec, list):
            named += [v for v in spec if isinstance(v, str)]
    paths |= {Path(v) for v in named if isinstance(v, str) and v.endswith(".toml")}
    # the albedo map (surface.albedo_map, also swept): a changed raster is a changed study
    swept = study.sweep.get("surface.albedo_map")
    albedo_maps = [study.surface.albedo_map] + (swept if isinstance(swept, list) else [])
    paths |= {Path(v) for v in albedo_maps if isinstance(v, str)}
    # a plugin sensor's own rule files (its certainty rules, a terrain rule base given as a
    # path): a changed file is a changed study, as for the shipped ones
    plugins = getattr(study.sensors, "model_extra", None) or {}
    if plugins:
        from landsight.studies.config.sensor_plugins import plugin_sensor_classes

        classes = plugin_sensor_classes()
        for name in plugins:
            for ref in (getattr(classes.get(name), "certainty_rules", None),
                        getattr(classes.get(name), "default_terrain_rules", None)):
                if ref is not None and str(ref).endswith(".toml"):
                    paths.add(Path(ref))
    out = {}
    for p in sorted(paths, key=str):
        # shipped files by their place in the package (two camera.toml exist), others as given
        key = f"{p.parent.parent.name}/{p.parent.name}/{p.name}" if p.parent in shipped else str(p)
        out[key] = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "missing"
    return out
