"""Verify's checks of the **spool** variant (DESIGN §5), which has no printed fixture:
the threading plan has steps, and the written ``string-path.json`` (read back from its
bytes) ties the knot.

Takes the arrangement (``spool``: the plan, :mod:`pipeline.arrangement.spool`), the export's
bytes, the diagram and the material (``string_diameter_mm``); gives the
:class:`~pipeline.artifacts.Verification`.
"""

from __future__ import annotations

import numpy as np

from pipeline.artifacts import Rejected, Verification


def verify_spool(arr, export=None, diagram=None, material=None) -> Verification | Rejected:
    """The spool plan has steps, and the written ``string-path.json`` (read back from its
    bytes) ties the knot: its top view has the signed Gauss code with every visit at its
    layer's height (:mod:`pipeline.spool_path`). A :class:`~pipeline.artifacts.Rejected`
    when not."""
    import json

    plan = arr.spool
    checks = (("threading steps", len(getattr(plan, "steps", ())), 1, "steps"),)
    if not getattr(plan, "steps", ()):
        return Rejected("verify", "spool", 0.0, "the spool plan has no steps")
    if export is not None and diagram is not None:
        from pipeline.geom.channel import top_view_fault
        from pipeline.spool_path import layer_heights

        doc = json.loads(export.file("string-path.json"))
        paths = [np.asarray(st["points"], dtype=np.float64) for st in doc["strands"]]
        fault = top_view_fault(paths, diagram.signed_code(), [st.visits for st in diagram.strands],
                               layer_heights(float(material.string_diameter_mm)), [st.id for st in diagram.strands])
        if fault:
            return Rejected("verify", "spool", 0.0, f"the spool plan's string path: {fault}")
        checks += (("string path's top view keeps the signed Gauss code, over passes raised", 1, 1, "bool"),)
    return Verification(variant="spool", checks=checks, min_wall_mm=0.0, min_axis_gap_mm=0.0)
