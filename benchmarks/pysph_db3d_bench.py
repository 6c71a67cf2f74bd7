"""Benchmark wrapper around PySPH's shipped ``pysph.examples.dam_break_3d`` (SPHERIC test 2), for
benchmarks/pysph_3d_side_by_side.sh. Runs the shipped example unchanged (scheme, kernel, dt, geometry) and adds:

* post_step: every step, the water heights at the gauges H2 and H4 (x = 0.992 and 2.638 m from the wall the
  water runs towards, on the centreline across), by two measures: 'top' (the highest fluid particle within
  1.5 dx of the gauge's vertical line, the measure of the issue's PySPH figures) and 'column' (the top of the
  water standing on the floor, no vertical gap wider than 2 dx: mpsflood's default gauge) and 'fraction' (where
  the water fraction along the line falls below one half: mpsflood's 'fraction' gauge); kept in memory;
* at the end: gauges.npz (t, and H2_ / H4_ top, column, fraction) and bench.json (steps, particles, solve wall
  time) in the output directory.

The example's axes are found from its particles at the start, not assumed: the up axis is the fluid's shortest
extent (0.55 m), the along axis the longest of the tank; the along coordinate is measured from the wall the
water runs towards (mirrored if the column sits at the low end).
"""

import json
import os
import sys
import time

import numpy as np
from pysph.examples import dam_break_3d as db
from pysph.solver.application import Application

GAUGES = {"H2": 0.992, "H4": 2.638}


def _app_class():
    for v in vars(db).values():
        if isinstance(v, type) and issubclass(v, Application) and v is not Application:
            return v
    raise SystemExit("no Application subclass in pysph.examples.dam_break_3d")


def fraction_height(dxa, up, dac, dx, level=0.5):
    """mpsflood's 'fraction' gauge (mpsflood.kernels.probes.gauge_fraction) on PySPH's fluid: where the water
    fraction phi(y) = sum W / S0 along the line, W = (1 - r^2 / h^2)^3 within h = 2 dx, S0 = (64 pi / 315) (h /
    dx)^3, first falls below one half going up from dx above the bed, in steps of dx / 4 (0 if below it there).
    ``dxa``, ``dac``: the particles' offsets from the line along and across; ``up``: their heights above the bed."""
    h = 2.0 * dx
    sel = dxa * dxa + dac * dac < h * h
    if not sel.any():
        return 0.0
    a, y, c = dxa[sel], up[sel], dac[sel]
    ys = np.arange(dx, y.max() + h + 1e-12, 0.25 * dx)
    r2 = a[None, :] ** 2 + (y[None, :] - ys[:, None]) ** 2 + c[None, :] ** 2
    phi = np.where(r2 < h * h, (1.0 - r2 / (h * h)) ** 3, 0.0).sum(axis=1) / (64.0 * np.pi / 315.0 * 8.0)
    below = np.flatnonzero(phi < level)
    if below.size == 0 or below[0] == 0:
        return 0.0
    k = below[0]
    return float(ys[k - 1] + (phi[k - 1] - level) / (phi[k - 1] - phi[k]) * (ys[k] - ys[k - 1]))


class Bench(_app_class()):
    def create_particles(self):
        pa = super().create_particles()
        arrays = {p.name: p for p in pa}
        self._fluid = arrays.get("fluid", pa[0])
        f = self._fluid
        allx = np.concatenate([p.x for p in pa])
        ally = np.concatenate([p.y for p in pa])
        allz = np.concatenate([p.z for p in pa])
        ext_tank = [np.ptp(allx), np.ptp(ally), np.ptp(allz)]
        ext_fluid = [np.ptp(f.x), np.ptp(f.y), np.ptp(f.z)]
        self._up = int(np.argmin(ext_fluid))
        rest = [a for a in range(3) if a != self._up]
        self._along = max(rest, key=lambda a: ext_tank[a])
        self._across = [a for a in rest if a != self._along][0]
        coords = (allx, ally, allz)
        lo = float(coords[self._along].min())
        hi = float(coords[self._along].max())
        fc = (f.x, f.y, f.z)[self._along]
        self._mirror = float(fc.mean()) < 0.5 * (lo + hi)  # the column at the low end: measure from the high end
        # the tank's inner faces: the fluid's own extremes at the start touch the far wall, the floor
        self._wall = float(fc.min() if self._mirror else fc.max())
        self._floor = float((f.x, f.y, f.z)[self._up].min())
        self._mid = float(np.mean((f.x, f.y, f.z)[self._across]))
        self._dx = float(getattr(self, "dx", 0.02))
        self._t = []
        self._h = {f"{g}_{m}": [] for g in GAUGES for m in ("top", "column", "fraction")}
        self._nf = f.get_number_of_particles()
        self._nb = sum(p.get_number_of_particles() for p in pa) - self._nf
        self._record(0.0)
        return pa

    def _record(self, t):
        f = self._fluid
        c = (f.x, f.y, f.z)
        # along coordinate from the wall the water runs towards (the experiment's x); the column's far end at the
        # tank's length 3.22 m
        h = 0.5 * self._dx  # the outermost fluid particle lies half a spacing inside the far wall
        xa = (c[self._along] - (self._wall + h - 3.22)) if not self._mirror else ((self._wall - h + 3.22)
                                                                                  - c[self._along])
        up = c[self._up] - self._floor + 0.5 * self._dx
        ac = c[self._across] - self._mid
        self._t.append(t)
        for g, xg in GAUGES.items():
            sel = np.hypot(xa - xg, ac) < 1.5 * self._dx
            ys = np.sort(up[sel])
            self._h[f"{g}_top"].append(float(ys[-1] + 0.5 * self._dx) if ys.size else 0.0)
            top = 0.0
            if ys.size and ys[0] <= 2 * self._dx:
                top = ys[0]
                for y in ys[1:]:
                    if y - top > 2 * self._dx:
                        break
                    top = y
                top += 0.5 * self._dx
            self._h[f"{g}_column"].append(float(top))
            self._h[f"{g}_fraction"].append(fraction_height(xa - xg, up, ac, self._dx))

    def post_step(self, solver):
        self._record(solver.t + solver.dt)


if __name__ == "__main__":
    t0 = time.time()
    app = Bench()
    app.setup(sys.argv[1:])
    t1 = time.time()
    app.solve()
    t2 = time.time()
    s = app.solver
    out = dict(argv=sys.argv[1:], openmp=bool(app.options.with_openmp),
               omp_num_threads=os.environ.get("OMP_NUM_THREADS"), nfluid=app._nf, nboundary=app._nb,
               steps=int(s.count), t_final=float(s.t), setup_wall_s=t1 - t0, solve_wall_s=t2 - t1,
               axes=dict(up=app._up, along=app._along, across=app._across, mirrored=app._mirror))
    np.savez(os.path.join(app.output_dir, "gauges.npz"), t=np.array(app._t),
             **{k: np.array(v) for k, v in app._h.items()})
    with open(os.path.join(app.output_dir, "bench.json"), "w") as fh:
        json.dump(out, fh, indent=1)
    print("BENCH", json.dumps(out))
