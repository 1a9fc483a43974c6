"""Running a study: the sweep's samples, the Dask runner, one sample end to end (world,
sensing step, fusion, site, scores), a descent, and the one-sample run the commands that
sense are (:func:`sense_one_sample`).
"""

from landsight.core.lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "run_study": "runner",
    "run_study_inline": "runner",
    "RunSummary": "runner",
    "Sample": "sweep",
    "Sweep": "sweep",
    "expand_sweep": "sweep",
    "run_sample": "pipeline",
    "sample_seed": "pipeline",
    "sense_one_sample": "pipeline",
    "SensedSample": "pipeline",
    "PAIRED_KEYS": "pipeline",
    "run_step": "step",
    "sense_suite": "step",
    "spacecraft_pose": "step",
    "run_descent": "descent",
    "World": "world",
    "build_world": "world",
    "WorldConfig": "world",
    "draw_targets": "targets",
    "study_window": "windowing",
})
