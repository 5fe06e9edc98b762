"""The channel's statistics: length and turns against the thesis' test rig (§4.1), bends,
air inlets."""

from __future__ import annotations

import math

from pipeline.artifacts import ChannelStats, TestRig

RIG_LENGTH_MM, RIG_TURNS, RIG_MODULE_MM = 1500.0, 12, 470.0  # thesis §4.1 test rig


def channel_stats(route, dim, m) -> ChannelStats:
    """The channel's :class:`~pipeline.artifacts.ChannelStats` of ``route`` (its 3D paths
    and plan runs, mm), the block's dimensions ``dim`` and the solids' plan ``m`` (its air
    inlets)."""
    from pipeline.geom import channel as ch

    lengths = [ch.path_length(p) for p in route.path3d]
    vertical_bends = 2 * len(route.sections)
    plan_turn = sum(ch.turning_deg(r.points) for r in route.runs)
    min_r = min((ch.min_plan_radius(r.points) for r in route.runs), default=math.inf)
    total = float(sum(lengths))
    turns = vertical_bends + plan_turn / 90.0
    return ChannelStats(
        channel_length_mm=tuple(round(x, 3) for x in lengths), channel_length_total_mm=round(total, 3),
        vertical_bends=vertical_bends, plan_turning_deg=round(plan_turn, 3), turns_90_equivalent=round(turns, 3),
        turns_per_470_mm=round(turns * RIG_MODULE_MM / total, 3) if total else 0.0,
        rig=TestRig(travel_mm=RIG_LENGTH_MM, turns_per_470_mm=RIG_TURNS),
        min_plan_radius_mm=round(min_r, 3) if math.isfinite(min_r) else None,
        bend_radius_mm=round(dim.R, 3), slider_min_radius_mm=round(dim.r_slider, 3),
        air_inlets=sum(1 for i in m["inlets"] if i["kind"] == "air"))
