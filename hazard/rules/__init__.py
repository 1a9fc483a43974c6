"""Terrain rule bases (TOML) shipped with landsight: T-hazard from terrain or image
characteristics (see :mod:`landsight.hazard.rulebases`; not the certainty rules of
``landsight.fusion.rules``)."""
