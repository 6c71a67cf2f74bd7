"""Figures and animations of a run (matplotlib; imported only by the ``plot`` and ``animate`` commands).

- :mod:`.figures`: PNG snapshots, depth profiles and timber tracks (``mpsflood plot``).
- :mod:`.animation`: GIF / MP4 of the particles (``mpsflood animate``).
"""

from .figures import PAPER_TIMES, plot_all

__all__ = ["PAPER_TIMES", "plot_all"]
