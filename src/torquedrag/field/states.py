"""Rig-state detection from surface signals: in slips, tripping, rotating, reaming, drilling, circulating.

Inputs are the rig's surface channels on one time line (SI): hookload, string velocity (from the
block position or the bit depth; > 0 = pulling out of hole, as everywhere in torquedrag), rpm,
WOB, flow, bit and hole depth.  The classification is a decision list, in this order:

1. no hookload or no bit depth            -> ``unknown``
2. hookload - tare < slips fraction x free-hanging string weight (or the absolute margin)
                                          -> ``in_slips``  (the string hangs in the rotary table)
3. bit on bottom (hole depth - bit depth < ``on_bottom_m``) and WOB > ``wob_min_N``
                                          -> ``drill_rotary`` (rpm > ``rpm_min``) or ``drill_slide``
4. |velocity| > ``v_min``                 -> ``ream_out``/``ream_in`` (rotating) or ``trip_out``/``trip_in``
5. rpm > ``rpm_min``                      -> ``rotate`` (off bottom)
6. flow > ``flow_min``                    -> ``circulate``
7. otherwise                              -> ``static`` (hanging from the hook, at rest)

A sample is **steady** when its state is a moving or rotating one and the motion was the same over
the window around it: the string velocity over [t - S, t - S/2], [t - S/2, t] and [t, t + A]
(S = ``settle_s``, A = ``window_s``; from the finest bit-depth record) has one sign, exceeds ``v_min``
and the slowest is at least (1 - ``steady_ratio``) of the fastest; for rotate the rpm of the
neighbouring samples holds within ``steady_ratio`` and the string does not move.  This drops the
slips transitions and the accelerations at the start and end of every stand, where the quasi-static
model does not apply: when the block starts to lift, the top of a long string moves first while it
stretches (2.2 m for 2.5 km of 7" tubing under 1 MN), and the hookload is still rising.  The rig's own activity
code is not used (its rotating flag is unreliable on the Volve logs); it is kept for comparison.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

#: state names; their integer code is the index in this tuple
STATES = ("unknown", "in_slips", "static", "circulate", "trip_out", "trip_in", "rotate",
          "ream_out", "ream_in", "drill_rotary", "drill_slide")
CODE = {s: i for i, s in enumerate(STATES)}
#: reporting groups: state -> group used in the error tables (None: not modelled)
GROUP = {"trip_out": "trip_out", "trip_in": "trip_in", "rotate": "rotate", "ream_out": "ream",
         "ream_in": "ream", "drill_rotary": "drill", "drill_slide": "drill"}
#: the torquedrag operation that models each steady state
OPERATION = {"trip_out": "trip_out", "trip_in": "trip_in", "rotate": "rotate", "ream_out": "trip_out",
             "ream_in": "trip_in", "drill_rotary": "drill", "drill_slide": "drill"}
MOVING = ("trip_out", "trip_in", "ream_out", "ream_in")


@dataclass(frozen=True)
class StateThresholds:
    """Thresholds of the decision list (SI; rpm in 1/min)."""

    v_min_m_per_s: float = 0.05
    rpm_min: float = 5.0
    flow_min_m3_per_s: float = 2e-3         # ~30 gal/min
    wob_min_N: float = 10e3
    on_bottom_m: float = 0.5
    slips_fraction: float = 0.5              # of the free-hanging buoyed string weight
    slips_margin_N: float = 50e3             # used when no string weight is known
    settle_s: float = 15.0                   # the motion must have lasted this long before the sample
    window_s: float = 5.0                    # ... and go on this long after it
    steady_ratio: float = 0.5                # the sub-window speeds within a factor 1/(1-r)

    def __post_init__(self):
        for k, v in self.__dict__.items():
            if not np.isfinite(v) or v < 0:
                raise InputError("StateThresholds", k, v, "expected a finite number >= 0")
        if not 0 < self.steady_ratio < 1:
            raise InputError("StateThresholds", "steady_ratio", self.steady_ratio, "expected 0 < ratio < 1")


@dataclass(frozen=True, eq=False)
class RigSignals:
    """Surface signals on one time line (SI).  NaN = not measured.

    ``velocity_source``: (time_s, bit_depth_m) of the finest depth record (e.g. a 5 s log), used for
    the string velocity and the steady-motion windows; default: this log's own bit depth.
    """

    time_s: np.ndarray
    hookload_N: np.ndarray
    bit_depth_m: np.ndarray
    rpm: np.ndarray
    surface_torque_Nm: np.ndarray | None = None
    weight_on_bit_N: np.ndarray | None = None
    flow_m3_per_s: np.ndarray | None = None
    hole_depth_m: np.ndarray | None = None
    velocity_source: tuple[np.ndarray, np.ndarray] | None = None
    block_source: tuple[np.ndarray, np.ndarray] | None = None   # (time_s, block_position_m), + = up
    rig_activity_code: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        t = np.asarray(self.time_s, dtype=float)
        n = len(t)
        if n < 3:
            raise InputError("signals", "time_s", n, "expected at least 3 samples")
        if not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
            raise InputError("signals", "time_s", "not increasing", "expected finite, strictly increasing times")
        object.__setattr__(self, "time_s", t)
        for name in ("hookload_N", "bit_depth_m", "rpm", "surface_torque_Nm", "weight_on_bit_N",
                     "flow_m3_per_s", "hole_depth_m", "rig_activity_code"):
            v = getattr(self, name)
            if v is None:
                continue
            a = np.asarray(v, dtype=float).reshape(-1)
            if len(a) != n:
                raise InputError("signals", name, len(a), f"expected {n} values (one per time)")
            object.__setattr__(self, name, a)
        for name in ("velocity_source", "block_source"):   # (time_s, value) records: finite pairs, increasing
            rec = getattr(self, name)
            if rec is None:
                continue
            tr, vr = (np.asarray(x, dtype=float) for x in rec)
            ok = np.isfinite(tr) & np.isfinite(vr)
            tr, vr = tr[ok], vr[ok]
            if len(tr) < 2 or not (np.diff(tr) > 0).all():
                raise InputError("signals", name, len(tr), "expected >= 2 strictly increasing times")
            object.__setattr__(self, name, (tr, vr))

    def __len__(self) -> int:
        return len(self.time_s)

    def depth_at(self, t: np.ndarray) -> np.ndarray:
        """Bit depth [m] at times ``t`` from the finest depth record (linear interpolation)."""
        if self.velocity_source is not None:
            ts, ds = self.velocity_source
        else:
            ok = np.isfinite(self.bit_depth_m)
            ts, ds = self.time_s[ok], self.bit_depth_m[ok]
        if len(ts) < 2:
            return np.full(np.shape(t), np.nan)
        out = np.interp(t, ts, ds)
        return np.where((t < ts[0]) | (t > ts[-1]), np.nan, out)


@dataclass(frozen=True, eq=False)
class StateTrack:
    """Detected state per sample (codes into STATES), steady flag and string velocity [m/s] (+ = out)."""

    code: np.ndarray
    steady: np.ndarray
    velocity_m_per_s: np.ndarray
    tare_N: float
    thresholds: StateThresholds

    def names(self) -> list[str]:
        return [STATES[c] for c in self.code]

    def mask(self, *states: str, steady: bool = True) -> np.ndarray:
        m = np.isin(self.code, [CODE[s] for s in states])
        return m & self.steady if steady else m

    def counts(self, steady_only: bool = False) -> dict[str, int]:
        c = self.code[self.steady] if steady_only else self.code
        return {s: int((c == i).sum()) for i, s in enumerate(STATES) if (c == i).any()}


def _window_speeds(sig: RigSignals, settle_s: float, after_s: float):
    """String velocities [m/s] (+ = out, i.e. bit depth decreasing) over [t-S, t-S/2], [t-S/2, t], [t, t+A]."""
    t = sig.time_s
    d0 = sig.depth_at(t)
    d1 = sig.depth_at(t - settle_s)
    d2 = sig.depth_at(t - 0.5 * settle_s)
    d3 = sig.depth_at(t + after_s)
    return (-(d2 - d1) / (0.5 * settle_s), -(d0 - d2) / (0.5 * settle_s), -(d3 - d0) / after_s)


def empty_block_direction(sig: RigSignals, in_slips: np.ndarray, *, half_window_s: float = 5.0,
                          v_min_m_per_s: float = 0.1, steady_ratio: float = 0.5,
                          rest_m_per_s: float = 0.01, return_speed: bool = False):
    """Block direction of the in-slips samples from the block position: +1 moving up, -1 down (steady over
    [t - H, t] and [t, t + H], both faster than ``v_min``, the slower at least (1 - ratio) of the faster),
    0 at rest (both slower than ``rest``), NaN otherwise (accelerating, not in the slips, no block record).

    With the string in the slips the block carries only the travelling equipment: these samples show the
    weight indicator's direction-dependent error at the tare load (``hookload_model.fit_empty_block``).
    ``return_speed``: also the block speed [m/s] (mean of the two windows; 0 at rest, NaN elsewhere).
    """
    n = len(sig)
    out = np.full(n, np.nan)
    speed = np.full(n, np.nan)
    if sig.block_source is None:
        return (out, speed) if return_speed else out
    tb, pb = sig.block_source
    t = sig.time_s

    def pos(x):
        return np.where((x < tb[0]) | (x > tb[-1]), np.nan, np.interp(x, tb, pb))

    H = float(half_window_s)
    va = (pos(t) - pos(t - H)) / H
    vb = (pos(t + H) - pos(t)) / H
    slips = np.asarray(in_slips, bool)
    with np.errstate(invalid="ignore"):
        lo, hi = np.minimum(np.abs(va), np.abs(vb)), np.maximum(np.abs(va), np.abs(vb))
        steady = (np.sign(va) == np.sign(vb)) & (lo > v_min_m_per_s) & (lo >= (1 - steady_ratio) * hi)
        rest = hi < rest_m_per_s
    out[slips & steady] = np.sign(va)[slips & steady]
    out[slips & rest] = 0.0
    speed[slips & steady] = np.abs(0.5 * (va + vb))[slips & steady]
    speed[slips & rest] = 0.0
    return (out, speed) if return_speed else out


def track_bit_depth(time_s, bit_depth_m, hookload_t_s, hookload_N, block_t_s, block_m, *, tare_N: float,
                    on_hook_margin_N: float = 100e3, min_valid_m: float = 10.0,
                    max_gap_s: float = 12 * 3600.0) -> tuple[np.ndarray, np.ndarray]:
    """Fill stretches where the logged bit depth is not valid (below ``min_valid_m`` [m]: an
    uninitialised or reset depth counter, NaN) as a rig's depth tracker does: the bit moves only when
    the string moves on the hook.

    Each invalid stretch is walked backward from the first valid depth after it (else forward from the
    last valid depth before it), at most ``max_gap_s`` from that anchor.  A step takes the increment of
    the logged value itself where that moves as a counter does (both values finite and non-zero, a step
    below 3 m/s: a counter with a wrong or reset reference, which the rig advances only with the string
    on the hook, e.g. Volve's BITDEP before the crew sets it); else the block's (block up = bit up) when
    the string is on the hook at both ends of the step -- a hookload (nearest reading in time) more than
    ``on_hook_margin_N`` above ``tare_N``; else none.  A walk stops where the tracked depth would fall
    below ``min_valid_m`` (the bit at surface).  Returns (depth [m] at ``time_s``, tracked mask).
    """
    t = np.asarray(time_s, dtype=float)
    d = np.asarray(bit_depth_m, dtype=float).copy()
    tracked = np.zeros(t.size, bool)
    valid = np.isfinite(d) & (d >= min_valid_m)
    if valid.all() or not valid.any() or len(block_t_s) < 2:
        return d, tracked
    th = np.asarray(hookload_t_s, dtype=float)
    hv = np.asarray(hookload_N, dtype=float)
    okh = np.isfinite(th) & np.isfinite(hv)
    th, hv = th[okh], hv[okh]
    if th.size < 2:
        return d, tracked
    blk = np.interp(t, np.asarray(block_t_s, dtype=float), np.asarray(block_m, dtype=float))
    k = np.clip(np.searchsorted(th, t), 1, th.size - 1)
    near = np.where(np.abs(th[k - 1] - t) <= np.abs(th[k] - t), k - 1, k)
    on_hook = (hv[near] - tare_N) > on_hook_margin_N
    raw = np.asarray(bit_depth_m, dtype=float)

    def step(a: int, b: int) -> float:
        """Depth change [m] from sample a to sample b (adjacent)."""
        ca, cb = raw[a], raw[b]
        if np.isfinite(ca) and np.isfinite(cb) and ca != 0.0 and cb != 0.0 and abs(cb - ca) <= 3.0 * abs(t[b] - t[a]):
            return float(cb - ca)          # the rig's own counter (depth-like: + down)
        if on_hook[a] and on_hook[b]:
            return float(-(blk[b] - blk[a]))
        return 0.0
    i = 0
    n = t.size
    while i < n:
        if valid[i]:
            i += 1
            continue
        j = i
        while j < n and not valid[j]:
            j += 1
        # invalid stretch [i, j)
        if j < n:                      # backward from the valid sample j
            cur = d[j]
            for m in range(j - 1, i - 1, -1):
                if t[j] - t[m] > max_gap_s:
                    break
                if m + 1 < j:
                    cur = cur - step(m, m + 1)
                elif on_hook[m] and on_hook[m + 1]:   # the step onto the anchor: the block only
                    cur = cur + (blk[m + 1] - blk[m])
                if cur < min_valid_m:
                    break
                d[m] = cur
                tracked[m] = True
        elif i > 0:                    # forward from the valid sample i - 1
            cur = d[i - 1]
            for m in range(i, j):
                if t[m] - t[i - 1] > max_gap_s:
                    break
                if m - 1 >= i:
                    cur = cur + step(m - 1, m)
                elif on_hook[m] and on_hook[m - 1]:   # the step off the anchor: the block only
                    cur = cur - (blk[m] - blk[m - 1])
                if cur < min_valid_m:
                    break
                d[m] = cur
                tracked[m] = True
        i = j
    return d, tracked


def estimate_tare_from_slips(hookload_N: np.ndarray, in_slips: np.ndarray) -> float | None:
    """Travelling-equipment weight [N] read while the string is in the slips (median); None if no such sample."""
    h = np.asarray(hookload_N, dtype=float)[np.asarray(in_slips, bool)]
    h = h[np.isfinite(h)]
    return float(np.median(h)) if h.size else None


def initial_tare(sig: RigSignals) -> float:
    """First guess of the tare [N] before any state is known: the median of the lowest decile of hookloads.

    On a trip the string spends most of its time in the slips; the lowest readings are the block alone.
    """
    h = sig.hookload_N[np.isfinite(sig.hookload_N)]
    if h.size == 0:
        raise InputError("signals", "hookload_N", "all NaN", "expected some hookload readings")
    lo = np.quantile(h, 0.1)
    return float(np.median(h[h <= lo]))


def detect_states(sig: RigSignals, tare_N: float | None = None, *, string_weight_N: np.ndarray | None = None,
                  thresholds: StateThresholds = StateThresholds()) -> StateTrack:
    """Classify every sample (see the module docstring for the rules).

    ``string_weight_N``: the frictionless buoyed string weight below the hook at each sample's bit depth
    (from the model, w x TVD); the slips threshold is ``slips_fraction`` of it.  Without it the
    absolute ``slips_margin_N`` above the tare is used.
    """
    th = thresholds
    n = len(sig)
    tare = initial_tare(sig) if tare_N is None else float(tare_N)
    hk, bd = sig.hookload_N, sig.bit_depth_m
    rpm = np.nan_to_num(np.abs(sig.rpm), nan=0.0)
    v1, v2, v3 = _window_speeds(sig, max(th.settle_s, 1e-3), max(th.window_s, 1e-3))
    v = 0.5 * (v2 + v3)  # the velocity at the sample
    if string_weight_N is not None:
        sw = np.asarray(string_weight_N, dtype=float)
        thr = np.where(np.isfinite(sw), np.maximum(th.slips_fraction * sw, 0.2 * th.slips_margin_N), th.slips_margin_N)
    else:
        thr = np.full(n, th.slips_margin_N)
    code = np.full(n, CODE["static"], dtype=np.int64)
    wob = np.nan_to_num(sig.weight_on_bit_N, nan=0.0) if sig.weight_on_bit_N is not None else np.zeros(n)
    flow = np.nan_to_num(sig.flow_m3_per_s, nan=0.0) if sig.flow_m3_per_s is not None else np.zeros(n)
    if sig.hole_depth_m is not None:
        off = sig.hole_depth_m - bd  # a hole depth of 0 (or above the bit) is a missing value on rig logs
        on_bottom = np.isfinite(off) & (off < th.on_bottom_m) & (off > -th.on_bottom_m) & (sig.hole_depth_m > 0)
    else:
        on_bottom = np.zeros(n, bool)
    rot = rpm > th.rpm_min
    vv = np.nan_to_num(v, nan=0.0)
    moving = np.abs(vv) > th.v_min_m_per_s
    code[flow > th.flow_min_m3_per_s] = CODE["circulate"]
    code[rot] = CODE["rotate"]
    code[moving & (vv > 0)] = np.where(rot, CODE["ream_out"], CODE["trip_out"])[moving & (vv > 0)]
    code[moving & (vv < 0)] = np.where(rot, CODE["ream_in"], CODE["trip_in"])[moving & (vv < 0)]
    drilling = on_bottom & (wob > th.wob_min_N)
    code[drilling] = np.where(rot, CODE["drill_rotary"], CODE["drill_slide"])[drilling]
    slips = np.isfinite(hk) & (hk - tare < thr)
    code[slips] = CODE["in_slips"]
    code[~np.isfinite(hk) | ~np.isfinite(bd)] = CODE["unknown"]

    # steady motion
    r = th.steady_ratio
    V = np.vstack([v1, v2, v3])
    A = np.abs(V)
    with np.errstate(invalid="ignore"):
        same = np.all(np.sign(V) == np.sign(V[1]), axis=0) & (np.min(A, axis=0) > th.v_min_m_per_s)
        ratio_ok = np.min(A, axis=0) >= (1 - r) * np.max(A, axis=0)
        still = np.all(A <= th.v_min_m_per_s, axis=0)
    steady_move = same & ratio_ok & np.all(np.isfinite(V), axis=0)
    still = still & np.all(np.isfinite(V), axis=0)
    rp = np.concatenate([[rpm[0]], rpm[:-1]])
    rn = np.concatenate([rpm[1:], [rpm[-1]]])
    rpm_steady = (np.minimum(rp, rn) >= (1 - r) * np.maximum(rp, rn)) & (np.minimum(rp, rn) > th.rpm_min)
    steady = np.zeros(n, bool)
    is_move = np.isin(code, [CODE[s] for s in MOVING])
    steady[is_move] = steady_move[is_move]
    steady[is_move & np.isin(code, [CODE["ream_out"], CODE["ream_in"]])] &= rpm_steady[is_move & np.isin(code, [CODE["ream_out"], CODE["ream_in"]])]
    is_rot = code == CODE["rotate"]
    steady[is_rot] = (still & rpm_steady)[is_rot]
    is_drill = np.isin(code, [CODE["drill_rotary"], CODE["drill_slide"]])
    steady[is_drill] = True
    steady[code == CODE["drill_rotary"]] &= rpm_steady[code == CODE["drill_rotary"]]
    return StateTrack(code=code, steady=steady, velocity_m_per_s=v, tare_N=tare, thresholds=th)
