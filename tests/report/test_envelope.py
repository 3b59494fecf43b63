"""Flight envelope: boundaries against the solvers at each altitude, margins at the point."""

import json
import math

import numpy as np
import pytest

from wing_env.cli import main
from wing_env.config import ConfigError, WingConfig, load_config
from wing_env.flight.atmosphere import isa
from wing_env.pipeline import flutter, static_divergence
from wing_env.report.envelope import flight_envelope, grid
from wing_env.resources import config_file

MACHS = (1.2, 1.6, 2.0, 2.4, 2.8, 3.2, 3.6, 4.0)


@pytest.fixture(scope="module")
def flutter_wing_envelope():
    cfg = load_config(config_file("wings", "flutter"))
    return cfg, flight_envelope(cfg, (0.0, 4000.0), MACHS)


def test_divergence_boundary_is_the_solver_at_each_altitude():
    cfg = WingConfig().with_updates({"wing.sweep_deg": 10.0})
    env = flight_envelope(cfg, (0.0, 3000.0, 9000.0), (1.3, 2.0, 2.7), margins=False)
    cos = math.cos(math.radians(10.0))
    for h, m_d in zip(env.altitudes_m, env.divergence_mach):
        d = static_divergence(cfg.with_updates({"flight.altitude_m": float(h)}))
        assert m_d == d.divergence_mach / cos
        p = isa(float(h))
        assert cfg.with_updates({"flight.altitude_m": float(h)}).flight.air_density == p.density
    # thinner air moves divergence up
    assert env.divergence_mach[0] < env.divergence_mach[1] < env.divergence_mach[2]
    assert env.margins is None


def test_paper_point_margins_from_their_definitions():
    cfg = WingConfig()
    env = flight_envelope(cfg, (0.0, 1000.0), (2.0, 2.5, 3.0))
    mg = env.margins
    d = static_divergence(cfg)
    assert mg.divergence_mach == d.divergence_mach and mg.mach == 2.5
    assert mg.divergence_margin == pytest.approx(d.divergence_mach - 2.5, rel=1e-14)
    # fraction of the divergence load: q / sqrt(M^2 - 1) over the same at divergence
    q = cfg.flight_condition().normal_dynamic_pressure
    ratio = (q / math.sqrt(2.5**2 - 1)) / (
        d.divergence_dynamic_pressure_pa / math.sqrt(d.divergence_mach**2 - 1)
    )
    assert mg.divergence_ratio == pytest.approx(ratio, rel=1e-10)
    assert 0.85 < mg.divergence_ratio < 0.92  # the "89 % of the divergence load"
    assert mg.static_amplification == pytest.approx(1 / (1 - ratio), rel=1e-9)
    assert not mg.flutter_unstable and mg.flutter_mach is None
    # at the divergence Mach number the ratio reaches 1
    at_d = cfg.with_updates({"flight.mach_normal": d.divergence_mach * (1 - 1e-9)})
    assert flight_envelope(at_d, (0.0, 1.0), (2.0, 2.5)).margins.divergence_ratio == (
        pytest.approx(1.0, abs=1e-8)
    )


def test_flutter_boundary_matches_the_flutter_sweep(flutter_wing_envelope):
    cfg, env = flutter_wing_envelope
    res, _ = flutter(cfg, 3.0, 3.6, 7)
    onset = res.unstable_intervals[-1][0]  # the high-Mach flutter boundary at sea level
    assert onset == pytest.approx(3.2607, abs=1e-3)
    mg = env.margins
    assert mg.flutter_unstable and mg.mach == 3.6
    assert mg.flutter_mach == pytest.approx(onset, abs=1e-8)  # refined, not interpolated
    assert mg.flutter_margin == pytest.approx(onset - 3.6, abs=1e-8) and mg.flutter_margin < 0
    # grid-interpolated boundary within the grid step of the refined one
    starts = [a for a, _ in env.flutter_intervals[0] if a is not None and a > 2.5]
    assert len(starts) == 1 and abs(starts[0] - onset) < 0.4
    # the low-supersonic branch is unstable from the grid's first Mach number
    assert env.flutter_intervals[0][0][0] is None
    # growth-rate grid: unstable exactly where the intervals say
    row = env.growth_flutter[0]
    assert row[MACHS.index(3.6)] >= 0 > row[MACHS.index(2.8)]


def test_stable_point_reports_the_next_onset():
    cfg = load_config(config_file("wings", "flutter")).with_updates({"flight.mach_normal": 3.0})
    mg = flight_envelope(cfg, (0.0, 1000.0), (2.8, 3.2, 3.6)).margins
    assert not mg.flutter_unstable and mg.flutter_mach == pytest.approx(3.2607, abs=1e-3)
    assert mg.flutter_dynamic_pressure_ratio == pytest.approx((3.0 / mg.flutter_mach) ** 2)


def test_envelope_is_deterministic_and_json_ready(flutter_wing_envelope):
    cfg, env = flutter_wing_envelope
    again = flight_envelope(cfg, (0.0, 4000.0), MACHS, margins=False)
    assert np.array_equal(env.growth_flutter, again.growth_flutter)
    assert env.flutter_intervals == again.flutter_intervals
    text = json.dumps(env.to_dict(), allow_nan=False)
    assert json.loads(text)["margins"]["mach"] == 3.6


def test_bad_envelopes_are_refused():
    with pytest.raises(ConfigError, match="incompressible"):
        flight_envelope(load_config(config_file("wings", "goland")))
    with pytest.raises(ConfigError, match="machs"):
        flight_envelope(WingConfig(), (0.0, 1000.0), (1.0, 2.0))
    with pytest.raises(ConfigError, match="altitudes"):
        flight_envelope(WingConfig(), (1000.0, 0.0), (2.0, 3.0))
    assert grid(0.0, 1.0, 0.25) == (0.0, 0.25, 0.5, 0.75, 1.0)


def test_envelope_cli_json_and_plot(capsys, tmp_path):
    png = tmp_path / "env.png"
    argv = ["envelope", "--altitude-max", "2000", "--altitude-step", "1000", "--mach-min", "2"]
    argv += ["--mach-max", "3", "--mach-step", "0.5", "--plot", str(png), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert png.stat().st_size > 0
    assert out["altitudes_m"] == [0.0, 1000.0, 2000.0] and out["machs"] == [2.0, 2.5, 3.0]
    assert out["altitude_m"] == 0.0 and out["air_density"] == 1.225
    assert out["margins"]["divergence_ratio"] == pytest.approx(0.889, abs=1e-3)
    assert main(["envelope", "--mach-min", "1.0", "--mach-max", "2"]) == 2
    assert "normal Mach number" in capsys.readouterr().err


def test_envelope_air_is_the_isa_at_each_altitude():
    env = flight_envelope(WingConfig(), (0.0, 8000.0, 16000.0), (2.0, 2.5), margins=False)
    for h, rho, a in zip(env.altitudes_m, env.altitude_air_density, env.altitude_speed_of_sound):
        p = isa(float(h))
        assert rho == p.density and a == p.speed_of_sound
    d = env.to_dict()
    assert d["altitude_air_density"] == list(env.altitude_air_density)


@pytest.mark.parametrize("scenario", ["gust", "flutter"])
def test_envelope_cli_on_a_v2_scenario_wing(scenario, capsys, tmp_path):
    """--scenario: the v2 scenario's wing and flight point, the margins in --json, a plot."""
    from wing_env.envs.scenario import load_scenario

    png = tmp_path / "env.png"
    argv = ["envelope", "--scenario", scenario, "--altitude-max", "16000", "--altitude-step"]
    argv += ["8000", "--mach-min", "2", "--mach-max", "4", "--mach-step", "0.5", "--json"]
    assert main([*argv, "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cfg = load_scenario(scenario, scenario_set="v2").wing_config()
    fc = cfg.flight_condition()
    assert out["wing"] == f"v2 scenario {scenario}"
    for key in ("altitude_m", "air_density", "speed_of_sound", "dynamic_pressure"):
        assert out[key] == getattr(fc, key)
    mg = flight_envelope(cfg, (0.0, 8000.0, 16000.0), (2.0, 2.5, 3.0, 3.5, 4.0)).margins
    assert out["margins"] == json.loads(json.dumps(mg.to_dict()))
    assert out["margins"]["mach"] == fc.mach
    # --set applies after the scenario's own overrides
    assert main([*argv, "--set", "flight.mach=2.1"]) == 0
    assert json.loads(capsys.readouterr().out)["margins"]["mach"] == 2.1
    assert main(["envelope", "--scenario", scenario, "--config", "x.yaml"]) == 2
    assert "--config and --scenario" in capsys.readouterr().err
    assert main(["envelope", "--scenario", "nope"]) == 2
    assert "nope" in capsys.readouterr().err


def _figure_script():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scripts" / "flight_envelope_figure.py"
    spec = importlib.util.spec_from_file_location("flight_envelope_figure", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod, path.parents[1] / "docs" / "img" / "flight_envelope.json"


def _close(a, b, rel: float = 1e-9) -> bool:
    """JSON values equal, floats to ``rel`` (numbers of another kernel's last digits)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k], rel) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=rel, abs=1e-12)
    return a == b


@pytest.mark.parametrize("case", ["paper", "gust", "flutter"])
def test_documented_envelope_numbers_are_the_scripts(case):
    """docs/img/flight_envelope.json (docs/physics.md section 12) is what the script computes.

    Three of the grid's altitudes on the full Mach grid: the boundaries at an altitude and the
    margins at the flight point do not depend on the other altitudes.
    """
    from wing_env.report.envelope import DEFAULT_MACHS

    mod, doc_path = _figure_script()
    doc = json.loads(doc_path.read_text())
    assert doc["grid"]["machs"] == list(DEFAULT_MACHS)
    entry = doc["cases"][case]
    cfg = mod.CASES[case][1]()
    hs = (0.0, 10000.0, 20000.0)
    env = json.loads(json.dumps(flight_envelope(cfg, hs, DEFAULT_MACHS).to_dict()))
    # eigenvalue growth rates differ in the last digits between BLAS kernels (OpenBLAS picks
    # one per processor): compared at 1e-9 relative, the rest as written
    assert _close(entry["margins"], env["margins"])
    for i, h in enumerate(hs):
        k = entry["altitudes_m"].index(h)
        assert _close(entry["divergence_mach"][k], env["divergence_mach"][i])
        assert _close(entry["flutter_intervals"][k], env["flutter_intervals"][i])
    fc = cfg.flight_condition()
    for key in (*mod.FLIGHT_KEYS, "dynamic_pressure"):
        assert entry[key] == getattr(fc, key)


def test_documented_table_is_the_json():
    mod, doc_path = _figure_script()
    doc = json.loads(doc_path.read_text())
    physics = doc_path.parents[1] / "physics.md"
    assert mod.read_doc_table(physics) == mod.doc_table(doc)


def test_margins_state_where_the_points_air_comes_from():
    given = flight_envelope(WingConfig(), (0.0, 1000.0), (2.0, 2.5)).margins
    assert given.atmosphere == "given" and given.air_density == 1.225
    assert given.speed_of_sound == 340.29
    cfg = WingConfig().with_updates({"flight.altitude_m": 12000.0, "flight.mach": 2.2})
    mg = flight_envelope(cfg, (0.0, 12000.0), (2.0, 2.5)).margins
    p = isa(12000.0)
    assert mg.atmosphere == "isa" and mg.air_density == p.density
    assert mg.speed_of_sound == p.speed_of_sound and mg.altitude_m == 12000.0


def test_envelope_cli_marks_a_scenarios_drawn_flight_points(capsys, tmp_path):
    from wing_env.envs.scenario import load_scenario

    sc = load_scenario("mach-random", scenario_set="v2")
    argv = ["envelope", "--scenario", "mach-random", "--altitude-step", "10000", "--mach-min"]
    argv += ["2", "--mach-max", "3", "--mach-step", "0.5", "--json", "--plot"]
    assert main([*argv, str(tmp_path / "e.png")]) == 0
    pts = json.loads(capsys.readouterr().out)["scenario_flight_points"]
    want = [{"altitude_m": h, "mach": m} for h in sc.altitude.grid for m in sc.mach.grid]
    assert pts == want  # unswept wing: flight Mach = normal Mach
    assert main(["envelope", "--scenario", "gust", "--altitude-step", "10000", "--json"]) == 0
    cfg = load_scenario("gust", scenario_set="v2").wing_config()
    (pt,) = json.loads(capsys.readouterr().out)["scenario_flight_points"]
    assert pt == {"altitude_m": cfg.flight.altitude_m, "mach": cfg.flight.mach}
