"""Every spacing that `mpsflood check` accepts runs (issue 39, item 2): the shipped 3-D configs at spacings that
are no whole fraction of their widths, lengths and depths.

Before: pier_jam_3d at l0 = 0.13 or 0.11 m (its 3 m channel 23.1 and 27.3 l0 wide) blew up at the first step with
particles through a wall: the soluble wall's block was laid on the water's lattice up to the lattice column past
the side wall's face, on the wall's own points, and two particles at one place give the PPE a weight re/r - 1 of
1e15. The scene test is geometric and exact: no two particles nearer than half a spacing (a timber laid over the
water's lattice comes to 0.5 l0 of it; every other pair is on one lattice, l0 apart)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.scene import build

from .helpers import CONFIGS

# (config, spacings, m): each spacing no whole fraction of the config's widths, lengths and depths
SWEEP = [("pier_jam_3d", (0.13, 0.11)), ("channel_3d", (0.13, 0.11)), ("sg07_3d", (0.13, 0.11)),
         ("hydrostatic_3d", (0.023, 0.027)), ("archimedes_3d", (0.023, 0.027)), ("spheric_test2", (0.045, 0.037))]


@pytest.mark.parametrize(("name", "l0"), [(n, s) for n, ss in SWEEP for s in ss])
def test_no_two_particles_of_a_3d_scene_share_a_place_at_any_spacing(name, l0):
    cfg = config.load(CONFIGS / f"{name}.toml", [f"particles.l0={l0}"])
    sc = build(cfg)
    d, _ = cKDTree(sc.pos).query(sc.pos, k=2)
    assert d[:, 1].min() >= 0.5 * l0 - 1e-9, (name, l0, d[:, 1].min() / l0)


@pytest.mark.long
@pytest.mark.parametrize("l0", [0.13, 0.11])
def test_pier_jam_3d_runs_its_first_steps_at_a_spacing_that_did_not_divide_its_width(l0, tmp_path):
    """The first 0.01 s (about ten steps) complete, each with a converged pressure solve (before: 'particles through
    a wall' at the first step, positions of 1e7 m). About 30 s each on one core."""
    from mpsflood.runner import run_to_file

    cfg = config.load(CONFIGS / "pier_jam_3d.toml", [f"particles.l0={l0}", "time.end=0.01",
                                                       "time.output_interval=0.01", "output.particles=false"])
    res = run_to_file(cfg, tmp_path / "r.nc")
    assert res.status == "completed", res.messages
    import netCDF4

    with netCDF4.Dataset(tmp_path / "r.nc") as ds:
        assert float(ds["time"][-1]) == pytest.approx(0.01)
        assert np.all(np.asarray(ds["ppe_iterations"][:]) >= 0)


def test_check_warns_where_the_spacing_does_not_divide_a_channels_depth():
    """The 3-D channel's water is laid in ceil(h / l0) whole layers (scene.common3d.lattice): at l0 = 0.133 m the
    1.0 m stream of fragility_piers_3d is 8 layers, 1.064 m deep (the run's upstream gauge read 1.064 m at t = 0,
    and its peak backwater 0.15 m above the 0.125 m run's). `check` says so, with the spacings that lay it exactly,
    and says nothing at 0.125 m (8 layers, 1.000 m); the scene's water is as deep as the warning says. The 2-D
    channel too (sg07 at 0.075 m: 14 layers, 1.05 m; none at its 0.1 m)."""
    from click.testing import CliRunner

    from mpsflood.cli import main

    r = CliRunner().invoke(main, ["check", str(CONFIGS / "fragility_piers_3d.toml"), "--set", "particles.l0=0.133"])
    assert r.exit_code == 0, r.output
    assert "8 whole layers, 1.064 m deep (+6.4 %)" in r.output and "0.1429, 0.125 m lays it exactly" in r.output
    cfg = config.load(CONFIGS / "fragility_piers_3d.toml", ["particles.l0=0.133"])
    sc = build(cfg)
    top = sc.pos[sc.kind == K.FLUID, 1].max() + 0.5 * 0.133
    assert top == pytest.approx(8 * 0.133, abs=1e-9)
    r = CliRunner().invoke(main, ["check", str(CONFIGS / "fragility_piers_3d.toml")])
    assert r.exit_code == 0 and "whole layers" not in r.output
    # the 2-D channel lays its water the same way: sg07 at l0 = 0.075 m is 14 layers, 1.05 m (+5 %)
    r = CliRunner().invoke(main, ["check", str(CONFIGS / "sg07.toml"), "--set", "particles.l0=0.075"])
    assert r.exit_code == 0 and "14 whole layers, 1.05 m deep (+5.0 %)" in r.output, r.output
    sc = build(config.load(CONFIGS / "sg07.toml", ["particles.l0=0.075"]))
    fluid = sc.pos[sc.kind == K.FLUID]
    upstream = fluid[fluid[:, 0] < 5.0, 1]  # the approach, clear of the deck and the tank
    assert upstream.max() + 0.5 * 0.075 == pytest.approx(14 * 0.075, abs=1e-9)
    r = CliRunner().invoke(main, ["check", str(CONFIGS / "sg07.toml")])
    assert r.exit_code == 0 and "whole layers" not in r.output
