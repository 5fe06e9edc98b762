"""Knot drawings from a compact description: smooth strands, crossings found, Gauss code written.

An authoring tool, outside the pipeline's DAG. A description (``tools/knots/<name>.py``,
a module holding ``KNOT``, a dict) gives each strand as control points in any unit,
y up, through which a centripetal Catmull–Rom spline passes (closed form, per span), and
the over/under of every pass along the strand as a string of ``+``/``-``; or each strand in
space, (x, y, z) with z towards the viewer, so that the over/under is read off the curve's
heights (:func:`signs_from_heights`) and the code is that of a curve built in 3D. The generator:

1. samples the splines, scales the drawing so its longer side is ``size_mm`` (mm), and
   resamples each strand at ``spacing_mm`` (default 1.5 mm, inside the library's 0.95–1.8 mm);
2. converts to px (y down) at ``mm_per_px`` and rounds to 0.1 px, the file's precision;
3. finds the crossings of the rounded drawing (exact segment tests,
   :func:`pipeline.geom.topology.plane_crossings`) and refuses a drawing that is not a
   regular projection or that a channel fixture cannot follow (:func:`check_drawing`);
4. numbers crossings by first meeting, walking strand 0 from its first point, then
   strand 1, ..., and writes each strand's code with the description's signs (or its heights');
5. emits the knot file's YAML (``python tools/knotgen.py NAME > knots/NAME.yaml``).

Same description, same bytes: no randomness, and numbers are printed at fixed precision.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # `python tools/knotgen.py` from the repository root
    sys.path.insert(0, str(ROOT))

from pipeline.geom.polyline import cumulative_length  # noqa: E402
from pipeline.geom.topology import plane_crossings  # noqa: E402
from pipeline.params import Tolerance  # noqa: E402

DESCRIPTIONS = Path(__file__).resolve().parent / "knots"
SAMPLES_PER_SPAN = 48  # dense samples per spline span before resampling by arc length


class DrawingError(ValueError):
    """The description does not give a regular projection a fixture can follow."""


@dataclass(frozen=True)
class Limits:
    """What a generated drawing must keep, in mm and degrees.

    Attributes
    ----------
    min_angle_deg : float
        Least crossing angle: the loader's ``Tolerance.min_crossing_angle_deg`` (20°).
    vertex_gap_mm : float
        A crossing nearer a traced point than this is refused (``Tolerance.vertex_gap_mm``).
    crossing_gap_mm : float
        Least distance between two crossings: 10 mm, below the library's closest pair
        (13.7 mm, the square knot), so each crossing keeps its own over and under channels.
    clearance_mm : float
        Least distance between two parts of the string away from the crossings (a
        near-tangency): 8.5 mm, a 7.5 mm channel plus a wall (the library keeps ≥ 8.4 mm).
    crossing_zone_mm : float
        Parts within this distance of a crossing are exempt from ``clearance_mm``.
    """

    min_angle_deg: float = Tolerance.min_crossing_angle_deg
    vertex_gap_mm: float = Tolerance.vertex_gap_mm
    crossing_gap_mm: float = 10.0
    clearance_mm: float = 8.5
    crossing_zone_mm: float = 12.0


DEFAULT_LIMITS = Limits()


def catmull_rom(controls, samples: int = SAMPLES_PER_SPAN) -> np.ndarray:
    """(m, d) float: the centripetal Catmull–Rom spline through ``controls`` ((n, d), n ≥ 2, d = 2 or 3).

    Each span P1→P2 is the Barry–Goldman pyramid over P0..P3 with knot spacing
    |Pi+1 − Pi|^½ (no cusps or self-loops inside a span); the end spans use mirrored
    phantom points, so the curve leaves each end along its first chord.
    """
    p = np.asarray(controls, dtype=np.float64)
    if len(p) < 2 or np.any(np.linalg.norm(np.diff(p, axis=0), axis=1) <= 0):
        raise DrawingError("a strand needs at least two distinct, non-repeated control points")
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    out = [p[:1]]
    for i in range(1, len(ext) - 2):
        p0, p1, p2, p3 = ext[i - 1:i + 3]
        t0 = 0.0
        t1 = t0 + np.linalg.norm(p1 - p0) ** 0.5
        t2 = t1 + np.linalg.norm(p2 - p1) ** 0.5
        t3 = t2 + np.linalg.norm(p3 - p2) ** 0.5
        t = np.linspace(t1, t2, samples + 1)[1:, None]
        a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1
        a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2
        a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3
        b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2
        b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3
        out.append((t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2)
    return np.vstack(out)


def strands_mm(strands, size_mm) -> list:
    """Per strand, (m, d) float, mm, y up: the dense splines scaled so the longer side of the drawing
    (x, y) is ``size_mm`` (``None``: the controls are in mm already; the drawing is only moved to the
    origin). A strand given in space, (x, y, z) with z towards the viewer, keeps its scaled z."""
    dense = [catmull_rom(s["controls"]) for s in strands]
    allpts = np.vstack([d[:, :2] for d in dense])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    scale = 1.0 if size_mm is None else size_mm / float(np.max(hi - lo))
    return [(d - np.pad(lo, (0, d.shape[1] - 2))) * scale for d in dense]  # z is not moved, only scaled


def sample_at(dense, s_mm) -> np.ndarray:
    """(k, d) float, mm: the points at drawn arc lengths ``s_mm`` along the dense curve (linear between
    samples; the arc is measured in the drawing's plane, x and y, whatever ``d``)."""
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(dense[:, :2], axis=0).T))])
    return np.column_stack([np.interp(s_mm, cum, dense[:, i]) for i in range(dense.shape[1])])


def even_arcs(dense, spacing_mm: float) -> np.ndarray:
    """(k,) float, mm: equal drawn arc-length steps along ``dense`` as close to ``spacing_mm`` as fit, ends kept."""
    length = float(np.hypot(*np.diff(dense[:, :2], axis=0).T).sum())
    return np.linspace(0.0, length, max(1, int(round(length / spacing_mm))) + 1)


def to_px(polylines_mm, mm_per_px: float, margin_px: float = 40.0) -> list:
    """Per strand, (k, 2) float, px, y down, rounded to 0.1 px, with ``margin_px`` round the drawing."""
    top = max(float(p[:, 1].max()) for p in polylines_mm)
    out = []
    for p in polylines_mm:
        px = np.column_stack([p[:, 0] / mm_per_px + margin_px, (top - p[:, 1]) / mm_per_px + margin_px])
        out.append(np.round(px, 1))
    return out


@dataclass(frozen=True)
class Drawing:
    """A checked drawing: crossings and, per strand, its passes in order.

    Attributes
    ----------
    points_mm : list of (k, 2) float, mm, y up
    crossings : list of (2,) float, mm
    passes : list of list of (s_mm, crossing index)
    angles_deg : list of float
    heights_mm : list of (list of float or None)
        Per strand given in space, the height (z, mm, towards the viewer) of its curve at each
        pass, in order; ``None`` for a strand drawn in the plane.
    """

    points_mm: list
    crossings: list
    passes: list
    angles_deg: list
    heights_mm: list = ()


def check_drawing(polylines_mm, limits: Limits = DEFAULT_LIMITS) -> Drawing:
    """The crossings of ``polylines_mm`` ((k_i, 2) float, mm), refusing what no fixture can follow.

    Refused (:class:`DrawingError`): a touch, overlap or crossing within ``vertex_gap_mm`` of a
    vertex (not a regular projection); a crossing angle below ``min_angle_deg``; two
    crossings closer than ``crossing_gap_mm``; two parts of the string closer than
    ``clearance_mm`` away from the crossings (a tangency or near miss). Cost O(n²) in the
    points for the clearance (a few thousand points: well under a second).
    """
    pc = plane_crossings(polylines_mm, vertex_gap=limits.vertex_gap_mm, eps=1e-9)
    if pc.degenerate:
        h = pc.degenerate[0]
        raise DrawingError(f"not a regular projection: a {h.kind} at ({h.point[0]:.2f}, {h.point[1]:.2f}) mm")
    hits = pc.crossings
    for h in hits:
        if h.angle_deg < limits.min_angle_deg:
            raise DrawingError(f"crossing at ({h.point[0]:.2f}, {h.point[1]:.2f}) mm meets at {h.angle_deg:.1f}° "
                               f"(< {limits.min_angle_deg:.0f}°: nearly a tangency)")
    xs = np.array([h.point for h in hits], dtype=np.float64).reshape(-1, 2)
    if len(xs) > 1:
        from scipy.spatial import cKDTree

        gaps, nearest = cKDTree(xs).query(xs, k=2)
        i = int(np.argmin(gaps[:, 1]))
        if gaps[i, 1] < limits.crossing_gap_mm:
            j = int(nearest[i, 1])
            raise DrawingError(f"crossings at ({xs[i][0]:.1f}, {xs[i][1]:.1f}) and ({xs[j][0]:.1f}, {xs[j][1]:.1f}) mm "
                               f"are {gaps[i, 1]:.1f} mm apart (< {limits.crossing_gap_mm} mm)")
    _check_clearance(polylines_mm, xs, limits)
    passes = [[(s, c) for s, c, _ in lst] for lst in pc.passes]
    return Drawing(list(polylines_mm), [tuple(x) for x in xs], passes, [h.angle_deg for h in hits])


def _check_clearance(polylines_mm, xs, limits: Limits) -> None:
    """Refuse two parts closer than ``clearance_mm`` that are neither neighbours nor near a crossing.

    Candidate pairs from a k-d tree (scipy's cKDTree.query_pairs), O(n log n) for n points.
    """
    from scipy.spatial import cKDTree

    pts = np.vstack(polylines_mm)
    sid = np.concatenate([np.full(len(p), k) for k, p in enumerate(polylines_mm)])
    arc = np.concatenate([np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
                          for p in polylines_mm])
    keep = np.ones(len(pts), dtype=bool)
    if len(xs):
        near = cKDTree(xs).query(pts, distance_upper_bound=limits.crossing_zone_mm)[0]
        keep = ~np.isfinite(near)
    p, s, a = pts[keep], sid[keep], arc[keep]
    pairs = cKDTree(p).query_pairs(limits.clearance_mm, output_type="ndarray")
    if not len(pairs):
        return
    i, j = pairs[:, 0], pairs[:, 1]
    apart = (s[i] != s[j]) | (np.abs(a[i] - a[j]) > math.pi * limits.clearance_mm)
    if not apart.any():
        return
    d = np.where(apart, np.hypot(*(p[i] - p[j]).T), np.inf)
    m = int(np.argmin(d))
    pi, pj = p[i[m]], p[j[m]]
    raise DrawingError(f"the string passes within {d[m]:.1f} mm of itself at ({pi[0]:.1f}, {pi[1]:.1f}) and "
                       f"({pj[0]:.1f}, {pj[1]:.1f}) mm away from any crossing (a tangency or near miss; "
                       f"< {limits.clearance_mm} mm)")


def gauss_codes(drawing: Drawing, signs) -> list:
    """Per strand, its Gauss code text: crossings numbered by first meeting, signs as given.

    ``signs`` holds per strand a string of ``+``/``-``, one per pass in order (spaces ignored).
    Refused: a sign string of the wrong length, or a crossing given the same sign twice.
    """
    label: dict = {}
    for lst in drawing.passes:
        for _, c in lst:
            label.setdefault(c, len(label) + 1)
    seen: dict = {}
    codes = []
    for k, (lst, text) in enumerate(zip(drawing.passes, signs)):
        marks = text.replace(" ", "")
        if len(marks) != len(lst) or set(marks) - {"+", "-"}:
            raise DrawingError(f"strand {k} passes {len(lst)} crossings, but its signs are {text!r}")
        tokens = []
        for (_, c), mark in zip(lst, marks):
            if seen.get(c) == mark:
                raise DrawingError(f"crossing {label[c]} is {mark} on both of its passes")
            seen[c] = mark
            tokens.append(f"{label[c]}{mark}")
        codes.append(" ".join(tokens))
    return codes


def _num(v: float) -> str:
    """A px value as the library writes it: 0.1 px, no trailing '.0', no '-0'."""
    text = f"{v:.1f}"
    text = text[:-2] if text.endswith(".0") else text
    return "0" if text == "-0" else text


def _points_yaml(points_px) -> list:
    """The lines of a points list, six points a line, indented as in knots/*.yaml."""
    cells = [f"[{_num(x)}, {_num(y)}]" for x, y in points_px]
    rows = [", ".join(cells[i:i + 6]) for i in range(0, len(cells), 6)]
    return ["    points: ["] + [f"        {row}{',' if i < len(rows) - 1 else ']'}" for i, row in enumerate(rows)]


NUDGE_MARGIN_MM = 0.2  # a crossing this near a traced point moves the point (4 × the loader's vertex gap)
NUDGE_MM = 0.45  # ... along the curve by this much, away from the crossing (spacing stays 1.05–1.95 mm)


def drawing_of(knot: dict, limits: Limits = DEFAULT_LIMITS) -> tuple:
    """(points in px per strand, checked :class:`Drawing` of the rounded points in mm, y up).

    Points are spaced evenly along each spline; a point that falls within
    ``NUDGE_MARGIN_MM`` of a crossing is slid along the spline, away from it, by
    ``NUDGE_MM`` (deterministic, a few rounds), so the rounded trace is a regular projection
    with room to spare for the loader's 0.05 mm vertex gap.
    """
    mm_per_px = float(knot.get("mm_per_px", 0.2))
    dense = strands_mm(knot["strands"], knot.get("size_mm"))
    arcs = [even_arcs(d, float(knot.get("spacing_mm", 1.5))) for d in dense]
    for _ in range(8):
        px = to_px([sample_at(d, s) for d, s in zip(dense, arcs)], mm_per_px)
        rounded_mm = [np.column_stack([p[:, 0] * mm_per_px, -p[:, 1] * mm_per_px]) for p in px]
        if not _nudge(rounded_mm, arcs):
            break
    drawing = check_drawing(rounded_mm, limits)
    return px, replace(drawing, heights_mm=_pass_heights(drawing, dense, arcs))


def _pass_heights(drawing: Drawing, dense, arcs) -> list:
    """Per strand, the curve's height (mm) at each of its passes; ``None`` for a plane strand.

    The height of the traced point at each arc in ``arcs``, interpolated linearly along the rounded
    trace to the pass's arc length (rounding moves a point by at most 0.07 mm, far below the
    lifts the descriptions give).
    """
    out = []
    for d, s, pts, lst in zip(dense, arcs, drawing.points_mm, drawing.passes):
        if d.shape[1] < 3:
            out.append(None)
            continue
        z, cum = sample_at(d, s)[:, 2], cumulative_length(pts)
        out.append([float(np.interp(at, cum, z)) for at, _ in lst])
    return out


MIN_LIFT_MM = 2.0  # least height between the two passes of a crossing in a strand given in space


def signs_from_heights(drawing: Drawing) -> list:
    """Per strand, its over/under string read from the heights of the curve in space: the higher
    pass of a crossing is over (``+``).

    Refused (:class:`DrawingError`): a crossing whose passes are less than ``MIN_LIFT_MM`` apart
    in height (the description leaves its over/under to chance), or a crossing with a plane strand.
    """
    at: dict = {}
    for k, (lst, zs) in enumerate(zip(drawing.passes, drawing.heights_mm)):
        for i, (_, c) in enumerate(lst):
            at.setdefault(c, []).append((k, i, None if zs is None else zs[i]))
    marks = [[""] * len(lst) for lst in drawing.passes]
    for c, (p, q) in sorted(at.items()):
        x, y = drawing.crossings[c]
        if p[2] is None or q[2] is None:
            raise DrawingError(f"the crossing at ({x:.1f}, {y:.1f}) mm has a pass drawn in the plane: "
                               "give every strand in space, or every strand in the plane with signs")
        if abs(p[2] - q[2]) < MIN_LIFT_MM:
            raise DrawingError(f"the passes of the crossing at ({x:.1f}, {y:.1f}) mm are {abs(p[2] - q[2]):.2f} mm "
                               f"apart in height (< {MIN_LIFT_MM} mm): lift one of them")
        for (k, i, z), other in ((p, q[2]), (q, p[2])):
            marks[k][i] = "+" if z > other else "-"
    return ["".join(m) for m in marks]


def strand_signs(knot: dict, drawing: Drawing) -> list:
    """Per strand, its over/under string: as given (``signs``), or read from heights in space, which
    must then agree with any signs also given."""
    spatial = any(z is not None for z in drawing.heights_mm)
    derived = signs_from_heights(drawing) if spatial else [None] * len(drawing.passes)
    out = []
    for strand, got in zip(knot["strands"], derived):
        given = strand.get("signs")
        if given is not None and got is not None and given.replace(" ", "") != got:
            raise DrawingError(f"strand {strand['id']}: its signs {given!r} disagree with its heights ({got})")
        if given is None and got is None:
            raise DrawingError(f"strand {strand['id']} needs signs, or controls in space (x, y, z)")
        out.append(got if got is not None else given)
    return out


def _nudge(polylines_mm, arcs) -> bool:
    """Slide (in ``arcs``, per strand (k,) float, mm) every inner point too near a crossing; True if any moved.

    Each point moves once a round, away from the first crossing found near it (forward when
    the crossing is on the point itself, as both its segments report it).
    """
    pc = plane_crossings(polylines_mm, vertex_gap=NUDGE_MARGIN_MM, eps=1e-9)
    moves: dict = {}
    for h in pc.hits:
        if h.kind != "vertex":
            continue
        for seg, t in ((h.i, h.t), (h.j, h.u)):
            k, i = int(pc.table.strand[seg]), int(pc.table.index[seg])
            length = float(np.hypot(*(pc.table.ends[seg] - pc.table.starts[seg])))
            if (1 - t) * length < NUDGE_MARGIN_MM:
                moves.setdefault((k, i + 1), NUDGE_MM)  # the point is just past the crossing: move it on
            elif t * length < NUDGE_MARGIN_MM:
                moves.setdefault((k, i), -NUDGE_MM)  # just before it: move it back
    moved = False
    for (k, i), step in sorted(moves.items()):
        if 0 < i < len(arcs[k]) - 1:
            arcs[k][i] += step
            moved = True
    return moved


def knot_yaml(knot: dict, source: str) -> str:
    """The knot file's text for the description ``knot`` (read from ``source``, named in the file)."""
    px, drawing = drawing_of(knot)
    codes = gauss_codes(drawing, strand_signs(knot, drawing))
    lines = [f"name: {knot['name']}", f"title: {knot['title']}", "derivation: |"]
    lines += [f"  {line}".rstrip() for line in knot["derivation"].strip().splitlines()]
    lines += [f"  Drawing generated by tools/knotgen.py from {source} (centripetal Catmull-Rom through the",
              f"  description's control points, {float(knot.get('spacing_mm', 1.5))} mm spacing); "
              f"{len(drawing.crossings)} crossings, least angle {min(drawing.angles_deg):.0f} deg.",
              "source:", f"  mm_per_px: {knot.get('mm_per_px', 0.2)}", "strands:"]
    for strand, points, code in zip(knot["strands"], px, codes):
        lines += [f"  - id: {strand['id']}", *_points_yaml(points), f'    gauss: "{code}"']
    text = "\n".join(lines) + "\n"
    return text + knot.get("tail", "").lstrip("\n")


def load_description(name: str) -> dict:
    """``KNOT`` of ``tools/knots/<name>.py``."""
    path = DESCRIPTIONS / f"{name.replace('-', '_')}.py"
    if not path.is_file():
        raise DrawingError(f"no description {path.relative_to(ROOT)}")
    spec = importlib.util.spec_from_file_location(f"knotgen_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.KNOT


def main(argv=None) -> int:
    """``python tools/knotgen.py NAME``: print knots/NAME.yaml for tools/knots/NAME.py."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python tools/knotgen.py NAME  (writes the knot file for tools/knots/NAME.py to stdout)",
              file=sys.stderr)
        return 2
    try:
        knot = load_description(args[0])
        text = knot_yaml(knot, f"tools/knots/{args[0].replace('-', '_')}.py")
    except DrawingError as exc:
        print(f"error: {args[0]}: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
