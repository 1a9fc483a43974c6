"""Studies: the application on top of the pure layers, in parts that import one way.

``config`` (the study schema, checks, build) -> ``products`` (file formats) ->
``sensors`` (the sensor protocol and the built-ins) -> ``experiment`` (sweep, runner,
one sample) -> ``report`` and ``calibration`` -> ``cli`` (the ``landsight`` commands).
Each part's ``__init__`` names its public API (docs/README.md).
"""
