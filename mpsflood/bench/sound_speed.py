"""The weakly compressible PPE against the dam-break loads and fronts, as ensembles (``mpsflood bench --only
sound_speed``).

Per ``pressure.sound_speed_factor`` (0: the incompressible default), an ensemble of runs that differ only in
settings that should not matter (:data:`IMPACT_MEMBERS`: the first steps cut differently through ``time.dt_max``
and ``time.cfl``), because one run's impact noise and front are rough functions of such settings:
- the far-wall impact (:func:`mpsflood.bench.dambreak_impact_point`, 20 x 40 particles): the pressure noise and
  peak in rho g H, and the front against Koshizuka & Oka's MPS curve;
- the 40 x 80 front against that curve (:func:`mpsflood.bench.dambreak_point`), one member per ``time.dt_max`` of
  :data:`mpsflood.bench.timestep.DT_MAX` but the last.
"""

from __future__ import annotations

import time

from .timestep import DT_MAX, spread

# 1.2 ms and 1 ms give the 1.5 ms run (the Courant limit binds), so they are not members
IMPACT_MEMBERS = ("time.dt_max=0.002", "time.dt_max=0.0015", "time.dt_max=0.0008", "time.dt_max=0.0006",
                  "time.cfl=0.19", "time.cfl=0.21")
FACTORS = (0.0, 3.8, 4.0, 4.2)


def sound_speed_ensembles(factors=FACTORS, impact_members=IMPACT_MEMBERS, dt_max=DT_MAX[:4], impact_extra=(),
                          wp_extra=(), log=print) -> list[dict]:
    """Per factor: impact noise, impact peak, 20 x 40 and 40 x 80 front errors as mean, sd, min and max over the
    members (a member the detectors stop is counted as failed and left out), with the members themselves."""
    from .common import dambreak_impact_point, dambreak_point, guarded

    rows = []
    for f in factors:
        t0 = time.perf_counter()
        ov = [f"pressure.sound_speed_factor={f:g}"] if f > 0 else []
        imp = [guarded(dambreak_impact_point, [*ov, m, *impact_extra], "dambreak_impact",
                       ("err_ko_mps", "impact_peak", "impact_noise")) for m in impact_members]
        wp = [guarded(dambreak_point, [*ov, f"time.dt_max={d}", *wp_extra], "dambreak", ("err_ko_mps",))
              for d in dt_max]
        for r in imp:  # the probe's history is kept by the variants section; here it would only bloat results.json
            r.pop("probe_t", None)
            r.pop("probe_p", None)
        row = {"factor": f, "impact_noise": spread([r["impact_noise"] for r in imp]),
               "impact_peak": spread([r["impact_peak"] for r in imp]),
               "front_20x40": spread([r["err_ko_mps"] for r in imp]),
               "front_40x80": spread([r["err_ko_mps"] for r in wp]), "impact": imp, "wp": wp}
        rows.append(row)
        if log is not None:
            log(f"  factor {f:<4g} impact noise {_cell(row['impact_noise'])} rho g H | front 20 x 40 "
                f"{_cell(row['front_20x40'], 100, 2)} %, 40 x 80 {_cell(row['front_40x80'], 100, 3)} %  "
                f"[{time.perf_counter() - t0:.0f} s]")
    return rows


def _cell(s, scale=1.0, digits=3):
    """``mean (min-max)`` of one :func:`~mpsflood.bench.timestep.spread` entry, with the failed members named."""
    fail = f", {s['failed']} failed" if s["failed"] else ""
    return f"{scale * s['mean']:.{digits}f} ({scale * s['min']:.{digits}f}-{scale * s['max']:.{digits}f}{fail})"


def markdown(rows) -> str:
    head = ("| sound_speed_factor | impact noise (rho g H), mean (min-max) | impact peak | front 20 x 40 vs K&O MPS "
            "(%) | front 40 x 80 (%) |\n|---|---|---|---|---|")
    out = [head]
    for r in rows:
        out.append(f"| {r['factor']:g} | {_cell(r['impact_noise'])} | {_cell(r['impact_peak'], digits=2)} | "
                   f"{_cell(r['front_20x40'], 100, 2)} | {_cell(r['front_40x80'], 100, 3)} |")
    return "\n".join(out)


TITLE = "sound speed: the weakly compressible PPE against the dam-break impact and fronts, as ensembles:"


def section(smoke: bool) -> list[dict]:
    """The bench section: every factor, or (smoke) off and 4.2 with two impact members and a 20 x 40 front."""
    if smoke:
        return sound_speed_ensembles((0.0, 4.2), ("time.dt_max=0.002", "time.dt_max=0.0008"), (1e-3,),
                                     wp_extra=["particles.l0=0.0073"])
    return sound_speed_ensembles()
