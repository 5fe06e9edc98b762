"""Stage previews as SVG: each stage's drawings, in one module per stage (DESIGN §4
``previews/*.svg``), and the table that says which belong to which stage.

Pure functions from artifacts to SVG bytes; the export stage writes them all, and
``knotfix show <knot> <stage> --svg FILE`` one stage's. Every drawing has a scale bar,
a legend of exactly the kinds of element it drew (:meth:`pipeline.svg.Frame.define`)
and a caption computed from the same data.
"""

from __future__ import annotations

# stage → (the artifacts its drawings read besides its own, the drawing function's module)
PREVIEWS = {"diagram": ((), "diagram"), "rods": (("diagram",), "rods"), "curve": (("rods",), "curve"),
            "layout": ((), "layout"), "arrangement": (("layout",), "arrangement"), "drive": ((), "drive")}


def needs(stage: str) -> tuple:
    """The other artifacts ``stage``'s drawings read."""
    return PREVIEWS[stage][0]


def draw(stage: str, values: dict, title: str) -> dict:
    """``{"previews/<name>.svg": bytes}``: the drawings of ``stage``'s artifact
    (``values[stage]``, with the artifacts :func:`needs` names), captioned with
    ``title``; empty when the artifact has nothing to draw (no drive)."""
    v = values[stage]
    if stage == "diagram":
        from pipeline.previews.diagram import diagram_svg

        return {"previews/diagram.svg": diagram_svg(v, title)}
    if stage == "rods":
        from pipeline.previews.rods import rods_svg

        return {"previews/rods.svg": rods_svg(v, values["diagram"], title)}
    if stage == "curve":
        from pipeline.previews.curve import curve_svg

        return {"previews/curve.svg": curve_svg(v, values["rods"], title)}
    if stage == "layout":
        from pipeline.previews.layout import layout_svg, occlusion_svg, pull_svg

        return {"previews/layout.svg": layout_svg(v, title), "previews/pull.svg": pull_svg(v, title),
                "previews/occlusion.svg": occlusion_svg(v, title)}
    if stage == "arrangement":
        if v.variant == "spool":
            from pipeline.previews.spool import spool_svg

            return {"previews/spool.svg": spool_svg(v.spool, values["layout"], title)}
        from pipeline.previews.arrangement import arrangement_svg

        return {"previews/arrangement.svg": arrangement_svg(v, title)}
    if stage == "drive":
        if v.mechanism == "none":
            return {}
        from pipeline.previews.drive import drive_svg

        return {"previews/drive.svg": drive_svg(v, title)}
    raise KeyError(stage)
