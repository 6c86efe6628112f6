"""Unit conversions to SI, used only at the edges (file readers, scenario keys, CLI).

Field units: 1 ft = 0.3048 m, 1 in = 0.0254 m, 1 lbf = 4.4482216152605 N (1 klbf = 4448.2216 N),
1 ft·lbf = 1.3558179 N·m, 1 lbf/ft = 14.5939 N/m, 1 ppg (lb/US gal) = 119.826427 kg/m³,
1 sg = 1000 kg/m³, 1 psi = 6894.757 Pa.
"""
from __future__ import annotations

import math
import re

FT = 0.3048  # m
INCH = 0.0254  # m
LBF = 4.4482216152605  # N
KLBF = 1e3 * LBF  # N
LBF_FT = LBF * FT  # N m
KFT_LBF = 1e3 * LBF_FT  # N m
LB_PER_FT = 0.45359237 / FT  # kg/m
LBF_PER_FT = LBF / FT  # N/m per lbf/ft (the "lb/ft" of a pipe's weight)
PPG = 119.826427  # kg/m3 per lb/US gal
SG = 1000.0  # kg/m3 per specific gravity unit
LB_PER_FT3 = 0.45359237 / FT ** 3  # kg/m3
PSI = LBF / INCH ** 2  # Pa
KSI = 1e3 * PSI  # Pa
G = 9.80665  # m/s2, standard gravity
RPM = 2.0 * 3.141592653589793 / 60.0  # rad/s per rev/min
M_PER_H = 1.0 / 3600.0  # m/s
FT_PER_H = FT / 3600.0  # m/s
FT_PER_MIN = FT / 60.0  # m/s

#: length unit names accepted in file headers and WITSML ``uom`` attributes -> metres per unit
LENGTH_UNITS = {"m": 1.0, "ft": FT, "usft": 1200.0 / 3937.0, "in": INCH}
#: angle unit names -> radians per unit
ANGLE_UNITS = {"deg": 3.141592653589793 / 180.0, "dega": 3.141592653589793 / 180.0, "rad": 1.0}

#: quantity kind -> unit written after a number on the command line ("50klbf") -> SI per unit
CLI_UNITS = {
    "length": {"m": 1.0, "ft": FT, "in": INCH},
    "force": {"N": 1.0, "kN": 1e3, "lbf": LBF, "klbf": KLBF},
    "torque": {"Nm": 1.0, "N.m": 1.0, "kNm": 1e3, "kN.m": 1e3, "ft.lbf": LBF_FT, "ftlbf": LBF_FT,
               "kft.lbf": KFT_LBF, "kftlbf": KFT_LBF},
    "speed": {"m/s": 1.0, "m/h": M_PER_H, "ft/h": FT_PER_H, "ft/min": FT_PER_MIN},
}
_QUANTITY = re.compile(r"\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*([A-Za-z][A-Za-z./]*)?\s*")


def parse_quantity(text: str, kind: str, default_unit: str) -> float:
    """SI value of ``"50000"``, ``"50klbf"``, ``"12000 ft"``: a number with an optional unit of ``kind``.

    A bare number is in ``default_unit``.  Raises ValueError with the accepted units.
    """
    table = CLI_UNITS[kind]
    m = _QUANTITY.fullmatch(str(text))
    if not m:
        raise ValueError(f"expected a number with an optional unit ({', '.join(table)}), e.g. 5{default_unit}")
    unit = m.group(2) or default_unit
    if unit not in table:
        low = {k.lower(): k for k in table}
        if unit.lower() not in low:
            raise ValueError(f"unknown {kind} unit {unit!r}; expected one of {', '.join(table)}")
        unit = low[unit.lower()]
    v = float(m.group(1)) * table[unit]
    if not math.isfinite(v):
        raise ValueError("expected a finite number")
    return v


#: SI key suffix -> (field suffix, SI per field unit), longest suffix first (see :func:`to_field_units`)
FIELD_KEY_UNITS = (
    ("_N_per_m", "_lbf_per_ft", LBF_PER_FT),
    ("_m_per_s", "_ft_per_min", FT_PER_MIN),
    ("_m_per_h", "_ft_per_h", FT_PER_H),
    ("_kg_per_m3", "_ppg", PPG),
    ("_Nm", "_kft_lbf", KFT_LBF),
    ("_Pa", "_psi", PSI),
    ("_N", "_klbf", KLBF),
    ("_m", "_ft", FT),
)


def field_key(key: str) -> tuple[str, float] | None:
    """(field-unit key, SI per field unit) for an SI key like ``hookload_N``, or None (no unit in the key)."""
    for si, field, f in FIELD_KEY_UNITS:
        if key.endswith(si):
            return key[: -len(si)] + field, f
    return None


def to_field_units(d: dict, md_lists: tuple[str, ...] = ("buckling",)) -> dict:
    """A JSON-ready dict with SI keys (``hookload_N``) renamed and converted to field units
    (``hookload_klbf``, ``surface_torque_kft_lbf``, ``bit_depth_ft``, ...).

    Keys without a unit suffix are kept; ``md_lists`` name keys holding MD intervals [m] in lists
    or dicts of lists (the buckling intervals), converted to ft and renamed ``<key>_md_ft``.
    """
    def conv(v, f):
        if isinstance(v, bool) or v is None:
            return v
        if isinstance(v, (int, float)):
            return v / f if math.isfinite(v) else v
        if isinstance(v, (list, tuple)):
            return [conv(x, f) for x in v]
        if isinstance(v, dict):
            return {k: conv(x, f) for k, x in v.items()}
        return v

    out = {}
    for k, v in d.items():
        if k in md_lists:
            out[f"{k}_md_ft"] = conv(v, FT)
            continue
        fk = field_key(k)
        if fk is None or isinstance(v, str):
            out[k] = v
        else:
            out[fk[0]] = conv(v, fk[1])
    return out
