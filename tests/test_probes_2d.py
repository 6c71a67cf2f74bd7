"""Probes in 2-D (issue 37: every key in both dimensions): a pressure point and the gauges of
``[[output.probes]]`` on the 2-D still tank against hydrostatics, the file's series and a resumed run's."""

from __future__ import annotations

import numpy as np
import pytest

from mpsflood import config
from mpsflood.config import ConfigError

from .helpers import CONFIGS

# the still tank (0.4 m wide, water 0.8 m deep, l0 = 0.02 m): a point 0.4 m deep in the middle and three gauges
# on the lattice column at x = 0.21 m
PROBES = [
    "output.probes=[{name = 'p_mid', x = 0.2, y = 0.4}, {name = 'column', type = 'gauge', x = 0.21}, "
    "{name = 'fraction', type = 'gauge', x = 0.21, method = 'fraction'}, "
    "{name = 'volume', type = 'gauge', x = 0.21, method = 'volume'}]",
    "output.probe_interval=0.01",
]


def test_a_2d_probe_is_checked_as_a_3d_one():
    """x and y for a point, x for a gauge; z is refused in 2-D, and a point outside the tank, naming the key."""
    cfg = config.load(CONFIGS / "hydrostatic.toml", PROBES)
    assert [p.name for p in cfg.output.probes] == ["p_mid", "column", "fraction", "volume"]
    for bad, key in (("output.probes=[{name = 'a', x = 0.2, y = 0.4, z = 0.1}]", "output.probes[1].z"),
                     ("output.probes=[{name = 'a', x = 0.2}]", "output.probes[1].y"),
                     ("output.probes=[{name = 'a', x = 0.9, y = 0.4}]", "output.probes[1].x")):
        with pytest.raises(ConfigError) as e:
            config.load(CONFIGS / "hydrostatic.toml", [bad])
        assert e.value.key == key, (bad, str(e.value))


def test_2d_probes_read_the_still_tank_and_a_resumed_run_writes_the_same_series(tmp_path):
    """Over 0.3 s of still water: the point reads rho g (y_s - y) with y_s = H - l0/2 the top row's centres (p = 0
    there), the samples' mean within 1.5 % and each sample within 5 % (the default scheme's pressure noise in the
    still tank: samples 3,747-3,934 Pa against 3,826 Pa); the column and fraction gauges read H within 0.5 l0 and the
    volume gauge (the area within 1.5 l0 of the line over its 3 l0) within 2 %. A run stopped at 0.2 s and resumed to
    0.3 s writes the probe series of the uninterrupted run, bit for bit."""
    import netCDF4

    from mpsflood.output.probes import read_probes

    from .test_cli import mpsflood

    base = [str(CONFIGS / "hydrostatic.toml"), "--no-progress", "--set", "time.output_interval=0.05",
            "--set", "output.checkpoint_every=1", "--set", "output.particles=false"]
    base += [a for o in PROBES for a in ("--set", o)]
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    for out, end in ((full, 0.3), (part, 0.2)):
        r = mpsflood("run", *base, "--set", f"time.end={end}", "-o", str(out))
        assert r.returncode == 0, r.stderr
    r = mpsflood("run", *base, "--set", "time.end=0.3", "--resume", str(part))
    assert r.returncode == 0, r.stderr
    a, b = read_probes(full), read_probes(part)
    assert set(a) == {"time", "p_mid", "column", "fraction", "volume"}
    np.testing.assert_allclose(a["time"], np.arange(len(a["time"])) * 0.01, atol=1e-9)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    cfg = config.load(CONFIGS / "hydrostatic.toml")
    H, l0, rg = cfg.scene.tank.fluid_height, cfg.particles.l0, cfg.physics.rho * cfg.physics.g
    later = a["time"] > 0.05
    ref = rg * (H - 0.5 * l0 - 0.4)
    assert abs(a["p_mid"][later].mean() / ref - 1) < 0.015
    np.testing.assert_allclose(a["p_mid"][later], ref, rtol=0.05)
    for g in ("column", "fraction"):
        assert np.abs(a[g][later] - H).max() < 0.5 * l0, (g, a[g][later])
    np.testing.assert_allclose(a["volume"][later], H, rtol=0.02)
    with netCDF4.Dataset(full) as ds:
        assert ds["probe_p_mid"].units == "Pa" and list(ds["probe_p_mid"].point) == [0.2, 0.4]
        assert list(ds["probe"][:]) == ["p_mid", "column", "fraction", "volume"]  # the probe dimension's names
        assert ds["probe_column"].units == "m" and np.atleast_1d(ds["probe_column"].line).tolist() == [0.21]
