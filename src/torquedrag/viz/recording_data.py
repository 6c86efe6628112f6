"""What a co-simulation recording needs from the host, as plain data (no rerun import here).

The CLI's recorder runs in a process of its own (:mod:`torquedrag.viz.recorder_process`); the parts of
the recording computed from the scenario (the well polyline and its MD marks) are computed here, on the
host's side, and sent as arrays, so the recording process needs neither the scenario nor scipy.
"""
from __future__ import annotations

import math

import numpy as np


def nice_ceil(x: float) -> float:
    """Smallest of 1, 2, 2.5, 5 x 10^k that is >= x (x > 0)."""
    if not x > 0:
        return 1.0
    e = 10.0 ** math.floor(math.log10(x))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if m * e >= x * (1 - 1e-12):
            return m * e
    return 10.0 * e


def well_geometry(axis) -> dict:
    """The well as the recording draws it, from a well axis (``total_md_m``, ``position_m(md)`` [m]):
    ``view_points_m`` (50 points, the 3D view's eye), ``trajectory_m`` (600 points), ``marks_md_m`` (every
    nice fifth of TD) and ``marks_m`` (their positions), all in metres, x north, y east, z down."""
    total = float(axis.total_md_m)
    step = nice_ceil(total / 5)
    marks = np.arange(step, total - 0.5 * step, step)
    return {"total_md_m": total,
            "view_points_m": np.asarray(axis.position_m(np.linspace(0.0, total, 50)), dtype=float),
            "trajectory_m": np.asarray(axis.position_m(np.linspace(0.0, total, 600)), dtype=float),
            "marks_md_m": marks,
            "marks_m": np.asarray(axis.position_m(marks), dtype=float) if len(marks) else np.zeros((0, 3))}
