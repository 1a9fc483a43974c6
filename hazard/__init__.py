"""Hazard assessment (pure arrays, no Mitsuba): fuzzy engine, terrain characteristics,
T-hazard maps and ground truth (Howard & Seraji 2004, sections II-A to II-C).

Modules: :mod:`landsight.hazard.fuzzy` (membership functions, variables, rule bases, exact
defuzzification), :mod:`landsight.hazard.scale` (the 0..255 output sets),
:mod:`landsight.hazard.lander`
(tolerances), :mod:`landsight.hazard.rulebases` (shipped terrain rule bases, ``hazard/rules/``),
:mod:`landsight.hazard.terrain_features` (plane fit, slope, roughness),
:mod:`landsight.hazard.image_roughness`
(paper eq. 1), :mod:`landsight.hazard.thazard` (T-hazard maps), :mod:`landsight.hazard.truth`
(ground truth; the lander contact in :mod:`landsight.hazard.contact`, its geometry and kernel
in :mod:`landsight.hazard.contact_geometry` and :mod:`landsight.hazard.contact_kernel`),
:mod:`landsight.hazard.maps` (the HazardMap type).
"""
