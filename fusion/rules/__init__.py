"""Certainty rules (TOML) of the fusion, one file per sensor: how much a sensor's T-hazard
map is trusted (see :mod:`landsight.fusion.certainty`; not the terrain rule bases of
``landsight.hazard.rules``)."""
