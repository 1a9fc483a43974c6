"""Rule-base data files (TOML) shipped with landsight; see :mod:`hazard.rulebases`."""
