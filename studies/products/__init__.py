"""The files a study writes: hazard, fused, elevation and truth maps (EXR, GeoTIFF,
PNG), the study folder's layout with atomic writes, and the dataset manifest.
"""

from landsight.core.lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "write_hazard_map": "mapfiles",
    "read_hazard_map": "mapfiles",
    "write_fused_map": "mapfiles",
    "read_fused_map": "mapfiles",
    "write_elevation_map": "mapfiles",
    "read_elevation_map": "mapfiles",
    "write_hazard_png": "mapfiles",
    "write_hazard_geotiff": "mapfiles",
    "write_fused_geotiff": "mapfiles",
    "write_landable_geotiff": "mapfiles",
    "write_truth_geotiff": "mapfiles",
    "StudyStore": "store",
    "StudyLock": "store",
    "write_manifest": "manifest",
    "write_dataset_docs": "manifest",
})
