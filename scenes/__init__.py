"""The world, without Mitsuba: terrain, ground truth, sun and surface, and shared geometry.

Everything here is plain numpy. The georeferenced grid (:mod:`landsight.scenes.grid`) and the
sensor pose (:mod:`landsight.scenes.pose`) are the shared geometry that every other package uses,
so that map alignment is always explicit.
"""
