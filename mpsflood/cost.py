"""The predicted wall time of a run before it starts (``mpsflood check``'s ``predicted wall time`` line; issue 39).

A run costs about N x steps x c(d, n_nb) / S(threads) seconds, kernels compiled and cached:

- N the scene's particles, steps = (time.end + initial.relax_time) / dt with dt the method's stable step
  (:meth:`mpsflood.physics.method.Method.stable_dt`) for the speed 1.45 u, u = max(the scene's largest initial
  speed, sqrt(2 g H)) and H the scene's water depth (the speed a dam break or a surge reaches; in a channel the
  stream and its waves);
- c(d, n_nb) = a_d + b n_nb the seconds per particle-step on one thread, n_nb the neighbours a lattice particle
  has within the largest of the three radii (the work of the pair loops grows with it, the rest does not);
- S(T) = 1 + s (min(T, cores) - 1) the gain of T threads.

The constants come from whole runs on the quiet 2-core machine the project is developed on (below), the slope in
n_nb from ``benchmarks/cost_model.py``'s short runs at two radii; checked there against other whole runs
(docs/performance.md, "Predicted wall time"). On another machine the prediction scales with its speed.
"""

from __future__ import annotations

import math
import os

# seconds per particle-step on one thread, a_d + b n_nb, from whole runs on the quiet 2-core machine (their wall
# times in docs/performance.md and docs/three_d.md, on 2 threads counted at THREAD_GAIN): sg07 (15,015 particles,
# 2,076 steps, 22.5 s; 28 neighbours) in 2-D, its slope b from the short runs of benchmarks/cost_model.py (which a
# loaded machine runs 1.5-1.9 times slower); sg07_3d (263,660 particles, 1,934 steps, 1,575 s; 122 neighbours) and
# pier_jam_3d at 2.1 l0 (115,900 particles, 169.9 s; 32) in 3-D
COST = {2: (0.71e-6, 0.0158e-6), 3: (1.54e-6, 0.0279e-6)}
THREAD_GAIN = 0.6  # S(2) = 1.6: the gain of the second thread (1.5 in 2-D, 1.6-1.8 in 3-D)
# the largest speed a run reaches, in units of its scale max(u0, sqrt(2 g H)): sg07 took 1.51 and sg07_3d 1.41
# times the steps of a run at the scale itself
SPEED_FACTOR = 1.45


def neighbours(re: float, dim: int) -> int:
    """Neighbours of a lattice particle within re (in l0) on the square (2-D) or cubic (3-D) lattice (the count of
    :func:`mpsflood.kernels.mps.lattice_constants`)."""
    from .kernels import mps as km

    return int(km.lattice_constants(re, re, re, dim)[4])


def threads() -> int:
    """The thread count a run will use (numba's: NUMBA_NUM_THREADS, else the machine's cores)."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


def predict(cfg, model, n_particles: int, n_threads: int | None = None) -> dict:
    """The prediction for the run ``cfg`` with its built ``model`` (:class:`mpsflood.physics.step.Model`):
    ``seconds``, ``steps``, ``dt`` (s), ``neighbours``, ``threads``, ``particle_steps``."""
    from .physics.method import water_depth

    dim = int(model.dim)
    k = cfg.kernel
    nb = neighbours(max(k.re_n, k.re_grad, k.re_lap), dim)
    depth = water_depth(model.scene.info) or 0.0
    g = model.method.gravity_magnitude
    u = SPEED_FACTOR * max(float(model.max_speed()), math.sqrt(2.0 * g * depth) if depth > 0 else 0.0)
    dt = model.method.stable_dt(cfg.time, u)
    dt = max(dt, cfg.time.dt_min)
    span = cfg.time.end + max(cfg.initial.relax_time, 0.0)
    steps = int(math.ceil(span / dt)) if dt > 0 else 0
    a, b = COST[dim]
    t = n_threads if n_threads is not None else threads()
    gain = 1.0 + THREAD_GAIN * (min(t, os.cpu_count() or t) - 1)
    ps = float(n_particles) * steps
    return {"seconds": ps * (a + b * nb) / gain, "steps": steps, "dt": dt, "neighbours": nb, "threads": t,
            "particle_steps": ps}


def line(p: dict) -> str:
    """The ``check`` line of a prediction."""
    s = p["seconds"]
    shown = f"{s:.0f} s" if s < 120 else (f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.1f} h")
    return (f"predicted wall time: {shown} on {p['threads']} thread{'s' if p['threads'] != 1 else ''} (about "
            f"{p['steps']} steps of {p['dt']:.3g} s, {p['particle_steps'] / 1e6:.3g} M particle-steps, "
            f"{p['neighbours']} neighbours a particle; kernels cached; mpsflood.cost, within a factor of 2 on the "
            "machine it was calibrated on)")
