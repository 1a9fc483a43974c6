"""Shipped lander presets (TOML), read by :func:`landsight.hazard.lander.load_lander`."""
