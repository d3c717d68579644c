"""Figures from results, for files and notebooks alike.

Every function takes a result object (it computes nothing), draws on the caller's ``ax=`` or
``axes=`` when given, else on a new :class:`matplotlib.figure.Figure`, and returns the
Figure. Nothing here calls ``matplotlib.use``, touches pyplot's state or closes a figure:
the caller's backend stays as it was. matplotlib is imported only when a figure is drawn.
"""

from lobes.plot.campbell import campbell_figure
from lobes.plot.check import check_figure
from lobes.plot.design import design_figure
from lobes.plot.frf import frf_figure
from lobes.plot.lobes import lobes_figure
from lobes.plot.simulation import plot_simulation
from lobes.plot.verify import verify_figure

__all__ = [
    "campbell_figure",
    "check_figure",
    "design_figure",
    "frf_figure",
    "lobes_figure",
    "plot_simulation",
    "verify_figure",
]
