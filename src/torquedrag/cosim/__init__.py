"""Co-simulation: the fixed-step fmpy master (:mod:`.master`, the only fmpy importer) and its
``[cosim]`` scenario table (:mod:`.schedule`).  The string models the TorqueDrag FMU runs (the
quasi-static stepper and the elastic string in time) live in :mod:`torquedrag.dynamics`.
"""
