"""Rewrite pythonfmu's FMI 2.0 modelDescription.xml into one a tool can trust (build time only).

Everything comes from data, so a new variable needs no change here:

- **unit**: parsed from the description's trailing ``[unit]`` (the project convention). The unit is a
  product of known symbols with integer powers, ``.`` between factors and one optional ``/``
  (``N.m``, ``m/s``, ``kg.m2``, ``N.m.s/rad``, ``rpm``); every unit used gets a ``<Unit>`` with its
  SI ``<BaseUnit>`` exponents and factor in ``<UnitDefinitions>``. ``[1]`` is dimensionless: Real
  variables get ``unit="1"``, other types none.
- **initial**: outputs become ``initial="calculated"`` (no start value; pythonfmu 0.7 writes
  ``exact`` + ``start="0"``), as do calculated parameters; both are listed in
  ``<ModelStructure><InitialUnknowns>``.
- **dependencies** of each output (``<Outputs>``): the adapter's ``FMI_DECLARATIONS["dependencies"]``
  maps an output to the inputs that change it *without* a doStep (direct feedthrough at one
  communication point); an output it does not name depends on all inputs (the safe default).
  ``dependenciesKind`` is ``dependent`` for each.
- **min/max/nominal**: ``FMI_DECLARATIONS["ranges"]``; a value ``"manifest:KEY"`` is read from the
  FMU's ``fmu_manifest.json`` (scenario-dependent bounds such as TD).
- **Enumeration**: ``FMI_DECLARATIONS["enumerations"]`` maps an Integer variable to
  ``[type name, [[item name, value, description], ...]]``; it becomes ``<Enumeration declaredType>``
  (accessed with fmi2Get/SetInteger) with a ``<SimpleType>`` in ``<TypeDefinitions>``.

Unit definitions: the FMI 2.0 standard, section 2.2.2 (``BaseUnit`` exponents of kg, m, s, A, K,
mol, cd, rad and ``factor``, ``value_SI = factor * value + offset``).
"""
from __future__ import annotations

import math
import re
from typing import Any, Mapping
from xml.etree import ElementTree as ET

#: symbol -> (factor to SI, {base unit: exponent})
SYMBOLS: dict[str, tuple[float, dict[str, int]]] = {
    "kg": (1.0, {"kg": 1}), "g": (1e-3, {"kg": 1}), "m": (1.0, {"m": 1}), "s": (1.0, {"s": 1}),
    "min": (60.0, {"s": 1}), "h": (3600.0, {"s": 1}), "rad": (1.0, {"rad": 1}), "K": (1.0, {"K": 1}),
    "A": (1.0, {"A": 1}), "N": (1.0, {"kg": 1, "m": 1, "s": -2}), "Pa": (1.0, {"kg": 1, "m": -1, "s": -2}),
    "J": (1.0, {"kg": 1, "m": 2, "s": -2}), "W": (1.0, {"kg": 1, "m": 2, "s": -3}), "Hz": (1.0, {"s": -1}),
    "deg": (math.pi / 180.0, {"rad": 1}),
    # revolutions per minute, an angular speed: 1 rpm = 2 pi / 60 rad/s
    "rpm": (2.0 * math.pi / 60.0, {"rad": 1, "s": -1}),
}
_BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
_UNIT_AT_END = re.compile(r"\[([^\[\]]+)\]\s*$")
_FACTOR = re.compile(r"^([A-Za-z]+)(-?\d+)?$")
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


class ModelDescriptionError(ValueError):
    """A declaration or description cannot be turned into a valid modelDescription (names the variable)."""


def unit_of(description: str | None) -> str | None:
    """The unit in the trailing ``[...]`` of a description, or None."""
    m = _UNIT_AT_END.search(description or "")
    return m.group(1).strip() if m else None


def parse_unit(unit: str) -> tuple[float, dict[str, int]]:
    """(factor, SI base-unit exponents) of a unit string such as ``N.m.s/rad``; ``1`` is dimensionless."""
    parts = unit.split("/")
    if len(parts) > 2:
        raise ModelDescriptionError(f"unit {unit!r}: at most one '/' (write N.m.s/rad, not N/m/s)")
    factor, exps = 1.0, {}
    for sign, part in zip((1, -1), parts):
        for tok in part.split("."):
            tok = tok.strip()
            if tok == "1":
                continue
            m = _FACTOR.match(tok)
            if not m or m.group(1) not in SYMBOLS:
                raise ModelDescriptionError(
                    f"unit {unit!r}: unknown factor {tok!r}; known symbols: {', '.join(sorted(SYMBOLS))} "
                    "(optionally with an integer power, e.g. m2), joined by '.' and one '/'")
            f, e = SYMBOLS[m.group(1)]
            p = sign * int(m.group(2) or 1)
            factor *= f ** p
            for b, x in e.items():
                exps[b] = exps.get(b, 0) + x * p
    return factor, {b: x for b, x in exps.items() if x}


def _resolve(value, manifest: Mapping[str, Any], where: str):
    if isinstance(value, str) and value.startswith("manifest:"):
        key = value[len("manifest:"):]
        node: Any = manifest
        for k in key.split("."):
            if not isinstance(node, Mapping) or k not in node:
                raise ModelDescriptionError(f"{where}: {value!r}: the FMU manifest has no {key!r}")
            node = node[k]
        return node
    return value


def rewrite(xml: bytes | str, declarations: Mapping[str, Any] | None = None,
            manifest: Mapping[str, Any] | None = None) -> bytes:
    """The trusted modelDescription for pythonfmu's ``xml`` and the adapter's ``FMI_DECLARATIONS``."""
    decl = dict(declarations or {})
    unknown = set(decl) - {"dependencies", "ranges", "enumerations"}
    if unknown:
        raise ModelDescriptionError(f"FMI_DECLARATIONS: unknown keys {sorted(unknown)} "
                                    "(expected dependencies, ranges, enumerations)")
    manifest = manifest or {}
    root = ET.fromstring(xml)
    mv = root.find("ModelVariables")
    svs = list(mv.iter("ScalarVariable"))
    by_name = {v.get("name"): v for v in svs}
    index = {v.get("name"): i + 1 for i, v in enumerate(svs)}
    for key in ("dependencies", "ranges", "enumerations"):
        for name in decl.get(key, {}):
            if name not in by_name:
                raise ModelDescriptionError(f"FMI_DECLARATIONS[{key!r}]: no variable {name!r}")

    units: dict[str, tuple[float, dict[str, int]]] = {}
    enums = decl.get("enumerations", {})
    for v in svs:
        name = v.get("name")
        typ = next(c for c in v if c.tag in _TYPES)
        u = unit_of(v.get("description"))
        if u is None:
            raise ModelDescriptionError(f"{name}: the description must end with its unit in brackets, e.g. '[N]'")
        parsed = parse_unit(u)
        if typ.tag == "Real":
            typ.set("unit", u)
            units[u] = parsed
        elif parsed != (1.0, {}):
            raise ModelDescriptionError(f"{name}: a {typ.tag} variable must be dimensionless ([1]), not [{u}]")
        if name in enums:
            if typ.tag != "Integer":
                raise ModelDescriptionError(f"{name}: only an Integer variable can become an Enumeration")
            typ.tag = "Enumeration"
            typ.set("declaredType", str(enums[name][0]))
        if name in decl.get("ranges", {}):
            for k, val in decl["ranges"][name].items():
                if k not in ("min", "max", "nominal"):
                    raise ModelDescriptionError(f"{name}: range key {k!r} (expected min, max, nominal)")
                if typ.tag not in ("Real", "Integer", "Enumeration") or (k == "nominal" and typ.tag != "Real"):
                    raise ModelDescriptionError(f"{name}: {k} is not allowed on a {typ.tag} variable")
                x = _resolve(val, manifest, f"{name}.{k}")
                typ.set(k, repr(float(x)) if typ.tag == "Real" else str(int(x)))
        causality = v.get("causality", "local")
        if causality in ("output", "calculatedParameter") and v.get("initial", "calculated") != "approx":
            v.set("initial", "calculated")
            typ.attrib.pop("start", None)
        if typ.tag in ("Real", "Integer") and "start" in typ.attrib:
            lo, hi, s = typ.get("min"), typ.get("max"), float(typ.get("start"))
            if (lo is not None and s < float(lo)) or (hi is not None and s > float(hi)):
                raise ModelDescriptionError(f"{name}: start {typ.get('start')} outside [{lo}, {hi}]")

    # <UnitDefinitions> and <TypeDefinitions> go after <CoSimulation> (FMI 2.0 schema order)
    pos = [i for i, c in enumerate(root) if c.tag in ("ModelExchange", "CoSimulation")][-1] + 1
    for old in root.findall("UnitDefinitions") + root.findall("TypeDefinitions"):
        root.remove(old)
    extra = []
    if units:
        ud = ET.Element("UnitDefinitions")
        for u in sorted(units):
            f, e = units[u]
            el = ET.SubElement(ud, "Unit", name=u)
            attrs = {b: str(e[b]) for b in _BASE_ORDER if e.get(b)}
            if f != 1.0:
                attrs["factor"] = repr(f)
            ET.SubElement(el, "BaseUnit", attrs)
        extra.append(ud)
    if enums:
        td = ET.Element("TypeDefinitions")
        for tname, items in sorted({str(t): it for t, it in enums.values()}.items()):
            st = ET.SubElement(td, "SimpleType", name=tname)
            en = ET.SubElement(st, "Enumeration")
            for item in items:
                iname, ival, idesc = (list(item) + [None])[:3]
                a = {"name": str(iname), "value": str(int(ival))}
                if idesc:
                    a["description"] = str(idesc)
                ET.SubElement(en, "Item", a)
        extra.append(td)
    for k, el in enumerate(extra):
        root.insert(pos + k, el)

    # <ModelStructure>: Outputs with dependencies, InitialUnknowns
    ms = root.find("ModelStructure")
    if ms is None:
        ms = ET.SubElement(root, "ModelStructure")
    for c in list(ms):
        ms.remove(c)
    inputs = [v.get("name") for v in svs if v.get("causality") == "input"]
    deps = decl.get("dependencies", {})
    outputs = [v for v in svs if v.get("causality") == "output"]
    if outputs:
        on = ET.SubElement(ms, "Outputs")
        for v in outputs:
            name = v.get("name")
            srcs = deps.get(name, inputs)
            bad = [s for s in srcs if s not in inputs]
            if bad:
                raise ModelDescriptionError(f"FMI_DECLARATIONS['dependencies'][{name!r}]: {bad} are not inputs")
            ids = sorted(index[s] for s in srcs)
            ET.SubElement(on, "Unknown", index=str(index[name]), dependencies=" ".join(map(str, ids)),
                          dependenciesKind=" ".join("dependent" for _ in ids))
    initial = [v for v in svs if v.get("initial") in ("approx", "calculated")
               and v.get("causality") in ("output", "calculatedParameter")]
    if initial:
        iu = ET.SubElement(ms, "InitialUnknowns")
        for v in initial:
            ET.SubElement(iu, "Unknown", index=str(index[v.get("name")]))
    ET.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"
