"""Hazard assessment (pure arrays, no Mitsuba): fuzzy engine, terrain characteristics,
T-hazard maps and ground truth (Howard & Seraji 2004, sections II-A to II-C).

Modules: :mod:`hazard.fuzzy` (membership functions, variables, rule bases, exact
defuzzification), :mod:`hazard.scale` (the 0..255 output sets), :mod:`hazard.lander`
(tolerances), :mod:`hazard.rulebases` (shipped TOML rule bases in ``hazard/rules/``),
:mod:`hazard.terrain_features` (plane fit, slope, roughness), :mod:`hazard.image_roughness`
(paper eq. 1), :mod:`hazard.thazard` (T-hazard maps), :mod:`hazard.truth` (ground truth),
:mod:`hazard.maps` (the HazardMap type).
"""
