"""The assembly sheet's sections as reportlab flowables (:mod:`pipeline.sheet.pdf` lays
them out). Every number comes from the artifacts or from :class:`pipeline.sheet.stage.Sheet`'s
tables, which the manifest and the build README use too. All lengths in mm.
"""

from __future__ import annotations

from pipeline.sheet import pdf as P

SERIES_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2")


def _heading(text, st, level="h1"):
    from reportlab.platypus import Paragraph

    return Paragraph(P.esc(text), st[level])


def _para(text, st, style="body"):
    from reportlab.platypus import Paragraph

    return Paragraph(P.esc(text), st[style])


def _figure(previews, name, st, w, h, caption=None):
    from reportlab.platypus import KeepTogether, Spacer

    out = [P.svg_figure(previews[name], w, h)]
    if caption:
        out.append(_para(caption, st, "caption"))
    out.append(Spacer(1, 6))
    return KeepTogether(out)


def gauss_text(strand) -> str:
    """A strand's Gauss code as the knot file writes it: ``1+ 2- 3+r``."""
    hand = {0: "", 1: "r", -1: "l"}
    return " ".join(f"{v.label}{'+' if v.over else '-'}{hand[v.hand]}" for v in strand.gauss)


def title_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak, Spacer

    k, s = ctx["knot"], ctx["sheet"]
    out = [_para(k.title, st, "title"),
           _para(f"Knot-tying fixtures for: {k.title} ({k.name}), designed by {ctx['generator']} after "
                 "W. Wang, Constraint-based robot knot tying (2016). This sheet is what a print shop and an "
                 "assembler need: what to print, what to buy, how it goes together and how the knot is tied.", st),
           Spacer(1, 8)]
    rows = [("what", "value")] + [(a, b) for a, b in s.summary]
    out.append(P.table(rows, [150, P.frame_size()[0] - 150], st))
    out.append(Spacer(1, 10))
    out.append(_para("Contents", st, "h2"))
    out += [_para(h, st) for h in P.SECTIONS]
    out.append(PageBreak())
    return out


def knot_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak

    k, d = ctx["knot"], ctx["diagram"]
    w, h = P.frame_size()
    out = [_heading(P.SECTIONS[0], st),
           _figure(ctx["previews"], "previews/diagram.svg", st, w, h * 0.55,
                   "The traced drawing with its crossing labels (over strand drawn unbroken).")]
    rows = [("strand", "Gauss code (label, + over / − under, r/l handedness)")]
    rows += [(s.id, gauss_text(s)) for s in k.strands]
    out.append(P.table(rows, [50, w - 50], st))
    units = "; ".join(f"{'atomic' if u.atomic else 'composite'}: crossings {', '.join(map(str, u.labels))}"
                      for u in d.units) or "none"
    out.append(_para(f"{len(d.crossings)} crossings, {len(d.cells)} cells, {len(d.units)} knot units ({units}), "
                     f"{len(d.strands)} strand{'s' if len(d.strands) != 1 else ''}.", st))
    out.append(PageBreak())
    out.append(_para("Rods and the taut string (analysis)", st, "h2"))
    for name, caption in (("previews/rods.svg", "A rod per cell, the subset kept, doubled and stationary rods "
                                                "(thesis §4.3.3)."),
                          ("previews/curve.svg", "The taut string among the rods: segments, arcs and wrap angles "
                                                 "(§4.2).")):
        if name in ctx["previews"]:
            out.append(_figure(ctx["previews"], name, st, w, h * 0.42, caption))
    out.append(PageBreak())
    return out


def layout_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak

    lay = ctx["layout"]
    w, h = P.frame_size()
    out = [_heading(P.SECTIONS[1], st),
           _figure(ctx["previews"], "previews/layout.svg", st, w, h * 0.5,
                   "Rods at their loose and tight positions, the loose and tight curves and the tracks.")]
    if lay.constraints:
        rows = [("from", "to", "target mm", "achieved mm", "error %", "how")]
        rows += [(a, b, f"{t:g}", f"{x:.2f}", f"{round(e, 2) + 0.0:.2f}", hw)  # + 0.0: no "-0.00"
                 for a, b, t, x, e, hw in lay.constraints]
        out += [_para("Constraints", st, "h2"), P.table(rows, [50, 50, 60, 65, 50, w - 275], st),
                _para("Measured along the taut string with its passes stacked as they lie, the outer on the "
                      f"inner: {lay.stacking}.", st)]
    out.append(_para("Tightening order", st, "h2"))
    groups = "; ".join(f"group {i + 1}: rods {', '.join(map(str, m))} finish at t = {t:.2f}"
                       for i, (t, m) in enumerate(lay.groups)) or "no moving rods"
    out.append(_para(f"{groups}. {lay.order_note}", st))
    powered = ", ".join(map(str, lay.low_tension_rods))
    out.append(_para(f"Powered rods: {powered} (the string's tension there falls below the set share; a motor or "
                     "a hand should turn them)." if powered else
                     "Powered rods: none (the string's tension carries every rod).", st))
    out.append(_para(f"Pull: {lay.loose_length_mm:.1f} mm of string loose, {lay.tight_length_mm:.1f} mm tight, "
                     f"{lay.pull_length_mm:.1f} mm pulled in.", st))
    if "previews/pull.svg" in ctx["previews"]:
        out.append(_figure(ctx["previews"], "previews/pull.svg", st, w, h * 0.3,
                           "The pull schedule: rope length along the tightening motion."))
    if "previews/occlusion.svg" in ctx["previews"]:
        out.append(_figure(ctx["previews"], "previews/occlusion.svg", st, w, h * 0.35,
                           "Occlusion removal (thesis Fig 4.14): the vertical elements on the cut axis (analysis)."))
    out.append(PageBreak())
    return out


def arrangement_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak

    from pipeline.sheet.figures import threading_panels

    a = ctx["arrangement"]
    w, h = P.frame_size()
    out = [_heading(P.SECTIONS[2], st)]
    if a.variant == "spool":
        out.append(_para("No arrangement fixture fits this knot: the string is arranged by the numbered threading "
                         f"plan below, carried on a ⌀{a.spool.spool_diameter_mm:g} mm spool.", st))
        out.append(_figure(ctx["previews"], "previews/spool.svg", st, w, h * 0.6, "The threading plan."))
        out.append(_para("Step by step", st, "h2"))
        out.append(_para("Each drawing: the string laid so far (dark), this group's stretch (orange), what is "
                         "still to lay (light), the rods at their loose positions, and each step's number where it "
                         "happens (re-grasps of the spool in red).", st, "small"))
        out.append(_grid(threading_panels(ctx["layout"], a.spool, P.FONT), w, 2))
        rows = [("step", "strand", "kind", "what to do")]
        rows += [(s.index, s.strand, s.kind, s.text) for s in a.spool.steps]
        out.append(P.table(rows, [30, 40, 45, w - 115], st))
        out.append(PageBreak())
        return out
    x, y, z = a.block_mm
    out.append(_figure(ctx["previews"], "previews/arrangement.svg", st, w, h * 0.55,
                       f"The {a.variant} fixture: plan and elevations; block {x:.1f} × {y:.1f} × {z:.1f} mm, "
                       f"channel {a.channel_mm:g} mm square."))
    out.append(_para("Removal order", st, "h2"))
    first = [n for n in a.removal_notes if not n[:1].isdigit()]
    if first:
        out.append(_para(" ".join(first) + " Then, in order (each piece by its moves, the string stays):", st))
    rows = [("order", "part", "moves (dx, dy, dz) mm")]
    for p in sorted((p for p in a.parts if p.removal_order > 0), key=lambda p: (p.removal_order, p.name)):
        moves = " then ".join(f"({m[0]:.1f}, {m[1]:.1f}, {m[2]:.1f})" for m in p.moves)
        rows.append((p.removal_order, p.name, moves))
    out.append(P.table(rows, [40, 120, w - 160], st))
    out.append(_removal_grid(a, w))
    inlets = [i for i in a.inlets if i.get("kind") in ("inlet", "outlet", "air")]
    if inlets:
        out.append(_para("Air inlets and fittings", st, "h2"))
        rows = [("kind", "strand", "where (mm)", "fitting")]
        for i in inlets:
            pt = ", ".join(f"{v:.1f}" for v in i["point"])
            fit = {"inlet": f"inlet-fitting-{i['strand'] + 1}, 6/4 mm tube on its barb",
                   "outlet": "open (the string leaves here)",
                   "air": f"⌀{i.get('diameter_mm', 0):g} mm hole, fed by the air manifold plate"}[i["kind"]]
            rows.append((i["kind"], i["strand"], f"({pt}) {i.get('face', i.get('layer', ''))}", fit))
        out.append(P.table(rows, [45, 40, 150, w - 235], st))
    out.append(PageBreak())
    return out


def _removal_grid(arrangement, width):
    """The removal panels (:mod:`pipeline.sheet.figures`), three to a row."""
    from pipeline.sheet.figures import PANEL_W, removal_panels

    return _grid(removal_panels(arrangement, P.FONT), width, max(1, int(width // (PANEL_W + 4))))


def _grid(panels, width, per_row):
    """Drawings in a borderless table, ``per_row`` to a row."""
    from reportlab.platypus import Table, TableStyle

    rows = [panels[k:k + per_row] + [""] * (per_row - len(panels[k:k + per_row]))
            for k in range(0, len(panels), per_row)]
    t = Table(rows, colWidths=[width / per_row] * per_row)
    t.setStyle(TableStyle([("VALIGN", (0, 0), (-1, -1), "TOP"), ("LEFTPADDING", (0, 0), (-1, -1), 0),
                           ("FONTNAME", (0, 0), (-1, -1), P.FONT)]))  # a cell's default font is Helvetica
    return t


def drive_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak

    dr = ctx["drive"]
    w, h = P.frame_size()
    out = [_heading(P.SECTIONS[3], st)]
    if dr.mechanism == "none":
        out.append(_para(f"No tightening hardware is printed: {'; '.join(dr.notes)}.", st))
        out += [_para(f"{k}: {'passed' if ok else 'failed'} — {n}", st, "small") for k, ok, n in dr.reasons]
        out.append(PageBreak())
        return out
    out.append(_figure(ctx["previews"], "previews/drive.svg", st, w, h * 0.5,
                       f"The {dr.mechanism} drive in plan: base plate, tracks, sliders and what moves them."))
    mech = dr.mech
    unit = "mm of carrier travel" if dr.mechanism == "tilted" else "degrees of the input"
    out.append(_para(f"Input range: {mech.input_deg:g} {unit}; string pulled in: {dr.pull_length_mm:.1f} mm"
                     + (f"; motor torque needed {dr.torque_nm:.3f} N·m." if dr.torque_nm > 0 else "."), st))
    if dr.kinematics and len(dr.kinematics[0]) > 1:
        series = [(f"slider {s.index}", SERIES_COLOURS[k % len(SERIES_COLOURS)],
                   [(r[0], r[k + 1]) for r in dr.kinematics]) for k, s in enumerate(mech.sliders)]
        out.append(_para("Motion chart", st, "h2"))
        out.append(P.line_chart(series, f"input ({'mm' if dr.mechanism == 'tilted' else 'degrees'})",
                                "slider offset from its tight end (mm)", w, 200))
    rep = {k: v for k, v in dr.report.to_dict().items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    if rep:
        out.append(_para("Certificate: " + ", ".join(f"{k.replace('_', ' ')} {v:.3g}" for k, v in sorted(rep.items())),
                         st, "small"))
    out += [_para(n, st, "small") for n in dr.notes]
    out.append(PageBreak())
    return out


def parts_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak

    from pipeline.plates import plate_number
    from pipeline.sheet.thumbs import picture

    s = ctx["sheet"]
    w, _ = P.frame_size()
    out = [_heading(P.SECTIONS[4], st),
           _para(f"Every part is printed once, as it lies in its STL; settings: {s.settings}. Filament and time are "
                 "estimates from the part volumes (section 6); `make slice` writes PrusaSlicer's own figures to "
                 "slicer-report.json.", st)]
    rows = [("picture (plan, front)", "part / file", "plate", "role", "size mm", "filament", "supports")]
    for p in s.parts:
        pic = picture(ctx["stl"][p["file"]], 102, 42)
        size = " × ".join(f"{v:.0f}" for v in p["size_mm"])
        plate = p["plate"] or ""
        number = plate_number(ctx["knot"].name, plate) if plate else ""
        rows.append((pic, f"{p['name']}\n{p['file']}", f"{number}\n{plate}", p["role"], size,
                     f"{p['filament_g']:.1f} g", "yes" if p["supports"] else "no"))
    out.append(P.table(rows, [110, 122, 90, 58, 62, 40, w - 482], st))
    out.append(PageBreak())
    return out


def plates_section(ctx, st) -> list:
    s = ctx["sheet"]
    w, _ = P.frame_size()
    out = [_heading(P.SECTIONS[5], st)]
    if not s.plates:
        return out + [_para("Nothing to print.", st)]
    rows = [("plate file", "parts", "filament", "time (est.)")]
    rows += [(pl["file"], ", ".join(pl["parts"]), f"{pl['filament_g']:.0f} g / {pl['filament_m']:.1f} m",
              _hours(pl["time_min"])) for pl in s.plates]
    out.append(P.table(rows, [140, w - 290, 80, 70], st))
    tot_g = sum(pl["filament_g"] for pl in s.plates)
    tot_t = sum(pl["time_min"] for pl in s.plates)
    out.append(_para(f"In all: {tot_g:.0f} g of filament, about {_hours(tot_t)} of printing. {s.estimate_rule}", st))
    return out


def hardware_section(ctx, st) -> list:
    s = ctx["sheet"]
    w, _ = P.frame_size()
    out = [_heading(P.SECTIONS[6], st)]
    rows = [("item", "qty", "spec", "for")] + [(i, q, sp, u) for i, q, sp, u in s.hardware]
    out.append(P.table(rows, [140, 30, w - 240, 70], st))
    return out


def steps_section(ctx, st) -> list:
    from reportlab.platypus import PageBreak

    s = ctx["sheet"]
    out = [PageBreak(), _heading(P.SECTIONS[7], st)]
    n = 0
    for k, (head, items) in enumerate(s.steps, 1):
        out.append(_para(f"8.{k} {head}", st, "h2"))
        for text in items:
            n += 1
            out.append(_para(f"{n}. {text}", st))
    if s.fit:
        out.append(_para("Fit and tolerances", st, "h2"))
        out += [_para(t, st) for t in s.fit]
    return out


def _hours(minutes: float) -> str:
    h, m = divmod(int(round(minutes)), 60)
    return f"{h} h {m:02d} min" if h else f"{m} min"


SECTION_BUILDERS = (title_section, knot_section, layout_section, arrangement_section, drive_section, parts_section,
                    plates_section, hardware_section, steps_section)


def story(ctx) -> list:
    """Every flowable of the sheet, in order."""
    st = P.styles()
    out = []
    for build in SECTION_BUILDERS:
        out += build(ctx, st)
    return out
