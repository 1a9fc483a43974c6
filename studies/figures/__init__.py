"""Figures of a study report, matplotlib (Agg) without pyplot.

Drawing, on plain arrays (each function returns a :class:`matplotlib.figure.Figure`):

* :mod:`~landsight.studies.figures.style`: colours per sensor, rc settings, :func:`save_png`;
* :mod:`~landsight.studies.figures.curves`: curves against a swept parameter;
* :mod:`~landsight.studies.figures.counts`: shares and error-rate bars with 95 % Wilson
  intervals, confusion matrices;
* :mod:`~landsight.studies.figures.maps`: map panels (paper Figs. 3 and 11-13);
* :mod:`~landsight.studies.figures.tracks`: descent trajectories (paper Fig. 9).

The report's figures, from a study read back (:mod:`landsight.studies.results`) to a PNG,
a CSV of the numbers behind it and a caption (:class:`~.item.FigureItem`):
:mod:`~.errors`, :mod:`~.descent`, :mod:`~.sites`, :mod:`~.samples` and
:mod:`~.terrain3d` (the 3-D view); :mod:`~.windows` frames maps onto their known cells.
"""
