"""A finished study read back and reported: its tidy tables (:func:`load_results`),
pooled intervals, paired comparisons, the figures and the self-contained HTML page
(:func:`build_report`).
"""

from landsight.core.lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "load_results": "results",
    "StudyResults": "results",
    "build_report": "page",
    "report_figures": "page",
    "paired_comparison": "paired",
    "PairedComparison": "paired",
    "stratified": "paired",
    "pool": "aggregate",
    "mean_ci": "aggregate",
    "render_terrain_view": "view3d",
})
