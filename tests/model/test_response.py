"""Default response window: the reported peak is the true peak; window-end peaks are flagged."""

import pytest

from wing_env.config import ConfigError, WingConfig
from wing_env.pipeline import SETTLE_TIME_CONSTANTS, event_response


@pytest.fixture(scope="module")
def gust_default():
    return event_response(WingConfig(), "gust", dt_tau=0.2)


def test_default_window_finds_the_true_peak(gust_default):
    res = gust_default
    w = res["window"]
    assert w["default"] and not w["capped"]
    assert w["duration_tau"] == pytest.approx(
        SETTLE_TIME_CONSTANTS * w["slowest_time_constant_tau"], rel=1e-9
    )
    assert res["peak"]["w_tip_hat"] == pytest.approx(1.274, abs=2e-3)
    assert 300 < res["peak"]["w_tip_hat_tau"] < 450
    assert res["settled"] and not res["peak_at_window_end"]
    # the peak does not grow with a window twice as long
    longer = event_response(WingConfig(), "gust", 2 * w["duration_tau"], dt_tau=0.2)
    assert longer["peak"]["w_tip_hat"] == pytest.approx(res["peak"]["w_tip_hat"], rel=1e-6)


def test_short_window_flags_its_peak(gust_default):
    res = event_response(WingConfig(), "gust", 200.0, dt_tau=0.2)
    assert res["peak_at_window_end"] and not res["settled"]
    assert res["peak"]["w_tip_hat_at_window_end"]
    assert res["peak"]["w_tip_hat"] < 0.9 * gust_default["peak"]["w_tip_hat"]


def test_boom_window_starts_after_the_pulse():
    cfg = WingConfig().with_updates({"boom.tau_p": 40.0, "boom.r": 2.0})
    res = event_response(cfg, "boom", dt_tau=0.5)
    w = res["window"]
    assert w["duration_tau"] == pytest.approx(
        80.0 + SETTLE_TIME_CONSTANTS * w["slowest_time_constant_tau"], rel=1e-9
    )
    assert res["settled"] and not res["peak_at_window_end"]


def test_unstable_plant_peak_is_at_the_window_end():
    cfg = WingConfig().with_updates({"flight.mach_normal": 3.0})
    res = event_response(cfg, "gust", dt_tau=0.5)
    assert res["status"] == "diverging"
    assert res["peak_at_window_end"] and not res["settled"]


@pytest.mark.parametrize("duration", [2e7, float("inf"), -1.0])
def test_bad_or_oversized_window_is_a_one_line_error(duration):
    with pytest.raises(ConfigError, match="duration_tau") as exc:
        event_response(WingConfig(), "gust", duration)
    assert "\n" not in str(exc.value)


def test_response_command_json_reports_the_window(capsys):
    import json

    from wing_env.cli import main

    assert main(["response", "--event", "gust", "--dt-tau", "0.2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["window"]["default"] and out["settled"]
    assert out["peak_at_window_end"] is False
    assert out["peak"]["w_tip_hat"] == pytest.approx(1.274, abs=2e-3)
    assert main(["response", "--event", "gust", "--duration-tau", "200", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["peak_at_window_end"] is True and out["window"]["default"] is False


@pytest.mark.slow
def test_undamped_plant_is_marginal_not_diverging():
    """rho -> 0 removes the aerodynamics: an undamped structure (Re lambda = round-off)."""
    res = event_response(WingConfig().with_updates({"flight.air_density": 1e-300}), "gust")
    assert res["status"] == "stable"
    assert res["window"]["capped"] and res["window"]["slowest_time_constant_tau"] is None
