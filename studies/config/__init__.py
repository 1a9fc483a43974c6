"""The study's schema and what checks and resolves it: the sections of a study TOML
(:class:`StudyConfig`), loading one (:func:`load_study`), the body's defaults, the
sensors' sections (built-ins and plugins), and provenance (the study's hash).
"""

from landsight.core.lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "StudyConfig": "study",
    "parse_study": "study",
    "TerrainConfig": "study",
    "LanderConfig": "study",
    "SurfaceConfig": "study",
    "SunConfig": "study",
    "SpacecraftConfig": "study",
    "RulesConfig": "study",
    "FusionConfig": "study",
    "SiteConfig": "study",
    "OutputConfig": "study",
    "DescentConfig": "study",
    "RangeSpec": "study",
    "SENSOR_NAMES": "study",
    "load_study": "study_file",
    "SensorsConfig": "sensors",
    "CameraConfig": "sensors",
    "LidarConfig": "sensors",
    "RadarConfig": "sensors",
    "MountConfig": "sensors",
    "sensor_names": "sensors",
    "resolve_study": "body_defaults",
    "config_hash": "provenance",
    "plugin_names": "sensor_plugins",
})
