"""Looking at results: figures and the 3-D browser playback.

:mod:`~dffsm.playback.plots` (matplotlib) and :mod:`~dffsm.playback.viz`
(meshcat), imported on use.
"""

__all__: list[str] = []
