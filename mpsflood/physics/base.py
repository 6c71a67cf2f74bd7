"""What the model is built on: the particle state and the method's constants, the
pressure solver with its bookkeeping, the time step's limits, the warm start and the checkpoint reset.

A model is three explicit objects and the recipe of its step: ``state`` (:class:`~mpsflood.state.ParticleState`,
the arrays), ``method`` (:class:`~mpsflood.physics.method.Method`, the constants) and ``compressibility``
(:class:`~mpsflood.physics.method.Compressibility`, the PPE's diagonal). ``model.pos``, ``model.l0`` and the like
read those objects (:class:`~mpsflood.state.StateView`); the parts of the step receive the state and the
constants, not the model.
"""

from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

from .. import kinds as K
from ..kernels import mps as km
from ..state import ParticleState, StateView
from .method import Compressibility, Method
from .pressure import PressureSolver


class PhaseTimer:
    def __init__(self):
        self.total = defaultdict(float)
        self._t = 0.0

    def start(self):
        self._t = time.perf_counter()

    def lap(self, name):
        t = time.perf_counter()
        self.total[name] += t - self._t
        self._t = t


class ModelBase:
    """The state, the constants and the pressure solve's bookkeeping of :class:`~mpsflood.physics.step.Model`;
    ``step(dt)`` and ``max_speed()`` are its."""

    # the particle state's arrays (the same arrays, never copies)
    pos = StateView("state")
    vel = StateView("state")
    kind = StateView("state")
    body = StateView("state")
    p = StateView("state")
    n_star = StateView("state")
    surface = StateView("state")
    rho_i = StateView("state", "density")
    n = StateView("state")
    # the method's constants
    dim = StateView("method")
    l0 = StateView("method")
    re_n = StateView("method")
    re_grad = StateView("method")
    re_lap = StateView("method")
    n0 = StateView("method")
    n0_lap = StateView("method")
    lam = StateView("method")
    n0_grad = StateView("method")
    count0 = StateView("method")
    rho = StateView("method")
    nu = StateView("method")
    g = StateView("method")
    sound_speed = StateView("compressibility")
    p_ref = StateView("compressibility")
    _contact = None  # the wetted-contact rule's particles (a bool array) when the subclass applies it

    def __init__(self, cfg, scene, dim: int):
        self.cfg = cfg
        self.scene = scene
        self.method = Method.from_config(cfg, dim)
        self.state = ParticleState.from_scene(scene)
        self.state.density[:] = self.method.rho
        self.compressibility = Compressibility.from_config(cfg, scene.info, self.method)
        self.t = 0.0
        self.steps = 0
        self.timers = PhaseTimer()
        pr = cfg.pressure
        self.solver = PressureSolver(pr.solver, pr.tol, pr.maxiter, pr.amg_reuse, pr.amg_theta,
                                     pr.amg_interpolation, pr.amg_smoother, pr.amg_jacobi_omega)
        self.last_iters = 0
        self.last_residual = 0.0
        self.last_converged = True
        self.last_matrix = None
        self.ppe_unknowns = 0
        self.n_active = 0
        n = self.state.n
        self._raw = np.zeros(n)  # the last two PPE solutions per particle (before the clamp) and the guess
        self._raw_prev = np.zeros(n)
        self._guess = np.zeros(n)
        self._history = 0
        self._dt_prev = 1.0
        self._row = None  # the fixed row numbering (pressure.amg_reuse > 1)
        self._rows = None
        self._numbered_at = -1  # neighbour-list build at which the numbering was last examined

    def max_speed(self) -> float:
        raise NotImplementedError

    def stable_dt(self) -> float:
        """Largest dt allowed by Courant, gravity and viscous limits and the configured bounds."""
        return self.method.stable_dt(self.cfg.time, self.max_speed())

    def _warm_start(self, dt):
        """The CG's first guess: the pressure extrapolated linearly from the last two solutions (before the
        clamp), which saves about one iteration in seven; the last pressure when there is less history. The
        history starts again at every checkpoint (:meth:`reset_caches`), so a resumed run makes the same
        guesses."""
        if self._history < 2:
            return self.p
        km.extrapolate(self._raw, self._raw_prev, dt / self._dt_prev, self._guess)
        return self._guess

    def _ppe_source(self, pos, vstar, kind, start, nbr, dt):
        """(the PPE's source of every particle, the diagonal's kappa / dt^2): the scheme's source
        (``self.source``), the weakly compressible shift, and no suction at a solid-solid contact (``self._contact``,
        the wetted-contact rule; None without it): a closing gap pushes, never pulls."""
        wc = self.compressibility
        diag_add = wc.kappa / dt ** 2
        src = self.source(pos, vstar, kind, start, nbr, dt)
        if wc.src_shift:
            src += wc.src_shift / dt ** 2
        if self._contact is not None:
            np.maximum(src, 0.0, out=src, where=self._contact)
        return src, diag_add

    def _solve(self, A, b, x0, rows, unk, m: int, dt: float) -> None:
        """Solve the PPE A x = b (first guess x0) and put x into the pressures of ``rows`` (the unknowns ``unk``;
        ``m`` of them), keeping the raw solution for the next warm start and the solver's figures."""
        tm = self.timers
        s0, v0 = self.solver.setup_time, self.solver.solve_time
        x, its, res, ok = self.solver.solve(A, b, x0, self._ppe.diagonal)
        self.last_matrix = A
        self._raw, self._raw_prev = self._raw_prev, self._raw
        km.scatter_pressure(rows, unk, x, self.cfg.pressure.clamp_negative, self.p, self._raw)
        self._history = min(self._history + 1, 2)
        self._dt_prev = dt
        self.last_iters, self.last_residual, self.last_converged = its, res, ok
        self.ppe_unknowns = m
        tm.total["amg_setup"] += self.solver.setup_time - s0
        tm.total["solve"] += self.solver.solve_time - v0

    def _restore_particles(self, ck: dict) -> None:
        """What every checkpoint holds (mpsflood.output.netcdf.read_checkpoint): the particles, the time and step
        count, and the soluble wall's block and converted count (``state`` = (t, steps, converted, ...))."""
        self.pos[:] = ck["pos"]
        self.vel[:] = ck["vel"]
        self.p[:] = ck["p"]
        self.kind[:] = ck["kind"]
        st = ck["state"]
        self.t = float(st[0])
        self.steps = int(st[1])
        if self.inflow is not None:
            self.inflow.block = np.flatnonzero(self.kind == K.INFLOW)
            self.inflow.converted = int(st[2])

    def reset_caches(self) -> None:
        """Forget the neighbour list, the AMG hierarchy and the warm start's history. Done at every checkpoint
        (``output.checkpoint_every``), so a run resumed from one continues exactly as the uninterrupted run did."""
        self.nlist.invalidate()
        self.solver.reset()
        self._row = None
        self._history = 0
