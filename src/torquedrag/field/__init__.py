"""Real rig data: WITSML 1.4.1.1 / CSV log readers and WITSML string/hole/trajectory objects.

``logs`` reads time/depth logs into :class:`~torquedrag.field.logs.Log` (SI, canonical
channel names); ``witsml_objects`` turns tubular, bhaRun, wbGeometry and trajectory objects
into a torquedrag scenario.  See docs/field.md.
"""
from .logs import CANONICAL, Log, read_logs  # noqa: F401
