"""Build-time FMI tooling (no fmpy, no pythonfmu imported here).

- :mod:`.modeldescription`: turns pythonfmu's modelDescription.xml into one a tool can trust
  (units and ``<UnitDefinitions>``, ``initial="calculated"`` outputs in ``<InitialUnknowns>``,
  output dependencies, min/max, Enumeration types), from the adapter's declarations.
- :mod:`.ssp`: writes the whole rig as an SSP 1.0 archive (SystemStructure.ssd).
- :func:`parameter_starts`: the TorqueDrag parameter values a scenario implies (the FMU's start values).

See docs/fmu.md.
"""
from __future__ import annotations


def parameter_starts(stepper) -> dict:
    """TorqueDrag FMU parameter values of a prepared ``StringStepper`` (its scenario, its overrides).

    For ``StringStepper.from_scenario(scenario)`` these reproduce the scenario when nobody sets them:

    friction_factor: the scenario's friction factor (its length-weighted mean over [0, TD] when the
    hole has several intervals) [1]; block_weight [N]; initial_bit_depth: operation.bit_depth_m, else
    TD [m]; node_spacing: the grid spacing the scenario's [model] gives [m]; model: 'stiff'/'soft';
    total_depth: TD [m].
    """
    st = stepper
    fr = st.scenario.hole.friction
    td = st.total_depth_m
    if len(fr.mu) == 1:
        mu = fr.mu[0]
    else:
        edges = list(fr.top_md_m) + [td]
        mu = sum(m * max(min(b, td) - min(a, td), 0.0) for m, a, b in zip(fr.mu, edges, edges[1:])) / td
    return {"friction_factor": float(mu), "block_weight": float(st.block_weight_N),
            "initial_bit_depth": float(st.bit_depth_m), "node_spacing": float(st.node_spacing_m),
            "model": str(st.model), "total_depth": float(td)}
