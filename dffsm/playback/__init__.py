"""Looking at results: figures and the 3-D browser playback.

:mod:`~dffsm.playback.plots` (matplotlib) and :mod:`~dffsm.playback.viz`
(meshcat), imported on use.
"""

__all__ = ["DPI", "FORMATS"]

# here, not in figkit, so that the command line's options cost no numpy import
#: Default resolution of raster figures [dots per inch] (PDF and SVG are vector).
DPI = 120
#: The file formats a figure can be written in, named by the file's suffix.
FORMATS = ("png", "pdf", "svg")
