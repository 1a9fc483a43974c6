"""Certainty rule sets of the fusion, one TOML file per sensor (see fusion.certainty)."""
