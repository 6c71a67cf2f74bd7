"""The weakly compressible PPE (`pressure.sound_speed`, issue 15): at rest the fluid is compressed by p / (rho c^2)
and still carries its weight; at the dam-break impact it damps the pressure oscillation. Each test asserts a
physical result with a stated tolerance."""

import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.bench import dambreak_impact_point

from .helpers import CONFIGS, run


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
        bot = f & (y < m.l0)
        ref = sim.cfg.physics.rho * sim.cfg.physics.g * (sim.cfg.scene.tank.fluid_height - y[bot])
        bottom.append(np.mean(m.p[bot] / ref) - 1.0)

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
