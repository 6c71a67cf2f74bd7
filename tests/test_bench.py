"""The CI slice of `mpsflood bench`: output files complete, numbers finite, the default settings stable."""

import json
import math

import pytest

from .test_cli import mpsflood


@pytest.mark.smoke
@pytest.mark.long
def test_bench_smoke_writes_complete_finite_results(tmp_path):
    r = mpsflood("bench", "--smoke", "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads((tmp_path / "results.json").read_text())
    assert (tmp_path / "throughput.csv").read_text().count("\n") == 1 + len(res["throughput"])
    for row in res["throughput"]:
        assert row["particle_steps_per_s"] > 0 and math.isfinite(row["step_ms"])
        assert all(math.isfinite(v) and v >= 0 for v in row["phase_ms"].values())
        # the solve's cost per CG iteration in matrix-vector products: a V-cycle and a product, a few SpMV
        # (a ratio of two timings: finite and positive; its size depends on the machine's load, seen at 200 in a
        # loaded CI run, so it is reported by the bench, not bounded here)
        assert math.isfinite(row["cg_iteration_spmv"]) and row["cg_iteration_spmv"] > 0 and row["amg_levels"] >= 2
    for row in res["dambreak"] + res["hydrostatic"]:
        assert row["wall_s"] > 0
        assert all(math.isfinite(v) for k, v in row.items() if k.startswith(("err", "mean", "rms")))
    assert res["stability"] and all(s["status"] == "stable" for s in res["stability"])
    for png in ("work_precision_dambreak.png", "work_precision_hydrostatic.png"):
        assert (tmp_path / png).stat().st_size > 1000
    assert res["variants"] and all(math.isfinite(v["hydrostatic"]["rms_fluctuation"]) for v in res["variants"])
    assert (tmp_path / "variants.png").stat().st_size > 1000
    # the time-step section (coarse smoke lattices): a larger Courant number takes fewer steps for about the same
    # front (the peer case at l0 = 0.05 m to 0.4 s: 0.099 against 0.101 L in 184 and 128 steps)
    lo, hi = res["timestep"]
    assert (lo["cfl"], hi["cfl"]) == (0.2, 0.35) and hi["peer_steps"] < 0.8 * lo["peer_steps"]
    assert abs(hi["peer_front_mae_L"]["mean"] - lo["peer_front_mae_L"]["mean"]) < 0.01
    assert all(math.isfinite(r[k]["mean"]) for r in (lo, hi) for k in ("wp_err_ko_mps", "wp_err_experiment"))
    assert (tmp_path / "timestep.md").read_text().count("\n") == 4
    # the sound-speed section (two impact members, the 40 x 80 front at 20 x 40): the weakly compressible PPE
    # quiets the far-wall impact (measured 0.097 and 0.126 against 0.291 and 0.301 rho g H)
    off, weak = res["sound_speed"]
    assert (off["factor"], weak["factor"]) == (0.0, 4.2)
    assert weak["impact_noise"]["max"] < off["impact_noise"]["min"]
    assert all(math.isfinite(r[k]["mean"]) for r in (off, weak) for k in ("front_20x40", "front_40x80"))
    assert (tmp_path / "sound_speed.md").read_text().count("\n") == 4
    # the output section: the same records, lossless zlib makes the file smaller at every level
    off, *zl = res["output"]
    assert off["setting"] == "off" and len(zl) == 3
    assert all(z["size_mb"] < off["size_mb"] and z["write_ms_per_record"] > 0 for z in zl)


@pytest.mark.smoke
def test_bench_only_merges_sections_and_rejects_unknown(tmp_path):
    """--only runs the named sections and keeps the other sections of an existing results.json."""
    (tmp_path / "results.json").write_text(json.dumps({"throughput": [], "marker": 1}))
    r = mpsflood("bench", "--smoke", "--only", "stability", "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["marker"] == 1 and res["stability"] and "dambreak" not in res
    bad = mpsflood("bench", "--only", "speed", "-o", str(tmp_path))
    assert bad.returncode == 2 and "speed" in bad.stderr and "allowed" in bad.stderr


@pytest.mark.smoke
@pytest.mark.long
def test_bench_paper_cases_runs_only_when_named_and_counts_outcomes(tmp_path):
    """`--only paper_cases` (smoke: one sg05 member per pressure setting, to 0.5 s): every member completes and
    none shows an outcome yet, as it must: the nearest timber starts 8.7 m upstream of the deck and at the
    flow's 3.6 m/s needs 2.4 s to reach it, so no jam, no block, no timber on the deck or past it. The section
    is left out of --smoke without --only (its full run takes about 35 minutes)."""
    r = mpsflood("bench", "--smoke", "--only", "paper_cases", "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads((tmp_path / "results.json").read_text())["paper_cases"]
    from mpsflood.bench import ONLY, SECTIONS
    from mpsflood.bench.paper_cases import SETTINGS

    assert [row["setting"] for row in rows] == [label for label, _ in SETTINGS]
    for row in rows:
        assert row["case"] == "sg05" and row["completed"] == row["members"] == 1
        assert row["paper"] == row["jam"] == row["blocked"] == row["through"] == 0
        assert row["onto_deck"] == [0, 0, 0, 0]
    assert (tmp_path / "paper_cases.md").read_text().count("\n") == 2 + len(SETTINGS)
    assert "paper_cases" in SECTIONS and "paper_cases" in ONLY


def test_every_module_section_has_the_contract_the_suite_calls():
    """Each section with an API of its own (bench.ENSEMBLE_SECTIONS) is reachable by its name and has the
    TITLE, section(smoke) and markdown(rows) that run_bench calls (throughput3d was listed but not reachable)."""
    import inspect

    from mpsflood.bench import ENSEMBLE_SECTIONS, SECTIONS, section_api

    for name in ENSEMBLE_SECTIONS:
        assert name in SECTIONS
        mod = section_api(name)
        assert isinstance(mod.TITLE, str) and mod.TITLE
        assert "smoke" in inspect.signature(mod.section).parameters
        assert len(inspect.signature(mod.markdown).parameters) == 1


def test_work_precision3d_rule_takes_a_setting_only_where_every_case_accepts_it():
    """The 3-D work-precision rule (mpsflood.bench.work_precision3d): a setting is within the acceptance where the
    still tank's mean is within 1 % and RMS within 2 %, the approach flow's depth and U within 3 %, and SPHERIC's
    H2 and H4 errors within 1.1 times the shipped config's with P1's first time within 0.03 s; a setting that
    fails one case fails for all (one set of time-step defaults), and a failed run fails its setting."""
    from mpsflood.bench.work_precision import accepted

    sph = {"case": "spheric", "status": "ok", "P1_first_1kPa_ref": 0.393}
    rows = [{**sph, "overrides": [], "H2_mae": 0.020, "H4_mae": 0.030, "P1_first_1kPa": 0.41},
            {**sph, "overrides": ["time.cfl=0.3"], "H2_mae": 0.021, "H4_mae": 0.032, "P1_first_1kPa": 0.42},
            {**sph, "overrides": ["time.cfl=0.4"], "H2_mae": 0.023, "H4_mae": 0.030, "P1_first_1kPa": 0.41},
            {**sph, "overrides": ["time.dt_max=0.004"], "H2_mae": 0.02, "H4_mae": 0.03, "P1_first_1kPa": 0.42},
            {"case": "channel", "status": "ok", "overrides": ["time.cfl=0.3"], "depth_error": 0.01, "u_error": 0.02},
            {"case": "channel", "status": "failed (blowup)", "overrides": ["time.cfl=0.5"]},
            {"case": "tank", "status": "ok", "overrides": ["time.dt_max=0.002"], "mean": -0.009, "rms": 0.019},
            {"case": "tank", "status": "ok", "overrides": ["time.dt_max=0.004"], "mean": -0.011, "rms": 0.019}]
    verdict = accepted(rows)
    assert verdict == {"as shipped": True, "time.cfl=0.3": True, "time.cfl=0.4": False,
                       "time.dt_max=0.004": False, "time.cfl=0.5": False, "time.dt_max=0.002": True}
    assert [r["accepted"] for r in rows] == [True, True, False, True, True, False, True, False]


@pytest.mark.smoke
@pytest.mark.long
def test_bench_work_precision3d_smoke_holds_the_still_tank_and_the_uniform_flow(tmp_path):
    """`--only work_precision3d --smoke` (coarse, short; about a minute): the 3-D still tank as shipped at l0 0.04 m
    keeps its bottom pressure's mean within 1 % of rho g H over 1-1.5 s, and the 3-D approach flow at l0 0.2 m,
    as shipped and at CFL 0.3, keeps its depth over x = 4-12 m within 3 % of the inflow's 1.0 m and its mean U
    within 3 % of Manning's for that depth over 1-1.5 s; the table has a row per run and the figure is written."""
    r = mpsflood("bench", "--smoke", "--only", "work_precision3d", "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads((tmp_path / "results.json").read_text())["work_precision3d"]
    assert all(row["status"] == "ok" for row in rows), rows
    tank = next(row for row in rows if row["case"] == "tank" and not row["overrides"])
    assert abs(tank["mean"]) < 0.01, tank
    for row in (row for row in rows if row["case"] == "channel"):
        assert row["depth_error"] < 0.03 and row["u_error"] < 0.03, row
        assert 3.3 < row["u_manning_m_s"] < 3.7
    assert (tmp_path / "work_precision3d.md").read_text().count("| spheric |") == 2
    assert (tmp_path / "work_precision3d.png").stat().st_size > 10_000
