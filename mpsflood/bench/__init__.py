"""``mpsflood bench``: the suite of sections, one module each, run in order into one results.json.

Sections: throughput (:mod:`.throughput`), work_precision (:mod:`.work_precision`), variants (:mod:`.variants`),
scene_costs (:mod:`.scene_costs`), stability (:mod:`.stability`), output (:mod:`.output`), and on request timestep,
sound_speed, paper_cases (modules of the same names), throughput3d and work_precision3d (the 3-D halves of
throughput and work_precision: :data:`SECTION_APIS`). Results go to ``outdir`` as JSON (machine, versions, config
hash per point) and CSV, with PNG plots. Wall times exclude compilation: the first step of each run (which
compiles or loads the numba cache) is timed apart. Thread counts are set per subprocess (numba reads
NUMBA_NUM_THREADS at start-up). The probes the sections share (a timed run, the dam-break points) are in
:mod:`.common`, which imports none of the sections.
"""

from __future__ import annotations

import json
import math
import time
from importlib import import_module
from pathlib import Path

from .common import ROOT_CONFIGS

SECTIONS = ("throughput", "work_precision", "variants", "scene_costs", "stability", "output", "timestep",
            "sound_speed", "paper_cases", "throughput3d", "work_precision3d")
# run with --full, --smoke or --only only (the ensembles take minutes)
ON_REQUEST = ("timestep", "sound_speed", "paper_cases", "throughput3d", "work_precision3d")
# run with --only only: the paper's cases as ensembles per pressure setting take about 40 minutes on 2 cores
ONLY = ("paper_cases",)
# run with --full or --only, not in --smoke (the CI slice): the 3-D sizes take minutes
NOT_SMOKE = ("throughput3d", "work_precision3d")
# the sections with a TITLE, section(smoke) and markdown(rows) of their own, run after the others in this order:
# a module mpsflood/bench/<name>.py, or an object named in SECTION_APIS ("module:attribute")
ENSEMBLE_SECTIONS = ("timestep", "sound_speed", "paper_cases", "throughput3d", "work_precision3d")
SECTION_APIS = {"throughput3d": "throughput:THROUGHPUT3D",  # one timing loop for 2-D and 3-D
                "work_precision3d": "work_precision:WORK_PRECISION3D"}  # one plot and still-tank measure


def section_api(name: str):
    """The TITLE, section(smoke) and markdown(rows) of an ENSEMBLE_SECTIONS section."""
    mod, _, attr = SECTION_APIS.get(name, name).partition(":")
    m = import_module(f".{mod}", __name__)
    return getattr(m, attr) if attr else m


def check_sections(names) -> list[str]:
    """The named bench sections, or ValueError naming the unknown ones and the allowed ones."""
    bad = [s for s in names if s not in SECTIONS]
    if bad:
        raise ValueError(f"unknown section(s) {', '.join(bad)}; allowed: {', '.join(SECTIONS)}")
    return list(names)


def run_bench(outdir, full=False, smoke=False, threads=None, only=None):
    """Run the suite (or the ``only`` sections, merged into an existing results.json in ``outdir``)."""
    from . import scene_costs, stability, throughput, variants, work_precision

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    sections = check_sections(only) if only else [s for s in SECTIONS
                                                   if (full or smoke or s not in ON_REQUEST) and s not in ONLY
                                                   and not (smoke and s in NOT_SMOKE)]
    res = {}
    if only and (out / "results.json").exists():
        res = json.loads((out / "results.json").read_text())
    res["machine"] = throughput.machine()
    res.setdefault("mode_by_section", {})
    mode = "smoke" if smoke else ("full" if full else "quick")
    res["mode"] = mode
    for s in sections:
        res["mode_by_section"][s] = mode
    threads = threads or [1, 2]

    def save():  # after every section, so an interrupted suite keeps what it measured
        res["total_wall_s"] = time.perf_counter() - t_start
        (out / "results.json").write_text(json.dumps(res, indent=1, default=float))
        md = summary_markdown(res)
        (out / "summary.md").write_text("\n\n".join(md.values()) + "\n")

    if "throughput" in sections:
        if smoke:
            sizes, steps, repeats = [5000], 5, 1
        elif full:
            sizes, steps, repeats = [5000, 10000, 20000, 40000, 80000, 160000], 20, 3
        else:
            sizes, steps, repeats = [10000, 20000, 40000], 15, 2
        print(f"throughput (dam break, Koshizuka & Oka 1996 geometry; the fastest of {repeats} runs a point):")
        res["throughput"] = throughput.run_throughput(sizes, threads, steps, repeats)
        res["growth_exponents"] = throughput.growth_exponents(res["throughput"])
        throughput.write_csv(res["throughput"], out / "throughput.csv")

    save()
    if "work_precision" in sections:
        work_precision.section(res, out, smoke, full)

    save()
    if "variants" in sections:
        print("pressure-scheme variants (still tank; dam break 20 x 40 with far-wall impact pressure"
              + ("; sg07 bridge force" if full else "") + "):")
        res["variants"] = variants.variant_points(smoke=smoke, with_sg07=full)
        try:
            variants.plot_variants(res["variants"], out / "variants.png")
        except ImportError:  # pragma: no cover
            pass

    save()
    if "scene_costs" in sections and not smoke:
        print("what each scene pays for (ms per step by phase):")
        res["scene_costs"] = scene_costs.scene_costs()

    save()
    if "stability" in sections:
        print("stability map:")
        res["stability"] = []
        for label, name, ov, pert, rep in stability.stability_cases(smoke, full):
            r = stability.stability_case(label, name, ov, pert, rep)
            res["stability"].append(r)
            print(f"  {label:34s} {r['status']:14s} {r['detail'][:70]}")
    save()
    if "output" in sections:
        from .output import markdown, output_costs

        print("output: file size and write time per output.compress setting (sg07 records):")
        res["output"] = output_costs(ROOT_CONFIGS / "sg07.toml", 0.5 if smoke else 6.2)
        for r in res["output"]:
            print(f"  {r['setting']:8s} {r['size_mb']:7.1f} MB  {r['write_ms_per_record']:6.1f} ms/record")
        save()
        (out / "output.md").write_text(markdown(res["output"]) + "\n")
    for name in ENSEMBLE_SECTIONS:  # each module: TITLE, section(smoke) -> rows, markdown(rows)
        if name in sections:
            mod = section_api(name)
            print(mod.TITLE)
            res[name] = mod.section(smoke)
            save()
            (out / f"{name}.md").write_text(mod.markdown(res[name]) + "\n")
            if hasattr(mod, "plot"):  # a figure of its own (work_precision3d's Pareto panels)
                try:
                    mod.plot(res[name], out)
                except ImportError:  # pragma: no cover
                    print("  (matplotlib missing: no plot)")
    print(f"results in {out} ({res['total_wall_s']:.0f} s)")
    return res






def summary_markdown(res) -> dict:
    """Markdown table rows of a results dict (used for the README's Performance section)."""
    cols = ["solve", "assembly", "neighbours", "correction", "amg_setup", "explicit", "number_density"]
    rows = []
    for r in res.get("throughput", []):
        ph = r["phase_ms"]
        head = f"| {r['particles']} | {r['threads']} | {r['step_ms']:.1f} | {r['particle_steps_per_s'] / 1e6:.3f} | "
        solver = (f" | {r.get('ppe_iterations_mean', float('nan')):.1f} | {r.get('spmv_ms', float('nan')):.3f} | "
                  f"{r.get('cg_iteration_spmv', float('nan')):.1f}")
        rows.append(head + " | ".join(f"{ph.get(c, 0.0):.1f}" for c in cols) + solver + " |")
    g = res.get("growth_exponents", {}).get("1", {})
    growth = ", ".join(f"{k} {v:.2f}" for k, v in g.items())
    wp = []
    for r in res.get("dambreak", []):
        wp.append(f"| dam break | {' '.join(r['overrides']) or 'default'} | {r['wall_s']:.1f} | "
                  f"{100 * r['err_ko_mps']:.2f} % vs K&O MPS, {100 * r['err_experiment']:.1f} % vs experiment |")
    for r in res.get("channel", []) + res.get("sg07", []):
        wp.append(f"| {r['case']} | {' '.join(r['overrides']) or 'default'} | {r['wall_s']:.1f} | "
                  f"RMS depth difference {100 * r['depth_rms_diff']:.2f} cm from the tight run |")
    for r in res.get("hydrostatic", []):
        wp.append(f"| hydrostatic | {' '.join(r['overrides']) or 'default'} | {r['wall_s']:.1f} | "
                  f"mean {100 * r['mean_error']:.2f} %, RMS {100 * r['rms_fluctuation']:.2f} % |")
    var = []
    for r in res.get("variants", []):
        hs, db, sg = r["hydrostatic"], r.get("dambreak"), r.get("sg07")
        cells = [r["label"], f"{1e3 * hs.get('rms_speed_max', math.nan):.1f}", f"{100 * hs['mean_error']:.2f} %",
                 f"{100 * hs['rms_fluctuation']:.2f} %", f"{hs.get('cost_ratio', math.nan):.2f}"]
        cells += ([f"{100 * db['err_ko_mps']:.2f} %", f"{db['impact_peak']:.2f}", f"{db['impact_noise']:.3f}",
                   f"{db['wall_s']:.1f}"] if db else ["", "", "", ""])
        cells += ([f"{sg['force_x_mean']:.0f}", f"{sg['force_x_noise']:.0f}", f"{sg['wall_s']:.0f}"] if sg
                  else ["", "", ""])
        var.append("| " + " | ".join(cells) + " |")
    return {"BENCH_ROWS": "\n".join(rows), "GROWTH": growth, "WP_ROWS": "\n".join(wp),
            "VARIANT_ROWS": "\n".join(var)}
