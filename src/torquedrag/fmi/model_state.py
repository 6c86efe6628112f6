"""FMU state of an adapter that holds a model's state and parameter dataclasses (no pythonfmu imported).

The rig adapters (fmu_src/drawworks.py, fmu_src/top_drive.py) keep the model as frozen dataclasses
``_state`` and ``_params`` plus a ``_failure`` text; their FMU state (fmi2GetFMUstate /
fmi2SerializeFMUstate) is pythonfmu's variables plus those, as JSON-serialisable dicts.
"""
from __future__ import annotations

from dataclasses import asdict


class ModelFmuState:
    """Mixin before ``Fmi2Slave``: set ``_state_type`` and ``_params_type`` to the model's dataclasses."""

    _state_type = None
    _params_type = None

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_model_state"] = None if self._state is None else asdict(self._state)
        state["_model_params"] = None if self._params is None else asdict(self._params)
        state["_failure"] = self._failure
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        model_state, params = state.pop("_model_state", None), state.pop("_model_params", None)
        self._failure = state.pop("_failure", None)
        super()._set_fmu_state(state)
        self._state = None if model_state is None else self._state_type(**model_state)
        self._params = None if params is None else self._params_type(**params)
