"""Rule-base data files (TOML) shipped with landsight; see :mod:`landsight.hazard.rulebases`."""
