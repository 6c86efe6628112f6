"""The wall contact of buckled pipe is continuous in the load: no jump in plant gain for a host.

Before issue 14 the helical contact r F^2/(4 E I) switched on at full size at the helical load,
and the surface torque of scenarios/horizontal/buckling.toml jumped from 33.4 to 60.4 kN m
between WOB 341.122 and 341.123 kN.
"""
from __future__ import annotations

import numpy as np
import pytest

import torquedrag as td
from conftest import ROOT

HORIZONTAL = ROOT / "scenarios" / "horizontal" / "buckling.toml"


@pytest.fixture(scope="module")
def prep():
    return td.prepare(td.load_scenario(HORIZONTAL))


def _torque(prep, wob):
    return td.solve(prep, operation="drill", weight_on_bit_N=wob, axial_velocity_m_per_s=0.0, rpm=60.0,
                    profiles=False).surface_torque_Nm


def test_wob_scan_0_to_400_kN_has_no_torque_step_above_1_5_kNm(prep):
    # Rotating on bottom, ROP 0, WOB 0..400 kN in 2 kN steps (the acceptance scan).
    wobs = np.arange(0.0, 400e3 + 1.0, 2e3)
    t = np.array([_torque(prep, w) for w in wobs])
    assert np.isfinite(t).all()
    steps = np.abs(np.diff(t))
    assert steps.max() < 1.5e3, f"largest step {steps.max() / 1e3:.3f} kN m at WOB {wobs[np.argmax(steps)] / 1e3:.0f} kN"
    # the scan does pass through buckling: torque grows several-fold, monotonically
    assert t[-1] > 3.0 * t[0]
    assert (np.diff(t) > 0).all()


def test_no_jump_at_the_old_helical_switch(prep):
    # The old switch-on point: 1 N more WOB changes the torque by (much) less than 1 N m.
    a, b = _torque(prep, 341122.0), _torque(prep, 341123.0)
    assert abs(b - a) < 1.0
