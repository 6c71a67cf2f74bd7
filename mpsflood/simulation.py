"""The run of a config: :class:`Simulation` builds the 2-D model (:mod:`mpsflood.simulation2d`) or, for
``scene.dimension = 3``, the 3-D one (:mod:`mpsflood.simulation3d`); both share the time loop of the 2-D class."""

from __future__ import annotations

from .simulation2d import Simulation2D, SimulationError, Summary, configure_threads
from .simulation3d import Simulation3D

__all__ = ["Simulation", "Simulation2D", "Simulation3D", "SimulationError", "Summary", "configure_threads"]


class Simulation:
    """``Simulation(cfg, progress=False, log=None)``: the run of ``cfg`` (a :class:`Simulation2D`, or a
    :class:`Simulation3D` when ``cfg.scene.dimension == 3``); call ``.run()`` on it."""

    def __new__(cls, cfg, progress: bool = False, log=None):
        impl = Simulation3D if cfg.scene.dimension == 3 else Simulation2D
        return impl(cfg, progress=progress, log=log)
