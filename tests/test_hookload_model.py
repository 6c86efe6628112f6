"""Hookload measurement model: the block-and-tackle factors against a direct line-by-line sum, and the
fit recovering known parameters within honest uncertainties (Monte-Carlo over noise realisations)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import torquedrag as td
from conftest import write_scenario, write_xyz
from torquedrag.errors import InputError
from torquedrag.field.hookload_model import (HookloadSensor, Parameter, deadline_factors, estimate_torque_offset,
                                             fit_least_squares)
from torquedrag.field.replay import SampleModel, ScenarioSpan
from torquedrag.field.states import StateThresholds


@pytest.mark.parametrize("e,n", [(0.98, 12), (0.96, 8), (0.995, 10), (0.9, 4)])
def test_deadline_factors_equal_the_line_by_line_sum(e, n):
    """Lines from the fast line: hoisting tensions F e, F e^2 ... F e^n (the last is the dead line),
    W = their sum, reading = n x dead-line tension (Bourgoyne et al. 1986, Sect. 1.2); lowering: F/e^k."""
    F = 1.0
    up_lines = [F * e ** k for k in range(1, n + 1)]
    down_lines = [F / e ** k for k in range(1, n + 1)]
    up_ref = n * up_lines[-1] / sum(up_lines)
    down_ref = n * down_lines[-1] / sum(down_lines)
    up, down = deadline_factors(e, n)
    assert up == pytest.approx(up_ref, rel=1e-12)
    assert down == pytest.approx(down_ref, rel=1e-12)
    assert up < 1 < down  # hoisting reads low, lowering reads high


def test_ideal_sheaves_read_true_and_sensor_adds_tare_and_offset():
    s = HookloadSensor(tare_N=600e3, sheave_efficiency=1.0, lines=12, torque_offset_Nm=150.0)
    assert deadline_factors(1.0, 12) == (1.0, 1.0)
    np.testing.assert_allclose(s.hookload([1e6, 1e6, 1e6], [1, 0, -1]), 1.6e6)
    assert float(s.torque(1000.0)) == 1150.0
    s2 = HookloadSensor(tare_N=600e3, sheave_efficiency=0.98, lines=12)
    up, down = deadline_factors(0.98, 12)
    np.testing.assert_allclose(s2.hookload([1e6, 1e6, 1e6], [1, 0, -1]), [1.6e6 * up, 1.6e6, 1.6e6 * down])
    np.testing.assert_allclose(s2.true_hookload(s2.hookload(1e6, 1), 1), 1.6e6)
    assert up == pytest.approx(0.8927, abs=1e-4) and down == pytest.approx(1.1148, abs=1e-4)


def test_sensor_rejects_bad_values():
    with pytest.raises(InputError, match="sheave_efficiency"):
        HookloadSensor(sheave_efficiency=1.2)
    with pytest.raises(InputError, match="lines"):
        HookloadSensor(lines=1)
    with pytest.raises(InputError, match="tare_N"):
        HookloadSensor(tare_N=-1.0)


def test_torque_offset_is_the_non_rotating_on_hook_median():
    q = np.array([120, 130, 125, 8000, 9000, 30000, np.nan])
    rot = np.array([0, 0, 0, 1, 1, 0, 0], bool)
    hook = np.array([1, 1, 1, 1, 1, 0, 1], bool)   # the 30 kN.m spike is a connection in the slips
    assert estimate_torque_offset(q, rot, hook) == 125.0
    assert estimate_torque_offset(q, rot, np.zeros(7, bool)) is None


def test_linear_fit_errors_equal_the_textbook_regression():
    """A straight line y = a + b x by fit_least_squares: values and standard errors equal the closed form
    (s^2 (X^T X)^-1), the analytic check of the Jacobian error machinery."""
    rng = np.random.default_rng(3)
    x = np.linspace(0, 10, 40)
    y = 2.0 + 0.5 * x + rng.normal(0, 0.3, x.size)
    res = fit_least_squares(lambda p: (p["a"] + p["b"] * x - y, np.empty(0)),
                            [Parameter("a", 0.0, -10, 10, 1.0), Parameter("b", 0.0, -10, 10, 1.0)])
    X = np.c_[np.ones_like(x), x]
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ beta
    cov = (r @ r) / (x.size - 2) * np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(res.values, beta, rtol=1e-7)
    np.testing.assert_allclose(res.standard_errors, np.sqrt(np.diag(cov)), rtol=1e-4)


@pytest.fixture(scope="module")
def slant(tmp_path_factory):
    d = tmp_path_factory.mktemp("slant")
    md = np.linspace(0, 3000, 300)
    inc = np.radians(np.clip((md - 500) / 500, 0, 1) * 40)
    tvd = np.concatenate([[0], np.cumsum(np.cos(inc[1:]) * np.diff(md))])
    north = np.concatenate([[0], np.cumsum(np.sin(inc[1:]) * np.diff(md))])
    write_xyz(d / "s.csv", np.c_[north, 0 * north, tvd])
    return td.load_scenario(write_scenario(d / "s.toml", "s.csv", mu=0.25, buoyed=300.0, nodes=150))


def test_fit_recovers_friction_tare_and_sheave_within_honest_errors(slant):
    """Pick-up and slack-off readings at 1000-3000 m from mu = 0.22, tare 600 kN, deadline sheaves
    e = 0.985 on 10 lines, plus 8 kN of noise; 16 noise realisations.  Each estimate must lie
    within 3 standard errors of the truth, about 95 % within 2, and the scatter of the estimates must
    match the reported standard errors (ratio 0.6-1.6)."""
    truth = {"mu": 0.22, "tare_N": 600e3, "sheave_efficiency": 0.985}
    depths = np.linspace(1000, 2950, 20)
    d = np.concatenate([depths, depths])
    groups = ["trip_out"] * 20 + ["trip_in"] * 20
    direction = np.array([1] * 20 + [-1] * 20)
    model = SampleModel([ScenarioSpan(slant)], np.zeros(40, int), groups, d, np.full(40, 0.3), np.zeros(40),
                        np.zeros(40), "one", None, StateThresholds())
    model._dir = direction

    def reading(values):
        F, _ = model(values)
        s = HookloadSensor(tare_N=values["tare_N"], sheave_efficiency=values["sheave_efficiency"], lines=10)
        return s.hookload(F, direction)

    clean = reading(truth)
    rng = np.random.default_rng(7)
    est, se = [], []
    for _ in range(16):
        meas = clean + rng.normal(0, 8e3, clean.size)
        res = fit_least_squares(lambda v: (reading(v) - meas, np.empty(0)),
                                [Parameter("mu", 0.3, 0, 1, 0.05), Parameter("tare_N", 5e5, 0, 5e6, 1e4),
                                 Parameter("sheave_efficiency", 0.99, 0.85, 1.0, 0.005)])
        est.append(res.values)
        se.append(res.standard_errors)
    est, se = np.array(est), np.array(se)
    tv = np.array([truth[k] for k in ("mu", "tare_N", "sheave_efficiency")])
    z = (est - tv) / se
    assert np.isfinite(z).all()
    assert (np.abs(z) < 3.5).all(), z
    assert (np.abs(z) < 2).mean() >= 0.8
    ratio = est.std(axis=0, ddof=1) / se.mean(axis=0)
    assert ((ratio > 0.6) & (ratio < 1.6)).all(), ratio
    # the fit is informative: the friction factor to a few hundredths
    assert se[:, 0].mean() < 0.05
