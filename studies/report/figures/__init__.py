"""Figures of a study report, matplotlib (Agg) without pyplot.

Drawing, on plain arrays (each function returns a :class:`matplotlib.figure.Figure`):

* :mod:`~landsight.studies.report.figures.style`: colours per sensor, rc settings, :func:`save_png`,
  the series drawn per axes (:func:`~landsight.studies.report.figures.style.count_series`);
* :mod:`~landsight.studies.report.figures.curves`: curves against a swept parameter, with
  intervals and ``n``;
* :mod:`~landsight.studies.report.figures.counts`: shares with 95 % Wilson intervals, bars of
  rates with their intervals, confusion matrices;
* :mod:`~landsight.studies.report.figures.grids`: heat maps over two swept parameters;
* :mod:`~landsight.studies.report.figures.maps`: map panels (paper Figs. 3 and 11-13);
* :mod:`~landsight.studies.report.figures.tracks`: descent trajectories (paper Fig. 9).

The report's figures, from a study read back (:mod:`landsight.studies.report.results`) to a PNG,
a CSV of the numbers behind it and a caption (:class:`~.item.FigureItem`):
:mod:`~.errors`, :mod:`~.heatmaps`, :mod:`~.descent`, :mod:`~.differences`,
:mod:`~.sites`, :mod:`~.samples` and :mod:`~.terrain3d` (the 3-D view); :mod:`~.facets`
splits a study into series and small multiples by its swept parameters, and
:mod:`~.windows` frames maps onto their known cells.
"""
