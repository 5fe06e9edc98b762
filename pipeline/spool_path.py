"""``string-path.json`` for spool-plan knots: the threaded loose string in 3D.

The spool plan lays the string by hand around the loose rods, with no channel to say
where it runs. The path written is the layout's loose string around the loose rods (the
plan curve the threading plan follows, in the layout's plan frame; not the taut one,
whose passes stacked on a shared rod coincide in plan), lying on the base plate: its centreline at half a string diameter above the plate (z = 0 on the
plate's top), raised by one diameter where it passes over, with ramps of
``RAMP_DIAMETERS`` string diameters on either side of a ``PLATEAU_DIAMETERS``-long top.
So every build's string, spool or channel, can be checked for its knot type the same
way: its top view has the signed Gauss code, and each visit is at the height of its
layer (:func:`pipeline.geom.channel.top_view_fault`; verify checks the written file).
"""

from __future__ import annotations

import numpy as np

RAMP_DIAMETERS = 2.0
MERGE_MM = 0.01  # pipeline.export.MIN_STEP_MM
PLATEAU_DIAMETERS = 1.0


def layer_heights(string_d: float) -> dict:
    """z (mm) of the centreline under ("bottom") and over ("top") at a crossing."""
    return {"bottom": 0.5 * string_d, "top": 1.5 * string_d}


def spool_string_path(layout, diagram, material) -> tuple:
    """((strand id, (n, 3) points mm), ...): the module docstring's path.

    Raises ValueError when two visits of one strand are too close for a ramp between
    them (an under visit would be lifted)."""
    from pipeline.geom.channel import layer_of
    from pipeline.geom.polyline import cumulative_length
    from pipeline.geom.topology import check_signed_code

    d = float(material.string_diameter_mm)
    z = layer_heights(d)
    plans = [np.asarray(p, dtype=np.float64) for p in layout.loose_strands]
    got = check_signed_code(plans, diagram.signed_code())
    if not got.ok:
        raise ValueError(f"the loose string lost the knot ({got.reason})")
    half, ramp = PLATEAU_DIAMETERS * d / 2, RAMP_DIAMETERS * d
    out = []
    for k, (p, ss) in enumerate(zip(plans, got.visit_s)):
        cum = cumulative_length(p)
        overs = [s for token, s in zip(diagram.strands[k].visits, ss) if layer_of(token) == "top"]
        unders = [s for token, s in zip(diagram.strands[k].visits, ss) if not layer_of(token) == "top"]
        for a in overs:
            for b in unders:
                if abs(a - b) < half + ramp:
                    raise ValueError(f"strand {diagram.strands[k].id}: an over and an under pass "
                                     f"{abs(a - b):.1f} mm apart along the string leave no room for a ramp")
        # insert the ramps' corners so the heights are exact where they change (not a point at
        # the visit itself: a vertex on the crossing makes the top view's contact degenerate, and
        # the plateau's own corners already keep the height exact there)
        keys = np.array(sorted({float(s) for a in overs for s in (a - half - ramp, a - half, a + half,
                                                                  a + half + ramp) if 0.0 < s < cum[-1]}))
        # the trace's own points near a corner go (the writer merges points 0.01 mm apart and
        # could keep the wrong one, leaving a visit a hair off its layer's height)
        far = np.ones(len(cum), dtype=bool) if not len(keys) else \
            np.min(np.abs(cum[:, None] - keys[None, :]), axis=1) > 4 * MERGE_MM
        far[0] = far[-1] = True
        s_all = np.union1d(cum[far], keys)
        xy = np.column_stack([np.interp(s_all, cum, p[:, 0]), np.interp(s_all, cum, p[:, 1])])
        lift = np.zeros(len(s_all))
        for a in overs:
            dist = np.abs(s_all - a)
            lift = np.maximum(lift, np.clip((half + ramp - dist) / ramp, 0.0, 1.0))
        out.append((diagram.strands[k].id, np.column_stack([xy, z["bottom"] + lift * (z["top"] - z["bottom"])])))
    return tuple(out)
