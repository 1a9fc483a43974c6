"""Fusion (pure arrays, no Mitsuba): map alignment, certainty factors, F-hazard and
certainty maps, and landing-site selection (Howard & Seraji 2004, sections II-D to II-F).

Modules: :mod:`fusion.sensors` (one sensor's map and pose, :class:`SensorMapInput`),
:mod:`fusion.alignment` (data transformation, eqs. 2-4 and the full-pose form),
:mod:`fusion.resample` (nearest / area-weighted resampling that keeps UNKNOWN honest),
:mod:`fusion.certainty` (per-sensor certainty rule sets, ``fusion/rules/*.toml``),
:mod:`fusion.fuse` (eqs. 5-7, :class:`FusedMap`), :mod:`fusion.contributions` (exact
table form of eq. 5's terms), :mod:`fusion.pipeline` (:func:`fuse_sensors`, the whole
frame) and :mod:`fusion.site` (landing-site selection).
"""
