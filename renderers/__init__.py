"""Everything Mitsuba: backend choice, terrain mesh and scene, reflectance, camera, lidar, radar.

Only this package imports ``mitsuba``/``drjit``; the variant is chosen once, in
:mod:`landsight.renderers.backend`.
"""
