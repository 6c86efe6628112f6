"""Plausibility checks on inputs: values that parse but are almost certainly a unit or typing mistake.

Each check has a name (:data:`CHECKS`).  An implausible value raises
:class:`ImplausibleInputError` (an :class:`~torquedrag.errors.InputError`: one line naming the
field, the value and the fix) unless the user says the value is meant, by naming the check in
the scenario (``[checks] accept_implausible = ["mud_density"]``, or ``true`` for all) or on the
command line (``--accept-implausible mud_density,survey_dogleg`` or ``all``).  An accepted
check still warns (:class:`ImplausibleWarning`).
"""
from __future__ import annotations

import warnings
from typing import Iterable

from .errors import InputError

#: check name -> what it catches
CHECKS = {
    "mud_density": "mud density outside 500-2700 kg/m3 (4.2-22.5 ppg): sg or ppg written under a kg/m3 key",
    "string_units": "pipe diameters above 1 m (inches under _m) or a weight per length far from the steel "
                    "weight of its cross-section (lb/ft under N/m)",
    "survey_units": "survey angles that only make sense in radians, or depths (> 15 km) that only make sense "
                    "in feet",
    "survey_dogleg": "a survey dogleg above 30 deg/30 m, or a single station that jumps out of a smooth path "
                     "and back (a typing error)",
    "friction_intervals": "a [[friction.interval]] that starts at or below TD (never used)",
    "shoe": "hole.shoe_md_m below TD, or not at a friction break of [[friction.interval]]",
    "measured_units": "measured hookloads/torques out of any rig's range or far from the model at the "
                      "start friction (N under a _kN header, ...)",
}

ALL = "all"


class ImplausibleInputError(InputError):
    """A value that is valid but almost certainly wrong (name the check to accept it)."""

    def __init__(self, where: str, field: str, value: object, expected: str, check: str):
        self.check = check
        super().__init__(where, field, value, f"{expected} (if the value is meant: checks.accept_implausible = "
                                              f"[\"{check}\"] in the scenario, or --accept-implausible {check})")


class ImplausibleWarning(UserWarning):
    """An implausible value the user accepted."""


def normalise(accept, where: str = "checks.accept_implausible") -> frozenset[str]:
    """Check names from ``True``/``False``, ``"all"``, ``"a,b"`` or a sequence; unknown names are errors."""
    if accept is None or accept is False:
        return frozenset()
    if accept is True:
        return frozenset(CHECKS)
    if isinstance(accept, str):
        items = [s.strip() for s in accept.split(",") if s.strip()]
    else:
        try:
            items = [str(s).strip() for s in accept]
        except TypeError:
            raise InputError(where, "accept_implausible", accept,
                             "expected true/false or a list of check names") from None
    out = set()
    for s in items:
        if s == ALL:
            out |= set(CHECKS)
        elif s in CHECKS:
            out.add(s)
        else:
            raise InputError(where, "accept_implausible", s,
                             f"unknown check; expected '{ALL}' or some of {', '.join(CHECKS)}")
    return frozenset(out)


def implausible(accepted: Iterable[str], check: str, where: str, field: str, value: object, expected: str,
                stacklevel: int = 2) -> None:
    """Raise :class:`ImplausibleInputError`, or warn when ``check`` is in ``accepted``."""
    if check not in CHECKS:  # pragma: no cover - programming error
        raise KeyError(check)
    if check in accepted:
        warnings.warn(ImplausibleWarning(f"{where}: {field} = {value!r}: {expected} (accepted: {check})"),
                      stacklevel=stacklevel + 1)
        return
    raise ImplausibleInputError(where, field, value, expected, check)
