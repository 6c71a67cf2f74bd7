"""The config reference: generated from config.SCHEMA, complete, and the committed docs page up to date."""

from click.testing import CliRunner

from mpsflood import keys
from mpsflood.cli import main
from mpsflood.config import SCHEMA, Field

from .helpers import ROOT

PAGE = ROOT / "docs" / "reference" / "config.md"


def _schema_keys(schema, prefix=""):
    """Every key of the schema, walked here independently of mpsflood.keys (arrays of tables as table[i].key)."""
    out = []
    for k, spec in schema.items():
        if isinstance(spec, Field):
            out.append(f"{prefix}{k}")
        elif isinstance(spec, dict):
            out += _schema_keys(spec, f"{prefix}{k}.")
        else:
            out += _schema_keys(spec[0], f"{prefix}{k}[i].")
    return out


def test_the_docs_page_is_the_generated_reference():
    """Fails when a key was added, removed or changed without regenerating the page: run `make docs-ref`."""
    assert PAGE.read_text() == keys.markdown(), "docs/reference/config.md is stale: run `make docs-ref`"


def test_every_schema_key_is_in_the_reference_with_its_default_and_range():
    page = PAGE.read_text()
    rows = {line.split("|")[1].strip().strip("`"): line for line in page.splitlines() if line.startswith("| `")}
    names = _schema_keys(SCHEMA)
    assert len(names) > 100 and sorted(rows) == sorted(names)
    assert "| `time.cfl` | number |  | `0.2` | [0.01, 0.5] |" in rows["time.cfl"]
    assert "| `scene.timbers[i].specific_gravity` | number |  | `0.7` | [0.05, 2] |" in rows[
        "scene.timbers[i].specific_gravity"]
    assert "| m | `0.01` | (1e-5, 10] |" in rows["particles.l0"]


def test_keys_command_selects_by_prefix_and_refuses_an_unknown_one():
    r = CliRunner().invoke(main, ["keys", "pressure"])
    assert r.exit_code == 0
    listed = [line.split(" = ")[0] for line in r.output.splitlines() if not line.startswith(" ")]
    assert listed == [k for k in _schema_keys(SCHEMA) if k.startswith("pressure.")]
    one = CliRunner().invoke(main, ["keys", "time.cfl"])
    assert one.output.splitlines()[0] == "time.cfl = 0.2  (number; allowed [0.01, 0.5]; 2-D, 3-D)"
    bad = CliRunner().invoke(main, ["keys", "presure"])
    assert bad.exit_code == 2 and "no config key starts with 'presure'" in bad.output and "pressure" in bad.output
    assert "did you mean pressure?" in bad.output
    # the --set form (table.2.key) and an error message's (table[2].key) name the same key as table[i].key
    for given in ("scene.bridge.piers.2.width", "scene.bridge.piers[2].width", "scene.bridge.piers[i].width"):
        r = CliRunner().invoke(main, ["keys", given])
        assert r.exit_code == 0 and r.output.startswith("scene.bridge.piers[i].width = 0.2"), (given, r.output)


def test_the_reference_says_in_which_dimensions_each_key_applies():
    """Every key has a dimensions entry; the keys the reference calls one-dimension-only are refused, naming the
    key, in the other dimension (a sample of each kind)."""
    import pytest

    from mpsflood import config

    for k in keys.walk():
        assert keys.dimensions(k.dotted).startswith(("2-D", "3-D")), k.dotted
    assert keys.dimensions("scene.solids").startswith("2-D, 3-D (") and keys.dimensions("scene.solids.z") == "3-D"
    assert keys.dimensions("scene.bridge.piers.z") == "3-D"
    assert keys.dimensions("pressure.source") == "2-D, 3-D"
    assert "| dimensions |" in keys.markdown()
    from .helpers import CONFIGS

    assert keys.dimensions("shifting.scheme") == keys.dimensions("stabilization.ds") == "2-D, 3-D"
    for cfg_name, overrides, key in (("hydrostatic.toml", ["scene.timber_supply.times=[0.5]",
                                                           "scene.timber_supply.yaw=[0.1, 0.2]"],
                                      "scene.timber_supply.yaw"),
                                     ("hydrostatic.toml", ["scene.friction.side_walls=true"],
                                      "scene.friction.side_walls")):
        with pytest.raises(config.ConfigError) as e:
            config.load(CONFIGS / cfg_name, overrides)
        assert e.value.key == key


def test_every_3d_only_key_given_in_2d_is_refused_naming_it_and_3d_defaults_its_removal():
    """A key the reference calls 3-D only, given in a 2-D config with a value other than its default, is refused
    naming it (the leaf, also inside an array of tables), so that a key that does nothing never looks as if it
    did; a 3-D channel written without scene.outflow.removal gets 'past_weir', its only value (the default 'tank_end' is
    2-D's), so it builds as written."""
    import pytest

    from mpsflood import config

    from .helpers import CONFIGS

    for over, key in ((["scene.tank3d.span=1.5"], "scene.tank3d.span"),
                      (["scene.friction.eddy_coefficient=0.1"], "scene.friction.eddy_coefficient"),
                      (["scene.solids=[{name='a', polygon=[[30, 0], [31, 0], [31, 0.5]], scale=2.0}]"],
                       "scene.solids[1].scale")):
        with pytest.raises(config.ConfigError) as e:
            config.load(CONFIGS / "sg07.toml", over)
        assert e.value.key == key and "scene.dimension = 2" in str(e.value), str(e.value)
    # a 3-D key at its default, or an empty list of 3-D tables, does nothing in 2-D either: accepted
    for over in (["scene.friction.side_walls=false"], ["scene.boxes=[]"], ["scene.bridge.piers=[]"],
                 ["scene.inflow.lateral_profile='uniform'"], ["scene.tank3d.span=1.0"]):
        config.load(CONFIGS / "sg07.toml", over)
    text = (CONFIGS / "channel_3d.toml").read_text()
    assert 'removal = "past_weir"' in text
    bare = config.loads(text.replace('removal = "past_weir"', ""), source="c3.toml")
    assert bare.scene.outflow.removal == "past_weir"
    two = "\n".join(line for line in (CONFIGS / "sg07.toml").read_text().splitlines()
                    if not line.startswith("removal"))
    assert config.loads(two, source="sg07b.toml").scene.outflow.removal == "tank_end"
    with pytest.raises(config.ConfigError) as e:
        config.loads(text.replace('removal = "past_weir"', 'removal = "tank_end"'), source="c3.toml")
    assert e.value.key == "scene.outflow.removal"
