"""Gravity as magnitude + slope (bed-aligned frame) or as a vector."""

import math

import pytest

from mpsflood import config
from mpsflood.physics.step import Model
from mpsflood.scene import build, gravity_vector

from .helpers import CONFIGS


def test_slope_tilts_gravity_into_the_bed_frame():
    """mps_methods.md section 5: slope 1/30 (1.909 deg) gives g_x = 0.3265, g_y = -9.7945 m/s^2 (with g = 9.8)."""
    gx, gy = gravity_vector(9.8, 1 / 30)
    assert abs(gx - 0.3265) < 1e-4 and abs(gy + 9.7945) < 1e-4
    assert abs(math.hypot(gx, gy) - 9.8) < 1e-12


def test_gravity_vector_overrides_g_and_slope():
    cfg = config.load(CONFIGS / "hydrostatic.toml", ["physics.gravity=[0.5, -9.0]", "physics.slope=0.1"])
    assert Model(cfg, build(cfg)).g == (0.5, -9.0)


@pytest.mark.parametrize("bad", ["[1.0]", "[1, 2, 3]", "['a', 1]", "[1e9, 0]", "5", "[true, 1]"])
def test_bad_gravity_vector_names_the_key(bad):
    with pytest.raises(config.ConfigError) as e:
        config.load(CONFIGS / "hydrostatic.toml", [f"physics.gravity={bad}"])
    assert e.value.key == "physics.gravity"


def test_a_3d_scene_takes_gravity_as_a_three_vector_and_refuses_two_components():
    """In 3-D physics.gravity is [g_x, g_y, g_z] (z across): the model's g is the vector given; two components are
    refused naming the key and what 3-D allows, as three are in 2-D."""
    cfg = config.load(CONFIGS / "hydrostatic_3d.toml", ["physics.gravity=[0.3, -9.0, 0.2]"])
    assert Model(cfg, build(cfg)).g == (0.3, -9.0, 0.2)
    with pytest.raises(config.ConfigError) as e:
        config.load(CONFIGS / "hydrostatic_3d.toml", ["physics.gravity=[0.3, -9.0]"])
    assert e.value.key == "physics.gravity" and "[g_x, g_y, g_z]" in str(e.value)
    default = config.load(CONFIGS / "hydrostatic_3d.toml", ["physics.slope=0.1"])
    gx, gy = gravity_vector(default.physics.g, 0.1)
    assert Model(default, build(default)).g == (gx, gy, 0.0)
