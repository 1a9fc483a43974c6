"""Calibration as code: each map kind's rule sets and landing decision fitted against
the lander-contact truth on procedural cases and validated on held-out ones (real DEMs
among them), and the check that a run reproduces a shipped rule file.
"""

from landsight.core.lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "run_calibration": "lidar",
    "run_camera_calibration": "camera",
    "radar_calibration": "radar",
    "run_fused_calibration": "fused",
    "reproduction_differences": "repro",
    "Case": "cases",
    "quick_suites": "cases",
})
