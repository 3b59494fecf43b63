from pathlib import Path

import pytest
import yaml

from wing_env.config import ConfigError, WingConfig, apply_overrides, load_config
from wing_env.config_core import MAX_YAML_BYTES, load_yaml

ROOT = Path(__file__).resolve().parents[1]


def test_paper_yaml_equals_defaults():
    assert load_config(ROOT / "configs/wings/paper.yaml") == WingConfig()
    assert load_config(None) == WingConfig()


def test_goland_yaml_loads_beam_route():
    cfg = load_config(ROOT / "configs/wings/goland.yaml")
    assert cfg.beam is not None and cfg.aero.theory == "incompressible"
    assert cfg.wing.semispan == pytest.approx(6.096)


def test_overrides_are_typed_and_validated():
    cfg = apply_overrides(WingConfig(), ["wing.aspect_ratio=7", "structure.model=FW+TS"])
    assert cfg.wing.aspect_ratio == 7.0 and cfg.structure.model == "FW+TS"
    assert WingConfig().wing.aspect_ratio == 6.0  # base untouched


@pytest.mark.parametrize(
    "override, key",
    [
        ("wing.wall_thickness=-0.01", "wing.wall_thickness"),
        ("wing.ply_angle_deg=200", "wing.ply_angle_deg"),
        ("wing.ply_angle_deg=-181", "wing.ply_angle_deg"),
        ("flight.mach_normal=1.0", "flight.mach_normal"),
        ("structure.model=WR+XX", "structure.model"),
        ("wing.span=3", "wing.span"),
        ("boom.r=3", "boom.r"),
        ("gust.duration=-1", "gust.duration"),
        ("structure.n_modes=30", "structure.n_modes"),
        ("material.nu12=5", "material.nu12"),
        ("control.span_end=0.2", "control.span_end"),
    ],
)
def test_bad_values_name_the_key(override, key):
    with pytest.raises(ConfigError) as exc:
        apply_overrides(WingConfig(), [override])
    msg = str(exc.value)
    assert key in msg
    assert "\n" not in msg


def test_out_of_range_message_states_range():
    with pytest.raises(ConfigError, match=r"allowed: >= 1e-05 and <= 10"):
        apply_overrides(WingConfig(), ["wing.wall_thickness=-0.01"])
    with pytest.raises(ConfigError, match=r"allowed: > 0"):
        apply_overrides(WingConfig(), ["wing.chord=-0.01"])


def test_bad_files(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("wing: [1, 2\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_config(p)
    p.write_text(yaml.safe_dump({"wing": {"chord": "wide"}}))
    with pytest.raises(ConfigError, match="wing.chord"):
        load_config(p)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.yaml")
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_config(p)


def test_degrees_converted_once():
    cfg = apply_overrides(WingConfig(), ["wing.ply_angle_deg=90", "wing.sweep_deg=-30"])
    assert cfg.wing.ply_angle_rad == pytest.approx(1.5707963267948966)
    assert cfg.wing.sweep_rad == pytest.approx(-0.5235987755982988)


# --------------------------------------------------------------------------- strict reader


@pytest.mark.parametrize(
    "text, message",
    [
        ("wing:\n  chord: 0.7\n  chord: 0.8\n", "line 3: duplicate key 'chord'"),
        ("wing: " + "[" * 100 + "]" * 100 + "\n", "nesting deeper than 12 levels"),
        ("wing: " + "{a: " * 50 + "1" + "}" * 50 + "\n", "nesting deeper than 12 levels"),
        ("a: &x [1, 2]\nb: *x\n", "aliases (*name) are not allowed"),
        ("1: 2\n", "key 1: keys must be strings"),
        ("wing: 5\n", "wing = 5: expected a mapping of keys (a block)"),
        ("wing: [1, 2]\n", "wing = (1, 2): expected a mapping of keys (a block)"),
        ("wing: {aspect_ratio: true}\n", "wing.aspect_ratio = True: expected a number"),
        ("wing: {aspect_ratio: '7'}\n", "wing.aspect_ratio = '7': expected a number"),
        ("wing: {aspect_ratio: 0x10}\n", "wing.aspect_ratio = '0x10': expected a number"),
        ("wing: {aspect_ratio: 1_0}\n", "wing.aspect_ratio = '1_0': expected a number"),
        ("wing: {aspect_ratio: .inf}\n", "wing.aspect_ratio = inf: expected a finite number"),
        ("wing: {n_plies: 6.0}\n", "wing.n_plies = 6.0: expected an integer"),
        ("wing: {n_plies: true}\n", "wing.n_plies = True: expected an integer"),
        ("wing: {section: 5}\n", "wing.section = 5"),
        ("wing: {spam: 1}\n", "wing.spam: unknown key (allowed: aspect_ratio, chord, depth"),
        ("- 1\n", "top level must be a mapping of blocks, got list"),
    ],
)
def test_strict_yaml_and_numbers(tmp_path, text, message):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_yaml_scalars_resolve_as_documented():
    assert load_yaml("[7, -3, 2.5, 1e-3, 1E5, .inf, true, null, ~]") == [
        7,
        -3,
        2.5,
        1e-3,
        1e5,
        float("inf"),
        True,
        None,
        None,
    ]
    assert load_yaml("[0x10, 0o7, 1_000, '1:30', yes, on, '2.5']") == [
        "0x10",
        "0o7",
        "1_000",
        "1:30",
        "yes",
        "on",
        "2.5",
    ]
    assert load_yaml("3e5") == 3e5  # a plain decimal: no tag needed


@pytest.mark.parametrize(
    "text, shown",
    [
        ("!!int abc", "!!int"),
        ("!!float abc", "!!float"),
        ("!!int 7.0", "!!int"),
        ("!!int 0x10", "!!int"),
        ("!!float 3e5", "!!float"),
        ("!!timestamp 2001-12-14", "!!timestamp"),
        ("!!str 5", "!!str"),
        ("!!bool yes", "!!bool"),
        ("!!null ''", "!!null"),
        ("! 5", "!"),
        ("!foo 5", "!foo"),
        ("!<tag:example.com,2000:x> 5", "!<tag:example.com,2000:x>"),
        ("!!python/object:os.system ls", "!!python/object:os.system"),
        ("wing:\n  chord: !!float 0.7\n", "!!float"),
        ("wing: !!map {chord: 0.7}\n", "!!map"),
        ("a: !!seq [1, 2]\n", "!!seq"),
        ("%TAG !e! tag:example.com,2000:\n---\na: !e!x 1\n", "!<tag:example.com,2000:x>"),
    ],
)
def test_yaml_tags_are_refused(text, shown):
    """One rule for explicit tags: refused, with the tag and the line (issue 22, section 4)."""
    with pytest.raises(ConfigError) as exc:
        load_yaml(text, source="c.yaml")
    msg = str(exc.value)
    assert f"YAML tag {shown}" in msg and "not allowed" in msg and "c.yaml" in msg, msg
    assert "line " in msg and "\n" not in msg


def test_shipped_configs_have_no_tags():
    from wing_env.resources import CONFIG_KINDS, config_names, config_text

    for kind in CONFIG_KINDS:
        for name in config_names(kind):
            load_yaml(config_text(kind, name))  # raises on a tag


def test_oversized_special_and_binary_files(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * (MAX_YAML_BYTES + 10) + "\n")
    with pytest.raises(ConfigError, match="larger than"):
        load_config(big)
    with pytest.raises(ConfigError, match="not a regular file"):
        load_config(tmp_path)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(binary)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config("bad\0name.yaml")


@pytest.mark.parametrize(
    "override, message",
    [
        ("wing.aspect_ratio=2.5", None),
        ("wing.aspect_ratio='\"2.5\"'", "wing.aspect_ratio = '2.5': expected a number"),
        ("wing.aspect_ratio='2.5'", "wing.aspect_ratio = '2.5': expected a number"),
        ("structure.n_shape=true", "structure.n_shape = True: expected an integer"),
        ("structure.n_shape=1e1", "structure.n_shape = 10.0: expected an integer"),
        ("wing.aspect_ratio=1e400", "wing.aspect_ratio = inf: expected a finite number"),
        ("wing.aspect_ratio=[", "not a valid value"),
        ("wing.aspect_ratio=*a", "aliases"),
        ("wing.aspect_ratio.x=1", "wing.aspect_ratio is a value, not a block"),
        ("wing..x=1", "key 'wing..x'"),
        ("wing.aspect_ratio", "expected dotted.key=value"),
    ],
)
def test_override_values_are_strict_yaml_scalars(override, message):
    if message is None:
        assert apply_overrides(WingConfig(), [override.replace("'", "")]).wing.aspect_ratio == 2.5
        return
    with pytest.raises(ConfigError) as exc:
        apply_overrides(WingConfig(), [override.replace("'\"2.5\"'", '"2.5"')])
    assert message in str(exc.value)


def test_numpy_scalars_are_plain_numbers():
    import numpy as np

    cfg = WingConfig().with_updates(
        {"structure.n_shape": np.int64(8), "wing.sweep_deg": np.float64(5)}
    )
    assert cfg.structure.n_shape == 8 and type(cfg.structure.n_shape) is int
    with pytest.raises(ConfigError, match="expected an integer"):
        WingConfig().with_updates({"structure.n_shape": np.bool_(True)})


def test_wing_and_scenario_share_one_core():
    from wing_env import config_core
    from wing_env.envs import scenario

    assert issubclass(WingConfig, config_core.Block)
    assert issubclass(scenario.ScenarioConfig, config_core.Block)
    assert ConfigError is config_core.ConfigError and issubclass(ConfigError, ValueError)


#: sha256 of the canonical JSON dumps (agents.benchmark.provenance.config_hash) of the paper's
#: wing and the v1 scenarios, as recorded in results/standard-v1/results.json
#: (metadata.config_sha256) before flight altitudes and discrete gusts existed: their
#: configurations, hence their plants and event streams, are unchanged.
V1_CONFIG_SHA256 = {
    "wing": "4d317e4f6f1158ca24c246f26d8eb8ea2018528417165ac8394964c8d9dbe6f5",
    "gust": "a9b1aaa39a4afa12f8f9c9ec4be554924257775917678df59d356169dcc0a82e",
    "mach-random": "e3e47774cdd3c49d47a4975d5424af68209e3467798e9b14851745aa9af96a81",
    "servo": "283b376c15cb9aabe5f51bfc1f9237b995e35978ba478c3e3a6a7e5a845dc1d3",
    "flutter": "799ea3dd2dce4c0a8019678d8772ff04a0485cde00d2e7bb65eb1945404479b3",
    "saturated": "42f2bb2619639782d54eeafeab9f069712aa1f171159ee6ad26357364d407b16",
}


def test_paper_wing_and_v1_scenarios_dump_as_before_flight_altitudes():
    from agents.benchmark.provenance import config_hash
    from wing_env.envs.scenario import load_scenario

    assert config_hash(WingConfig().model_dump(mode="json")) == V1_CONFIG_SHA256["wing"]
    for name, digest in V1_CONFIG_SHA256.items():
        if name != "wing":
            assert config_hash(load_scenario(name).model_dump(mode="json")) == digest, name


@pytest.mark.parametrize("n", [3, 60])
def test_many_unknown_keys_are_one_bounded_line(n):
    """Unknown keys of one block share one list of the allowed keys (issue 22: 418 characters)."""
    data = {"wing": {f"k{i}": 1 for i in range(n)}, "flight": {"x": 1}, "material": {"y": 2}}
    data["structure"] = {"z": 3}
    from wing_env.config_core import validate_block

    with pytest.raises(ConfigError) as exc:
        validate_block(WingConfig, data, source="c.yaml")
    msg = str(exc.value)
    assert "\n" not in msg and len(msg) <= 300, (len(msg), msg)
    assert msg.count("allowed: aspect_ratio") == 1
    assert "wing.k0, wing.k1, wing.k2" in msg and "unknown keys" in msg
    if n > 3:
        assert f"and {n - 3} more" in msg
    assert msg.endswith("more")
