"""Identifiability: every fit reports the parameter correlation and the condition of its problem; a
friction/tare trade-off warns (text and JSON) with the data that would fix it and falls back on the
friction prior; static hanging readings (buoyed weight + tare, no friction) separate the two.

Synthetic logs are made by the model itself (known mu, tare; test_states.synthetic_run), so the
truth is known; the fitting core is checked against the closed form of a straight-line fit."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import torquedrag as td
from test_replay import write_csv_logs
from test_states import TARE, j_well, synthetic_run  # noqa: F401  (the fixture is used by name)
from torquedrag.cli import main
from torquedrag.field.hookload_model import (MU_PRIOR_SD, Parameter, fit_least_squares, identifiability_warnings)
from torquedrag.field.replay import ReplayOptions, ScenarioSpan, replay
from torquedrag.errors import InputError
from torquedrag.fitting import CORRELATION_LIMIT, two_channel_fit

SLIPS = ("in_slips", 60, 0.0, 0.0, 0.0, 0.0, False)
#: slack-offs only (run in over ~135 m), the string in the slips between the stands
SLACK_OFFS = (SLIPS, ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS, ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True),
              SLIPS, ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)
#: the same with the string hanging still on the hook for 2 min before each stand
SLACK_OFFS_HANGS = (SLIPS, ("static", 120, 0.0, 0.0, 0.0, 0.0, True), ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS,
                    ("static", 120, 0.0, 0.0, 0.0, 0.0, True), ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS,
                    ("static", 120, 0.0, 0.0, 0.0, 0.0, True), ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)


def test_core_correlation_and_condition_match_the_straight_line_closed_form():
    """y = a + b x by least squares: corr(a, b) = -mean(x) / sqrt(mean(x^2)) (independent of the noise), and
    the information matrix in correlation form [[1, r], [r, 1]] has condition (1 + |r|) / (1 - |r|)."""
    rng = np.random.default_rng(3)
    x = np.linspace(10.0, 12.0, 40)   # far from 0: a and b trade off
    y = 2.0 + 0.5 * x + rng.normal(0, 0.01, x.size)
    core = two_channel_fit(lambda p: (p[0] + p[1] * x - y, np.empty(0)), [0.0, 0.0], [-1e3, -1e3], [1e3, 1e3],
                           [1.0, 1.0], diff_step=1e-6, xtol=1e-14, jacobian_step=lambda p: np.full(2, 1e-4))
    r = -np.mean(x) / math.sqrt(np.mean(x * x))
    assert core.correlation[0, 1] == pytest.approx(r, rel=1e-6)
    assert core.condition_number == pytest.approx((1 + abs(r)) / (1 - abs(r)), rel=1e-5)
    assert core.pairs_above(("a", "b")) == [("a", "b", pytest.approx(r, rel=1e-6))] and abs(r) > CORRELATION_LIMIT
    # centred: uncorrelated, condition 1, nothing to warn about
    xc = x - x.mean()
    fit = fit_least_squares(lambda p: (p["a"] + p["b"] * xc - y, np.empty(0)),
                            [Parameter("a", 0.0, -1e3, 1e3, 1.0), Parameter("b", 0.0, -1e3, 1e3, 1.0)])
    assert abs(fit.correlation("a", "b")) < 1e-6 and fit.condition_number == pytest.approx(1.0, abs=1e-6)
    assert identifiability_warnings(fit) == []
    assert fit.summary()["condition_number"] == pytest.approx(1.0, abs=1e-6)


def test_slack_offs_alone_warn_and_fall_back_on_the_friction_prior(j_well):
    sig, _, _ = synthetic_run(j_well, seq=SLACK_OFFS, mu=0.25, noise_N=3e3, seed=5)
    sc = td.load_scenario(j_well)
    res = replay(sig, ScenarioSpan(sc), ReplayOptions(tare_from_slips=False))   # --tare fit: data only
    assert res.fit.names == ("mu", "tare_N")
    w = res.summary()["warnings"]
    assert any("\u03bc and tare trade off" in x and "slack-offs only" in x and "add pick-ups or static hanging weights" in x
               for x in w), w
    # the prior it has: the scenario's friction, +- MU_PRIOR_SD; the posterior s.e. is below the prior's
    # and mu stays within 3 s.e. of the truth (no confident wrong mu)
    mu0 = float(np.mean(sc.hole.friction.mu))
    assert any(f"prior \u03bc = {mu0:.2f} +- {MU_PRIOR_SD:.2f}" in x for x in w), w
    mu, se = res.fit.value("mu"), res.fit.standard_error("mu")
    assert se < MU_PRIOR_SD and abs(mu - 0.25) < 3 * se
    assert abs(res.fit.correlation("mu", "tare_N")) > 0.5   # the ridge is still there, now bounded by the prior
    # a tare read in the slips: mu alone, nothing trades off, no warning
    fixed = replay(sig, ScenarioSpan(sc), ReplayOptions(tare_from_slips=True))
    assert fixed.fit.names == ("mu",) and fixed.warnings == ()


def test_slack_off_warning_is_in_the_json(j_well, tmp_path, capsys):
    sig, _, _ = synthetic_run(j_well, seq=SLACK_OFFS, mu=0.25, noise_N=3e3, seed=6)
    logs = write_csv_logs(tmp_path / "logs", sig)
    assert main(["replay", str(j_well), "--log", str(logs), "--tare", "fit", "--json"]) == 0
    d = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert any("trade off" in x and "add pick-ups or static hanging weights" in x for x in d["warnings"])
    assert abs(d["fit"]["correlations"]["mu/tare_N"]) > 0.5 and d["fit"]["condition_number"] > 1
    assert d["fit"]["correlation_limit"] == CORRELATION_LIMIT
    # the text report prints them as warnings
    assert main(["replay", str(j_well), "--log", str(logs), "--tare", "fit"]) == 0
    assert "warning: \u03bc and tare trade off" in capsys.readouterr().out


def test_static_hanging_readings_separate_friction_and_tare(j_well):
    sig, _, _ = synthetic_run(j_well, seq=SLACK_OFFS_HANGS, mu=0.25, noise_N=3e3, seed=7)
    sc = td.load_scenario(j_well)
    alone = replay(sig, ScenarioSpan(sc), ReplayOptions(tare_from_slips=False))
    assert alone.warnings
    res = replay(sig, ScenarioSpan(sc), ReplayOptions(tare_from_slips=False, static_hang=True))
    assert res.warnings == (), res.warnings
    assert abs(res.fit.correlation("mu", "tare_N")) < CORRELATION_LIMIT
    # one reading per hang (three hangs), modelled as buoyed weight + tare: recovered within 3 s.e.
    assert res.errors["fit"]["static"]["n"] == 3
    for name, true in (("mu", 0.25), ("tare_N", TARE)):
        assert abs(res.fit.value(name) - true) < 3 * res.fit.standard_error(name), name
    assert res.fit.standard_error("tare_N") < 0.2 * alone.fit.standard_error("tare_N")


def test_string_weight_scale_recovered_with_the_tare_at_the_slips_reading(j_well):
    """Readings made with the assumed part of the string weight 8 % too high (k = 1.08): --fit-string-weight
    recovers k within 3 s.e. with the tare at the in-slips reading, where the tare alone would absorb it."""
    import dataclasses

    from test_replay import TRIPS
    from torquedrag.field.string_weight import assumed_weight_N
    sig, truth, _ = synthetic_run(j_well, seq=TRIPS, mu=0.25, noise_N=3e3, seed=8)
    sc = td.load_scenario(j_well)
    w_a, _ = assumed_weight_N([ScenarioSpan(sc)], np.zeros(len(sig), int), sig.bit_depth_m)
    on_hook = np.array([lab != "in_slips" for lab in truth])
    sig = dataclasses.replace(sig, hookload_N=sig.hookload_N + np.where(on_hook, 0.08 * w_a, 0.0))
    res = replay(sig, ScenarioSpan(sc), ReplayOptions(fit_string_weight=True))
    k, se = res.fit.value("weight_scale"), res.fit.standard_error("weight_scale")
    assert abs(k - 1.08) < 3 * se and se < 0.02
    assert abs(res.fit.value("tare_N") - TARE) < 3 * res.fit.standard_error("tare_N")
    assert abs(res.fit.value("mu") - 0.25) < 3 * res.fit.standard_error("mu")
    assert any("string weight: k scales" in n for n in res.notes)


def test_hoisting_speed_slope_fitted_on_the_string(j_well):
    """Pick-ups at 0.2, 0.5 and 0.8 m/s read (F + tare)(1 + 0.05 |v|) (Luke & Juvkam-Wold 1993: a
    load-proportional, speed-dependent deadline error): --fit-hoist-speed recovers b = 0.05 s/m."""
    from torquedrag.field.hookload_model import HookloadSensor
    seq = (SLIPS, ("trip_out", 90, 0.2, 0.0, 0.0, 0.0, True), SLIPS, ("trip_out", 90, 0.5, 0.0, 0.0, 0.0, True), SLIPS,
           ("trip_out", 60, 0.8, 0.0, 0.0, 0.0, True), SLIPS, ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)
    sensor = HookloadSensor(tare_N=TARE, motion_up=(0.0, 0.05))
    sig, _, _ = synthetic_run(j_well, seq=seq, mu=0.25, noise_N=2e3, seed=9, sensor=sensor)
    sc = td.load_scenario(j_well)
    res = replay(sig, ScenarioSpan(sc), ReplayOptions(tare_from_slips=True, fit_hoist_speed=True))
    b, se = res.fit.value("b_up_s_per_m"), res.fit.standard_error("b_up_s_per_m")
    assert abs(b - 0.05) < 3 * se and se < 0.02
    assert abs(res.fit.value("mu") - 0.25) < 3 * res.fit.standard_error("mu")


def test_online_monitor_re_fits_warn_and_use_the_friction_prior(j_well):
    """The monitor's per-stand re-fits are checked as the replay's fit: the stands predicted from pick-ups
    only warn (mu and tare trade off) and carry their condition number."""
    from test_replay import TRIPS
    from torquedrag.field.monitor import monitor
    sig, _, _ = synthetic_run(j_well, seq=TRIPS, mu=0.25, noise_N=3e3, seed=10)
    res = replay(sig, ScenarioSpan(td.load_scenario(j_well)), ReplayOptions())
    mon = monitor(res)
    s = mon.summary()
    warned = [st for st in s["stands"] if st.get("warnings")]
    assert warned and all("trade off" in st["warnings"][0] for st in warned)
    assert all(st["condition_number"] >= 1 for st in s["stands"] if not st["warm_up"])
    assert s["warnings"] and s["warnings"][0].startswith("stand from ")
    assert mon.errors["trip_in"]["rms_N"] < 15e3


def test_a_friction_factor_the_data_hardly_move_is_called_so():
    """y = c + mu x with x tiny (friction that barely moves the hookload): the closed-form s.e. of mu,
    s / sqrt(sum((x - mean x)^2)), exceeds MU_PRIOR_SD and the fit warns; a well-determined mu does not."""
    rng = np.random.default_rng(4)
    for xs, warn in ((np.linspace(0.0, 0.02, 30), True), (np.linspace(0.0, 20.0, 30), False)):
        y = 5.0 + 0.3 * xs + rng.normal(0, 0.01, xs.size)
        fit = fit_least_squares(lambda p: (p["c"] + p["mu"] * xs - y, np.empty(0)),
                                [Parameter("mu", 0.2, 0.0, 2.0, 0.05), Parameter("c", 5.0, 0.0, 10.0, 0.1)])
        s = math.sqrt(float(np.sum((y - fit.value("c") - fit.value("mu") * xs) ** 2)) / (xs.size - 2))
        assert fit.standard_error("mu") == pytest.approx(s / math.sqrt(np.sum((xs - xs.mean()) ** 2)), rel=1e-3)
        w = identifiability_warnings(fit)
        assert any("hardly determined" in x for x in w) == warn, w


def test_hoisting_speed_slope_with_the_wide_prior(j_well):
    """--hoist-speed-prior wide: the string's own pick-ups decide b_up (the same readings as above, b = 0.05 s/m
    recovered within 3 s.e.); the note names the prior, whose sd is at least HOIST_SPEED_PRIOR_SD."""
    from torquedrag.field.hookload_model import HookloadSensor
    from torquedrag.field.replay import HOIST_SPEED_PRIOR_SD
    seq = (SLIPS, ("trip_out", 90, 0.2, 0.0, 0.0, 0.0, True), SLIPS, ("trip_out", 90, 0.5, 0.0, 0.0, 0.0, True), SLIPS,
           ("trip_out", 60, 0.8, 0.0, 0.0, 0.0, True), SLIPS, ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)
    sig, _, _ = synthetic_run(j_well, seq=seq, mu=0.25, noise_N=2e3, seed=9,
                              sensor=HookloadSensor(tare_N=TARE, motion_up=(0.0, 0.05)))
    res = replay(sig, ScenarioSpan(td.load_scenario(j_well)),
                 ReplayOptions(tare_from_slips=True, fit_hoist_speed=True, hoist_speed_prior="wide"))
    b, se = res.fit.value("b_up_s_per_m"), res.fit.standard_error("b_up_s_per_m")
    assert abs(b - 0.05) < 3 * se and se < 0.02
    note = next(n for n in res.notes if n.startswith("hoisting speed slope fitted"))
    assert "(wide)" in note and float(note.split("+-")[1].split("%")[0]) >= 100 * HOIST_SPEED_PRIOR_SD - 1e-9


def test_hoist_speed_prior_must_be_known():
    with pytest.raises(InputError, match="hoist_speed_prior"):
        ReplayOptions(hoist_speed_prior="string")


def test_hoisting_speed_slope_not_fitted_from_bunched_speeds(j_well):
    """Pick-ups all at one speed cannot give a slope (the empty-block fit's rule, HOIST_SPEED_MIN_SPREAD_m_per_s):
    --fit-hoist-speed then fits no b_up and says so."""
    seq = (SLIPS, ("trip_out", 90, 0.5, 0.0, 0.0, 0.0, True), SLIPS, ("trip_out", 90, 0.5, 0.0, 0.0, 0.0, True), SLIPS,
           ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)
    sig, _, _ = synthetic_run(j_well, seq=seq, mu=0.25, noise_N=2e3, seed=11)
    res = replay(sig, ScenarioSpan(td.load_scenario(j_well)), ReplayOptions(tare_from_slips=True, fit_hoist_speed=True))
    assert "b_up_s_per_m" not in res.fit.names
    assert any(n.startswith("hoisting speed slope not fitted on the string") for n in res.notes)
    assert abs(res.fit.value("mu") - 0.25) < 3 * res.fit.standard_error("mu")


def test_hoist_speed_prior_on_the_command_line(j_well, tmp_path, capsys):
    """--fit-hoist-speed --hoist-speed-prior empty-block|wide reaches the fit (the note names the prior); an unknown
    prior is refused by the parser with exit 2."""
    from torquedrag.field.hookload_model import HookloadSensor
    seq = (SLIPS, ("trip_out", 90, 0.2, 0.0, 0.0, 0.0, True), SLIPS, ("trip_out", 90, 0.6, 0.0, 0.0, 0.0, True), SLIPS,
           ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)
    sig, _, _ = synthetic_run(j_well, seq=seq, mu=0.25, noise_N=2e3, seed=12,
                              sensor=HookloadSensor(tare_N=TARE, motion_up=(0.0, 0.05)))
    logs = write_csv_logs(tmp_path / "logs", sig)
    for prior in ("empty-block", "wide"):
        assert main(["replay", str(j_well), "--log", str(logs), "--tare", "slips", "--fit-hoist-speed",
                     "--hoist-speed-prior", prior, "--json"]) == 0
        d = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert "b_up_s_per_m" in d["fitted"]
        assert any(n.startswith("hoisting speed slope fitted") and n.endswith(
            "(the empty block)" if prior == "empty-block" else "(wide)") for n in d["notes"])
    with pytest.raises(SystemExit) as ex:   # argparse's own check of the choices (usage + one error line)
        main(["replay", str(j_well), "--log", str(logs), "--fit-hoist-speed", "--hoist-speed-prior", "string"])
    assert ex.value.code == 2
    assert "--hoist-speed-prior: invalid choice: 'string'" in capsys.readouterr().err.strip().splitlines()[-1]


def test_pick_ups_without_a_hookload_reading_do_not_count_for_the_speed_spread(j_well):
    """The spread rule counts only pick-ups with a reading: two pick-ups at 0.5 m/s and a fast one (0.9 m/s) whose
    hookload is missing (a logging gap: NaN) leave bunched speeds, so no slope is fitted (the state tracker
    drops samples without a hookload before the rule sees them); with the fast pick-up's readings present the
    spread is there and b_up is fitted."""
    import dataclasses
    seq = (SLIPS, ("trip_out", 90, 0.5, 0.0, 0.0, 0.0, True), SLIPS, ("trip_out", 90, 0.5, 0.0, 0.0, 0.0, True), SLIPS,
           ("trip_out", 90, 0.9, 0.0, 0.0, 0.0, True), SLIPS, ("trip_in", 90, -0.5, 0.0, 0.0, 0.0, True), SLIPS)
    sig, _, bounds = synthetic_run(j_well, seq=seq, mu=0.25, noise_N=2e3, seed=12)
    opts = ReplayOptions(tare_from_slips=True, fit_hoist_speed=True)
    sc = td.load_scenario(j_well)
    assert "b_up_s_per_m" in replay(sig, ScenarioSpan(sc), opts).fit.names
    fast = (sig.time_s >= bounds[5]) & (sig.time_s < bounds[6])
    assert fast.sum() >= 5
    gap = dataclasses.replace(sig, hookload_N=np.where(fast, np.nan, sig.hookload_N))
    res = replay(gap, ScenarioSpan(sc), opts)
    assert "b_up_s_per_m" not in res.fit.names
    assert any(n.startswith("hoisting speed slope not fitted on the string") for n in res.notes)
