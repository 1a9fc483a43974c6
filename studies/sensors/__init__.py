"""Sensors as objects: the protocol every sensor of a suite implements, the built-in
camera, lidar and radar, user sensors from plugins, and the one writer of their products.

>>> from landsight.studies.sensors import build_sensors  # doctest: +SKIP
>>> for sensor in build_sensors(config):                  # doctest: +SKIP
...     products = sensor.sense(world, pose, seed)
...     write_products(products, sensor.file_names(), folder)
"""

from landsight.core.lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "Sensor": "base", "SensorProducts": "base", "StudySettings": "base",
    "BeamSensor": "beam", "LidarSensor": "beam", "RadarSensor": "beam",
    "elevation_cell_m": "beam", "CameraSensor": "camera",
    "build_sensors": "registry", "certainty_rules_for": "registry",
    "configured_sensors": "registry", "sensor_class": "registry",
    "sensor_classes": "registry", "write_product": "writer", "write_products": "writer",
})
