"""The bench's stability map: hard cases (the dam break at large Courant numbers and from an overlapping start, a
tall column, light and heavy timbers, a timber at the wall, the channel at up to twice its inflow speed; with
--full, coarse and fine channels), each run to its end or to the diagnosis that stops it."""

from __future__ import annotations

import time

import numpy as np

from .common import load_config


# --- stability map ------------------------------------------------------------------------------------------
def stability_case(label, name, overrides, perturb=0.0, replace=()):
    from ..simulation import Simulation, SimulationError

    cfg, h = load_config(name, overrides, replace)
    sim = Simulation(cfg)
    if perturb > 0:  # hard start: overlapping particles at t = 0
        from .. import kinds as K

        rng = np.random.default_rng(0)
        fl = sim.model.kind == K.FLUID
        sim.model.pos[fl] += rng.uniform(-perturb, perturb, size=(int(fl.sum()), 2)) * sim.model.l0
    t0 = time.perf_counter()
    try:
        summ = sim.run(None)
        status, detail = "stable", f"t = {summ.t:.3g} s, {summ.steps} steps"
    except SimulationError as e:
        status, detail = f"failed ({e.check})", str(e)
    return {"label": label, "case": name, "overrides": overrides, "config_hash": h, "status": status,
            "detail": detail, "wall_s": time.perf_counter() - t0, "max_speed": sim.model.max_speed()}


def stability_cases(smoke: bool, full: bool):
    db = ["particles.l0=0.0073", "time.end=0.2", "time.dt_max=0.002"]
    cases = [("dam break, CFL 0.5", "dambreak.toml", db + ["time.cfl=0.5"], 0.0, ()),
             ("overlapping start (+-0.45 l0)", "dambreak.toml", db + ["time.end=0.1"], 0.45, ())]
    if smoke:
        return cases
    cases += [(f"dam break, CFL {c}", "dambreak.toml", db + [f"time.cfl={c}"], 0.0, ()) for c in (0.1, 0.3, 0.4)]
    # a column five times taller than wide collapsing onto the far wall
    cases += [("tall column (1.0 m) onto the far wall", "dambreak.toml",
               ["particles.l0=0.0073", "scene.tank.height=1.2", "scene.tank.fluid_height=1.0", "time.end=0.4",
                "time.dt_max=0.002"], 0.0, ())]
    arch = ["time.end=1.5"]
    for sg in (0.3, 0.5, 0.95):
        cases.append((f"timber sg {sg}", "archimedes.toml", arch, 0.0,
                      [("specific_gravity = 0.7", f"specific_gravity = {sg}")]))
    cases.append(("timber touching the side wall", "archimedes.toml", arch, 0.0, [("x = 3.0", "x = 1.05")]))
    ch = ["time.end=1.0", "scene.channel.length=30", "scene.bridge.x=20", "scene.inflow.block_length=10"]
    for f in (1.0, 1.5, 2.0):
        cases.append((f"channel inflow {f:g}x", "channel.toml", ch + [f"scene.channel.velocity={3.6 * f:g}"],
                      0.0, ()))
    if full:
        cases += [(f"channel l0 {l0}", "channel.toml", ch + [f"particles.l0={l0}"], 0.0, ()) for l0 in (0.05, 0.2)]
    return cases
