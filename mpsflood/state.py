"""The particle state: the arrays of one run, allocation only (architecture.md, "the house").

A structure of arrays in the layout the kernels take: positions and velocities float64 C-order (N, d), kinds
int8, body numbers int32 (-1 for none), number densities and pressures float64 (N,). The dimension d is a property
of the arrays (``dim``), so the same object holds a 2-D or a 3-D scene; axes x along, y up, and in 3-D z across.
``bodies`` is the scene's list of rigid bodies (empty for water alone), kept beside the arrays so that the 3-D
timbers can join without a new container. ``density`` is each particle's density sigma in kg/m^3 (the water's, a
timber's sg times it: the pressure correction's 1 / sigma), ``surface`` the free-surface flags of the step. PySPH's
``ParticleArray`` is the model.

The model (:class:`mpsflood.physics.step.Model`, in either dimension) holds one, and its
parts (timbers, inflow, outflow, guards, shifting) receive it, not the model: they change these arrays and nothing
else. :class:`StateView` lets a model read ``model.pos`` for ``model.state.pos``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class ParticleState:
    pos: np.ndarray  # (N, d) m
    vel: np.ndarray  # (N, d) m/s
    kind: np.ndarray  # (N,) int8, mpsflood.kinds
    body: np.ndarray  # (N,) int32 body number, -1 for none
    n_star: np.ndarray = None  # (N,) number density of the step
    p: np.ndarray = None  # (N,) Pa
    bodies: list = field(default_factory=list)
    density: np.ndarray = None  # (N,) kg/m^3, sigma of the pressure correction (0 until a model sets it)
    surface: np.ndarray = None  # (N,) bool, the free-surface flags of the step

    def __post_init__(self):
        self.pos = np.ascontiguousarray(self.pos, np.float64)
        self.vel = np.ascontiguousarray(self.vel, np.float64)
        if self.pos.ndim != 2 or self.pos.shape[1] not in (2, 3):
            raise ValueError(f"positions of shape {self.pos.shape}; allowed: (N, 2) or (N, 3)")
        if self.vel.shape != self.pos.shape:
            raise ValueError(f"velocities of shape {self.vel.shape}; allowed: {self.pos.shape}, as the positions")
        self.kind = np.ascontiguousarray(self.kind, np.int8)
        self.body = np.ascontiguousarray(self.body, np.int32)
        n = self.n
        if self.kind.shape != (n,) or self.body.shape != (n,):
            raise ValueError("kind and body need one entry per particle")
        if self.n_star is None:
            self.n_star = np.zeros(n)
        if self.p is None:
            self.p = np.zeros(n)
        if self.density is None:
            self.density = np.zeros(n)
        if self.surface is None:
            self.surface = np.zeros(n, np.bool_)

    @property
    def n(self) -> int:
        return self.pos.shape[0]

    @property
    def dim(self) -> int:
        return self.pos.shape[1]

    def vector(self) -> np.ndarray:
        """A new zeroed (N, d) array (a velocity increment, a displacement)."""
        return np.zeros((self.n, self.dim))

    @classmethod
    def from_scene(cls, scene) -> ParticleState:
        """Copies of a built scene's arrays (the scene keeps its initial state)."""
        return cls(scene.pos.astype(np.float64).copy(), scene.vel.astype(np.float64).copy(),
                   scene.kind.astype(np.int8).copy(), scene.body.astype(np.int32).copy(),
                   bodies=list(scene.bodies))


class StateView:
    """A read-only attribute of a model that is the same-named attribute of one of its parts (``model.pos`` is
    ``model.state.pos``, ``model.l0`` is ``model.method.l0``; ``name`` when the part calls it otherwise): the arrays
    are the state's own, never copies."""

    def __init__(self, part: str, name: str | None = None):
        self.part = part
        self.name = name

    def __set_name__(self, owner, name):
        if self.name is None:
            self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return getattr(getattr(obj, self.part), self.name)
