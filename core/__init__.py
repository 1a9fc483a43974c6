"""The shared kernel under every other layer: errors and checks, atomic file I/O for EXR,
PNG and GeoTIFF with one permission policy (:mod:`landsight.core.atomic`), shipped TOML
rule files by name or path (:mod:`landsight.core.rulefiles`), array fields of frozen
dataclasses, named random streams and order statistics.

Nothing here knows about terrain, sensors or hazard; every other package may import it,
and it imports none of them.
"""
