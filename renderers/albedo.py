"""The surface albedo as a Mitsuba texture: a constant, or a per-cell map on the mesh.

An albedo map (:attr:`landsight.scenes.surface.Surface.albedo_map`, one value per terrain
cell) is carried on the terrain mesh as the per-vertex RGB attribute
:data:`ALBEDO_ATTRIBUTE` (one vertex per cell centre, :mod:`landsight.renderers.mesh`) and
read by a ``mesh_attribute`` texture, so the albedo is interpolated barycentrically
between cell centres. Every reflectance model (:mod:`landsight.renderers.reflectance`,
:mod:`landsight.renderers.regolith`) takes its albedo from :func:`albedo_texture`.
"""

from __future__ import annotations

from landsight.scenes.surface import Surface

#: Name of the per-vertex RGB albedo attribute on the terrain mesh.
ALBEDO_ATTRIBUTE = "vertex_albedo"


def albedo_texture(surface: Surface) -> dict:
    """The albedo as a Mitsuba texture: the mesh attribute if a map is given, else a constant."""
    if surface.albedo_map is not None:
        return {"type": "mesh_attribute", "name": ALBEDO_ATTRIBUTE}
    return {"type": "rgb", "value": float(surface.albedo)}
