"""The bench's scene costs: what each scene pays per step by phase (skip what a scene does not need)."""

from __future__ import annotations

from .common import load_config


# --- what a scene pays for ----------------------------------------------------------------------------------
def scene_costs(t_end: float = 0.5) -> list[dict]:
    """Per-phase time of short runs of scenes with and without each optional part, and of sg07 with the far
    part of the soluble-wall block kept in the neighbour search (the saving that switching it off buys)."""
    from ..simulation import Simulation

    rows = []
    cases = [("dam break (no timbers, inflow, outflow)", "dambreak.toml", ["time.end=0.1"], False),
             ("channel (inflow, outflow, bed resistance)", "channel.toml", [f"time.end={t_end}"], False),
             ("sg07 (+ 4 timbers)", "sg07.toml", [f"time.end={t_end}"], False),
             ("sg07, whole soluble-wall block searched", "sg07.toml", [f"time.end={t_end}"], True)]
    for label, name, ov, all_active in cases:
        cfg, h = load_config(name, ov)
        sim = Simulation(cfg)
        if all_active and sim.model.inflow is not None:
            sim.model.inflow.reach = 1e9  # every block particle stays in the neighbour search
        summ = sim.run(None)
        rows.append({"label": label, "case": name, "overrides": ov, "config_hash": h, "steps": summ.steps,
                     "wall_s": summ.wall - summ.compile_wall,
                     "ms_per_step": {k: 1e3 * v / max(summ.steps, 1) for k, v in summ.phases.items()}})
        print(f"  {label:44s} {1e3 * (summ.wall - summ.compile_wall) / max(summ.steps, 1):6.1f} ms/step  "
              + " ".join(f"{k}={1e3 * v / max(summ.steps, 1):.1f}" for k, v in sorted(summ.phases.items())))
    return rows
