"""The weakly compressible PPE (`pressure.sound_speed`, issue 15): at rest the fluid is compressed by p / (rho c^2)
and still carries its weight; at the dam-break impact it damps the pressure oscillation. Each test asserts a
physical result with a stated tolerance."""

import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.bench.common import dambreak_impact_point

from .helpers import CONFIGS, run


def _bottom_error(sim):
    """The bottom fluid row's mean pressure against rho g (H - y), as a relative error."""
    m, c = sim.model, sim.cfg
    bot = (m.kind == K.FLUID) & (m.pos[:, 1] < m.l0)
    ref = c.physics.rho * c.physics.g * (c.scene.tank.fluid_height - m.pos[bot, 1])
    return np.mean(m.p[bot] / ref) - 1.0


def test_sound_speed_compresses_still_water_by_p_over_rho_c2():
    """The still tank (20 x 40, H = 0.8 m) with `sound_speed_factor = 4` (c = 4 sqrt(2 g H) = 15.8 m/s) over 1-2 s:
    the interior fluid particles' number-density excess (n* - n0) / n0 is p / (rho c^2) within 5 % (the
    equilibrium of the PPE row: the source's w (n* - n0) / n0 balances the diagonal's w p / (rho c^2); measured
    1.7 % against 1.7 %, ratio 1.002 at c = 16 m/s), and the bottom row still carries the column's weight: its
    mean pressure is within 2 % of rho g (H - y) (measured -0.56 %; -0.89 % incompressible)."""
    excess, expected, bottom = [], [], []

    def rec(sim):
        m = sim.model
        if m.t <= 1.0:
            return
        f = m.kind == K.FLUID
        x, y = m.pos[:, 0], m.pos[:, 1]
        inner = f & ~m.surface & (x > 4 * m.l0) & (x < 0.4 - 4 * m.l0) & (y > 4 * m.l0) & (y < 0.6)
        excess.append(np.mean(m.n_star[inner] / m.n0 - 1.0))
        expected.append(np.mean(m.p[inner]) / (sim.cfg.physics.rho * m.sound_speed ** 2))
        bottom.append(_bottom_error(sim))

    sim, _ = run("hydrostatic.toml", "time.end=2.0", "time.output_interval=0.02", "pressure.sound_speed_factor=4",
                 on_record=rec)
    assert abs(sim.model.sound_speed - 4 * np.sqrt(2 * 9.81 * 0.8)) < 1e-9
    ratio = np.mean(excess) / np.mean(expected)
    assert np.mean(expected) > 0.01  # a compression worth measuring (about 1.5 % at mid-depth)
    assert abs(ratio - 1.0) < 0.05
    assert abs(np.mean(bottom)) < 0.02


def test_sound_speed_halves_the_dambreak_impact_noise():
    """The dam break (20 x 40) with the far-wall pressure probe of the bench: with c = 10 m/s (4.2 sqrt(2 g H),
    H = 0.292 m) the impact-pressure noise is at most half of the incompressible scheme's 0.27 rho g H (the issue's
    figure; its ensemble over time.dt_max is 0.29-0.48), measured 0.116, and 0.12-0.14 over dt_max 2, 1.5, 0.8,
    0.6 ms; the impact still arrives as a peak above 1.5 rho g H (measured 2.1) and the front keeps within 1 % of
    Koshizuka & Oka's MPS curve (measured 0.48 %)."""
    r = dambreak_impact_point(["pressure.sound_speed=10"])
    assert r["impact_noise"] < 0.135
    assert r["impact_peak"] > 1.5
    assert r["err_ko_mps"] < 0.01


@pytest.mark.parametrize("source", ["hs", "hs_ecs"])
def test_sound_speed_refuses_a_source_without_a_density_term(source):
    with pytest.raises(config.ConfigError) as e:
        config.load(CONFIGS / "dambreak.toml", ["pressure.sound_speed=10", f"pressure.source={source}"])
    assert "pressure.sound_speed" in str(e.value) and "standard" in str(e.value)


def test_check_reports_the_sound_speed_and_the_compression():
    """`mpsflood check` names the sound speed a factor gives (4.2 sqrt(2 g 0.292 m) = 10.05 m/s) and the still
    column's bottom compression g H / c^2 (2.8 %)."""
    from .test_cli import mpsflood

    r = mpsflood("check", str(CONFIGS / "dambreak.toml"), "--set", "pressure.sound_speed_factor=4.2")
    assert r.returncode == 0, r.stderr
    assert "c = 10.05 m/s" in r.stdout and "compressed by 2.8 %" in r.stdout


def _column_top(m):
    """Median over the l0-wide columns of the highest fluid particle centre (m)."""
    f = m.kind == K.FLUID
    col = np.floor(m.pos[f, 0] / m.l0).astype(np.int64)
    y = m.pos[f, 1]
    return float(np.median([y[col == c].max() for c in np.unique(col)]))


@pytest.mark.parametrize("reference", ["surface", "mean"])
def test_compression_reference_sets_where_the_still_surface_settles(reference):
    """The still tank (H = 0.8 m, l0 = 0.02 m) with c = 4 sqrt(2 g H), mean over 1-2 s. 'surface' (fluid at its
    lattice density where p = 0): the column is compressed by p / (rho c^2), its mean strain g H / (2 c^2) =
    1 / (4 * 4^2), so the surface drops by H / 64 = 12.5 mm (0.62 l0): measured 13.0 mm, tolerance 30 %. 'mean' (at
    rho g H / 2): the bottom half is compressed and the top half expanded by as much, the volume is kept and the
    surface stays within 0.15 l0 of where it was placed (measured 0.6 mm lower). In both the bottom row carries
    the column's weight within 2 % (measured -0.17 % and +0.37 %: the pressure is set by the load above, not by
    the reference)."""
    tops, bottom = [], []

    def rec(sim):
        m = sim.model
        if m.t <= 1.0:
            return
        tops.append(_column_top(m))
        bottom.append(_bottom_error(sim))

    sim, _ = run("hydrostatic.toml", "time.end=2.0", "time.output_interval=0.02", "pressure.sound_speed_factor=4",
                 f"pressure.compression_reference={reference}", on_record=rec)
    m = sim.model
    h, l0 = sim.cfg.scene.tank.fluid_height, m.l0
    drop = (h - 0.5 * l0) - np.mean(tops)  # the lattice's top row sits at H - l0 / 2
    if reference == "surface":
        assert m.p_ref == 0.0
        assert abs(drop / (h / 64.0) - 1.0) < 0.3
    else:
        assert abs(m.p_ref - 0.5 * sim.cfg.physics.rho * sim.cfg.physics.g * h) < 1e-9
        assert abs(drop) < 0.15 * l0
    assert abs(np.mean(bottom)) < 0.02


def test_check_reports_the_mean_reference():
    """With `compression_reference = 'mean'`, `mpsflood check` says the still column is compressed by g H / (2 c^2)
    (1.4 % at factor 4.2) at the bottom and expanded by as much at the surface."""
    from .test_cli import mpsflood

    r = mpsflood("check", str(CONFIGS / "dambreak.toml"), "--set", "pressure.sound_speed_factor=4.2", "--set",
                 "pressure.compression_reference=mean")
    assert r.returncode == 0, r.stderr
    assert "compressed by 1.4 % at its bottom and expanded by as much" in r.stdout


@pytest.mark.parametrize("key, value", [("sound_speed_factor", "1e-300"), ("sound_speed_factor", "0.5"),
                                        ("sound_speed", "1e-300"), ("sound_speed", "1.5")])
def test_a_sound_speed_below_sqrt_2gh_is_refused_naming_the_key(key, value):
    """A sound speed below sqrt(2 g H) (1.98 m/s for the 0.2 m deep 3-D tank) would compress the water by over
    half, and 1e-300 (found by the fuzz) divided by zero in the PPE's diagonal: refused, naming the key; 0 (off)
    and the config's factor 4 are accepted."""
    from mpsflood.config import ConfigError

    with pytest.raises(ConfigError) as e:
        config.load(CONFIGS / "hydrostatic_3d.toml", [f"pressure.{key}={value}"])
    assert e.value.key == f"pressure.{key}"
    config.load(CONFIGS / "hydrostatic_3d.toml", [f"pressure.{key}=0"])
    assert config.load(CONFIGS / "hydrostatic_3d.toml").pressure.sound_speed_factor == 4.0
