"""Fusion (pure arrays, no Mitsuba): map alignment, certainty factors, F-hazard and
certainty maps, and landing-site selection (Howard & Seraji 2004, sections II-D to II-F).

Modules: :mod:`landsight.fusion.sensors` (one sensor's map and pose, :class:`SensorMapInput`),
:mod:`landsight.fusion.alignment` (data transformation, eqs. 2-4 and the full-pose form),
:mod:`landsight.fusion.projection` (image-space maps projected onto the ground plane),
:mod:`landsight.fusion.resample` (nearest / area-weighted resampling that keeps UNKNOWN honest),
:mod:`landsight.fusion.certainty` (per-sensor certainty rules, ``fusion/rules/*.toml``),
:mod:`landsight.fusion.fuse` (eqs. 5-7, :class:`FusedMap`), :mod:`landsight.fusion.contributions`
(exact
table form of eq. 5's terms), :mod:`landsight.fusion.multisensor` (:func:`fuse_sensors`, the whole
frame) and :mod:`landsight.fusion.site` (landing-site selection).
"""
