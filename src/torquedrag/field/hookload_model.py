"""Hookload and torque measurement model: travelling-equipment weight, deadline sensor with sheave friction, torque offset.

What the weight indicator reads is not the string's surface force:

* the **tare** W_t: block, hook, top drive and elevators hang below the sensor (~0.6 MN on the Volve
  jack-up); read in the slips, or fitted;
* the **deadline sensor**: the load cell sits on the dead line and is calibrated at rest as n x T_dead.
  With n lines strung and a per-sheave efficiency e, the line tension changes by a factor e at every
  sheave; summing the n supporting lines (block-and-tackle efficiency, Bourgoyne et al., *Applied
  Drilling Engineering*, 1986, Sect. 1.2; API RP 9B; Luke & Juvkam-Wold, SPE Drilling & Completion,
  1993, "Determination of true hook load and line tension under dynamic conditions") gives
      lowering:  W_read / W = n (1 - e) / (1 - e^n)               (reads high)
      hoisting:  W_read / W = e^(n-1) n (1 - e) / (1 - e^n)       (reads low)
      at rest:   W_read / W = 1
  (e = 1: ideal sheaves, no error; e = 0.98 and n = 12: -10.7 % hoisting, +11.5 % lowering);
* a **torque offset**: the reading at zero rotation (a drifting zero of the top-drive torque).

``fit_least_squares`` fits any subset of these with the friction factors: scipy ``least_squares`` on
residuals scaled by one uncertainty per channel (hookload, torque) re-estimated from the residuals
(iteratively reweighted, as ``torquedrag.calibrate``), with standard errors from the Jacobian at the
optimum, cov = s^2 (J^T J)^-1, s^2 = RSS / (n - p) (Seber & Wild, *Nonlinear Regression*, 1989, 2.1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError

#: direction codes of the block (the sign convention of axial velocity: + = hoisting / pulling out)
HOISTING, STATIC, LOWERING = 1, 0, -1


def deadline_factors(sheave_efficiency: float, lines: int) -> tuple[float, float]:
    """(hoisting, lowering) ratio of the deadline-sensor reading to the true hook load.

    Bourgoyne et al. (1986) Sect. 1.2 block-and-tackle with ``lines`` = n lines strung and per-sheave
    efficiency e: lowering n(1-e)/(1-e^n), hoisting e^(n-1) times that; both 1 at e = 1.
    """
    e = float(sheave_efficiency)
    n = int(lines)
    if not (0.5 < e <= 1.0):
        raise InputError("hookload sensor", "sheave_efficiency", sheave_efficiency, "expected a per-sheave efficiency in (0.5, 1]")
    if n < 2:
        raise InputError("hookload sensor", "lines", lines, "expected the number of lines strung (>= 2; 8-14 on most rigs)")
    if abs(1.0 - e) < 1e-12:
        return 1.0, 1.0
    lower = n * (1.0 - e) / (1.0 - e ** n)
    return e ** (n - 1) * lower, lower


@dataclass(frozen=True)
class HookloadSensor:
    """Measurement model of the weight indicator and the torque gauge (SI)."""

    tare_N: float = 0.0
    sheave_efficiency: float = 1.0
    lines: int = 10
    torque_offset_Nm: float = 0.0

    def __post_init__(self):
        for k in ("tare_N", "torque_offset_Nm"):
            if not math.isfinite(getattr(self, k)):
                raise InputError("hookload sensor", k, getattr(self, k), "expected a finite number")
        if self.tare_N < 0:
            raise InputError("hookload sensor", "tare_N", self.tare_N, "expected a travelling-equipment weight >= 0 N")
        deadline_factors(self.sheave_efficiency, self.lines)  # validates

    def factor(self, direction) -> np.ndarray:
        """Reading / true hook load for block directions (+1 hoisting, -1 lowering, 0 at rest)."""
        up, down = deadline_factors(self.sheave_efficiency, self.lines)
        d = np.asarray(direction)
        return np.where(d > 0, up, np.where(d < 0, down, 1.0))

    def hookload(self, surface_force_N, direction) -> np.ndarray:
        """Indicated hookload [N] for the string's surface (effective) force and the block direction."""
        return self.factor(direction) * (np.asarray(surface_force_N, dtype=float) + self.tare_N)

    def true_hookload(self, reading_N, direction) -> np.ndarray:
        """Inverse: the true hook load [N] below the sensor for a reading (string + tare)."""
        return np.asarray(reading_N, dtype=float) / self.factor(direction)

    def torque(self, surface_torque_Nm) -> np.ndarray:
        """Indicated torque [N.m]: model torque + the gauge's offset."""
        return np.asarray(surface_torque_Nm, dtype=float) + self.torque_offset_Nm

    def summary(self) -> dict:
        up, down = deadline_factors(self.sheave_efficiency, self.lines)
        return {"tare_N": self.tare_N, "sheave_efficiency": self.sheave_efficiency, "lines": self.lines,
                "torque_offset_Nm": self.torque_offset_Nm, "hoisting_factor": up, "lowering_factor": down}


def estimate_torque_offset(torque_Nm, rotating, on_hook) -> float | None:
    """Torque-gauge zero [N.m]: median torque on the hook without rotation (None if no such sample).

    Samples in the slips are left out: connections are made up there (torque spikes at ~25 rpm).
    """
    q = np.asarray(torque_Nm, dtype=float)
    m = np.asarray(on_hook, bool) & ~np.asarray(rotating, bool) & np.isfinite(q)
    return float(np.median(q[m])) if m.any() else None


# --------------------------------------------------------------------------- generic fit

@dataclass(frozen=True)
class Parameter:
    """One fitted parameter: name, start value, bounds and the step used for the Jacobian."""

    name: str
    start: float
    lower: float
    upper: float
    scale: float  # typical size: the optimiser's x_scale and the finite-difference step base

    def __post_init__(self):
        if not (self.lower <= self.start <= self.upper):
            raise InputError("fit", self.name, self.start, f"start value outside the bounds [{self.lower}, {self.upper}]")


@dataclass(frozen=True, eq=False)
class FitResult:
    """Fitted values, standard errors, covariance and the per-channel uncertainties (SI)."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    standard_errors: tuple[float, ...]
    covariance: np.ndarray
    sigma_hookload_N: float | None
    sigma_torque_Nm: float | None
    n_hookload: int
    n_torque: int
    nfev: int
    success: bool
    message: str
    notes: tuple[str, ...] = ()

    def value(self, name: str) -> float:
        return self.values[self.names.index(name)]

    def standard_error(self, name: str) -> float:
        return self.standard_errors[self.names.index(name)]

    def as_dict(self) -> dict:
        return dict(zip(self.names, self.values))

    def summary(self) -> dict:
        def f(x):
            return None if x is None or not np.isfinite(x) else float(x)
        k = len(self.names)
        corr = None
        c = self.covariance
        if k > 1 and np.isfinite(c).all() and (np.diag(c) > 0).all():
            dd = np.sqrt(np.diag(c))
            corr = {f"{self.names[i]}/{self.names[j]}": float(c[i, j] / (dd[i] * dd[j]))
                    for i in range(k) for j in range(i + 1, k)}
        return {"values": {n: float(v) for n, v in zip(self.names, self.values)},
                "standard_errors": {n: f(s) for n, s in zip(self.names, self.standard_errors)},
                "correlations": corr, "sigma_hookload_N": f(self.sigma_hookload_N),
                "sigma_torque_Nm": f(self.sigma_torque_Nm), "n_hookload": self.n_hookload,
                "n_torque": self.n_torque, "nfev": self.nfev, "success": self.success,
                "message": self.message, "notes": list(self.notes)}


def fit_least_squares(residuals: Callable[[Mapping[str, float]], tuple[np.ndarray, np.ndarray]],
                      params: Sequence[Parameter], *, max_reweights: int = 8) -> FitResult:
    """Fit ``params`` so that ``residuals(values) -> (hookload_residuals_N, torque_residuals_Nm)`` is least.

    The two channels are weighted by their own uncertainty, re-estimated from the residual variance
    until it settles (each channel charged its share of the p degrees of freedom).  Standard errors:
    central-difference Jacobian of the scaled residuals, cov = s^2 (J^T J)^-1.
    """
    from scipy.optimize import least_squares

    names = tuple(p.name for p in params)
    k = len(names)
    lo = np.array([p.lower for p in params], dtype=float)
    hi = np.array([p.upper for p in params], dtype=float)
    scale = np.array([p.scale for p in params], dtype=float)
    x0 = np.array([p.start for p in params], dtype=float)
    calls = [0]

    def raw(x):
        calls[0] += 1
        rh, rq = residuals(dict(zip(names, (float(v) for v in x))))
        return np.asarray(rh, dtype=float), np.asarray(rq, dtype=float)

    rh0, rq0 = raw(x0)
    n_h, n_q = len(rh0), len(rq0)
    n = n_h + n_q
    if n <= k:
        raise InputError("fit", "samples", n, f"need more usable samples than fitted parameters ({k}: {', '.join(names)})")

    def rms(a):
        a = a[np.isfinite(a)]
        return float(np.sqrt(np.mean(a * a))) if a.size else 1.0

    sig_h = max(rms(rh0), 1e-3) if n_h else None
    sig_q = max(rms(rq0), 1e-6) if n_q else None

    def scaled(x, sh, sq):
        rh, rq = raw(x)
        parts = []
        if n_h:
            parts.append(rh / sh)
        if n_q:
            parts.append(rq / sq)
        out = np.concatenate(parts)
        return np.where(np.isfinite(out), out, 1e6)

    x = x0
    res = None
    for _ in range(max(1, int(max_reweights))):
        res = least_squares(scaled, x, args=(sig_h, sig_q), bounds=(lo, hi), method="trf", x_scale=scale,
                            diff_step=1e-5, xtol=1e-12, ftol=1e-12, gtol=1e-12)
        x = res.x
        if not (n_h and n_q):
            break
        rh, rq = raw(x)
        new_h = max(math.sqrt(float(rh @ rh) / max(n_h - k * n_h / n, 1e-9)), 1e-9)
        new_q = max(math.sqrt(float(rq @ rq) / max(n_q - k * n_q / n, 1e-9)), 1e-12)
        settled = abs(new_h / sig_h - 1) < 1e-3 and abs(new_q / sig_q - 1) < 1e-3
        sig_h, sig_q = new_h, new_q
        if settled:
            break
    rh, rq = raw(x)
    if n_h and not n_q:
        sig_h = math.sqrt(float(rh @ rh) / (n - k))
    if n_q and not n_h:
        sig_q = math.sqrt(float(rq @ rq) / (n - k))
    sh_w = sig_h or 1.0
    sq_w = sig_q or 1.0
    r = scaled(x, sh_w, sq_w)
    J = np.empty((n, k))
    for j in range(k):
        step = 1e-4 * scale[j]
        a, b = x.copy(), x.copy()
        a[j] = max(x[j] - step, lo[j])
        b[j] = min(x[j] + step, hi[j])
        J[:, j] = (scaled(b, sh_w, sq_w) - scaled(a, sh_w, sq_w)) / (b[j] - a[j])
    s2 = float(r @ r) / (n - k)
    notes = []
    JtJ = J.T @ J
    d = np.sqrt(np.maximum(np.diag(JtJ), 1e-300))
    try:
        Jn = JtJ / np.outer(d, d)  # condition of the correlation form (independent of parameter units)
        if np.linalg.cond(Jn) > 1e12:
            raise np.linalg.LinAlgError
        cov = s2 * np.linalg.inv(JtJ)
    except np.linalg.LinAlgError:
        cov = np.full((k, k), np.nan)
        notes.append(f"the parameters {', '.join(names)} are not separately identifiable from these samples "
                     "(singular J^T J): no standard errors; fix one of them")
    se = tuple(float(math.sqrt(c)) if np.isfinite(c) and c >= 0 else math.nan for c in np.diag(cov))
    for nm, v, a, b in zip(names, x, lo, hi):
        if v <= a + 1e-9 * max(1, abs(a)) or v >= b - 1e-9 * max(1, abs(b)):
            notes.append(f"{nm} = {v:.6g} is at its bound [{a:g}, {b:g}]: the standard error assumes an interior optimum")
    return FitResult(names=names, values=tuple(float(v) for v in x), standard_errors=se, covariance=np.array(cov),
                     sigma_hookload_N=(float(sig_h) if n_h else None), sigma_torque_Nm=(float(sig_q) if n_q else None),
                     n_hookload=n_h, n_torque=n_q, nfev=calls[0], success=bool(res.success), message=str(res.message),
                     notes=tuple(notes))
