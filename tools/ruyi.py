"""The Ruyi knot (thesis §4.4, Fig 4.36) composed from the library's cloverleaf, as a knot file.

``python tools/ruyi.py > knots/ruyi.yaml`` writes ``ruyi``: four cloverleaf units, units 1–3 set
into the three bows (ears) of unit 4. Each bow's tip is cut open and a copy of the cloverleaf,
turned so its two tails face the bow, is spliced in: the bow's two legs run out to the copy's
tails (a connected sum at each ear), so the strand walks unit 4 up to an ear, the whole of a
unit, and on round unit 4. 4 × 16 = 64 crossings; every crossing keeps the over/under of the
cloverleaf crossing it is a copy of (a turn in the plane keeps handedness), and a copy whose
tails would cross the bow's legs is walked from its other tail instead. The code is read from
the composed drawing, crossings numbered by first meeting.

Constraints (the distances set between the units, thesis §4.4): every unit's three bows keep
the cloverleaf's 200 mm where the bow is still a bow (units 1–3). Links from unit 4's bow bases
into the copies are written only with ``--links MM``: the layout could not meet them (asked 230,
155 and 160 mm, it reached 151–161 mm, then, with the bows met, nothing but 156.1 and 158.1 mm).

Fixture (thesis §4.4, where it was tied on a board of rods with the ends pulled): the
threading plan round rods on sliders (``arrangement: spool``), with a 10 mm bobbin. No block
fits a bed, and the spool must pass every cell of the loose layout: a 20 mm spool needs it
2.94 times the tight one (2.1 × 1.5 m), a 10 mm bobbin 1.83 times (1.3 × 0.9 m). Unit 4 is
the host of units 1–3 (pipeline.compound): the whole knot scales about one centre, its
units tighten in turn, the deepest first and unit 4 last, and the rods where the capstan
estimate leaves the string slack are named powered in the sheet.

Deterministic: the same cloverleaf.yaml gives the same bytes.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

import knotgen  # noqa: E402
from pipeline.geom.polyline import cumulative_length  # noqa: E402
from pipeline.geom.topology import plane_crossings  # noqa: E402

UNIT_SCALE = 1.0  # each inserted copy, to the cloverleaf's size (smaller copies break its 8.5 mm clearances)
GAP_MM = 40.0  # from a bow's tip to its copy's tails
CUT_MM = 14.0  # string cut away on each side of a bow's tip
BOW_MM = 200.0  # a cloverleaf bow, tied (knots/cloverleaf.yaml)
SPOOL_MM = 10.0  # the threading plan's bobbin (module docstring)
SPACING_MM = 1.5


def _cloverleaf():
    """(points mm y up, marks per pass in strand order, bows as (from token, to token), mm_per_px)."""
    k = yaml.safe_load((ROOT / "knots" / "cloverleaf.yaml").read_text(encoding="utf-8"))
    mpp = float(k["source"]["mm_per_px"])
    p = np.asarray(k["strands"][0]["points"], dtype=np.float64)
    pts = np.column_stack([p[:, 0] * mpp, -p[:, 1] * mpp])
    tokens = k["strands"][0]["gauss"].split()
    bows = [(c["from"], c["to"]) for c in k["constraints"]]
    return pts, tokens, bows, mpp


def _passes(points):
    pc = plane_crossings([points], vertex_gap=1e-9, eps=1e-9)
    return pc.passes[0], [h.point for h in pc.hits if h.kind == "cross"]


def _resample(a, b, n_min=2):
    n = max(n_min, int(math.ceil(np.linalg.norm(b - a) / SPACING_MM)))
    return [a + (b - a) * (i / n) for i in range(1, n)]


def _connector(p, dp, q, dq):
    """A smooth run from p (heading dp) to q (arriving heading dq): a cubic Bézier, sampled."""
    length = float(np.linalg.norm(q - p))
    c1, c2 = p + dp * length / 3, q - dq * length / 3
    n = max(4, int(math.ceil(length / SPACING_MM)))
    t = np.linspace(0.0, 1.0, n + 1)[1:-1, None]
    return list((1 - t) ** 3 * p + 3 * (1 - t) ** 2 * t * c1 + 3 * (1 - t) * t ** 2 * c2 + t ** 3 * q)


def compose():
    """(points mm, signs per pass, unit spans, mm_per_px): the Ruyi drawing (module docstring)."""
    pts, tokens, bows, mpp = _cloverleaf()
    passes, _ = _passes(pts)
    s_of = {tok: passes[i][0] for i, tok in enumerate(tokens)}
    marks = [t[-1] for t in tokens]
    cum = cumulative_length(pts)
    centre = np.mean([pts[int(np.searchsorted(cum, s))] for s, _, _ in passes], axis=0)
    # a copy of the unit, centred on its crossings, tails pointing along -y
    tails_mid = (pts[0] + pts[-1]) / 2
    down = (tails_mid - centre) / np.linalg.norm(tails_mid - centre)
    cuts = []
    for a, b in bows:
        lo, hi = sorted((s_of[a], s_of[b]))
        idx = np.flatnonzero((cum > lo) & (cum < hi))
        tip = idx[int(np.argmax(np.linalg.norm(pts[idx] - centre, axis=1)))]
        cuts.append((float(cum[tip]), a, b))
    cuts.sort()
    out, spans = [], []
    # passes of the main unit, by arc length, with their marks
    main_marks = sorted(zip([p[0] for p in passes], marks))
    k_prev = 0
    for s_tip, a, b in cuts:
        i0 = int(np.searchsorted(cum, s_tip - CUT_MM))
        i1 = int(np.searchsorted(cum, s_tip + CUT_MM))
        out += list(pts[k_prev:i0])
        p_in, p_out = pts[i0 - 1], pts[i1]
        d_in = (pts[i0 - 1] - pts[i0 - 2]) / np.linalg.norm(pts[i0 - 1] - pts[i0 - 2])
        d_out = (pts[i1 + 1] - pts[i1]) / np.linalg.norm(pts[i1 + 1] - pts[i1])
        tip = pts[int(np.searchsorted(cum, s_tip))]
        e = (tip - centre) / np.linalg.norm(tip - centre)
        # turn the copy so its tails (along `down`) face the bow (along -e)
        ang = math.atan2(-e[1], -e[0]) - math.atan2(down[1], down[0])
        R = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        copy = (pts - tails_mid) @ R.T * UNIT_SCALE + tip + e * GAP_MM
        side = lambda q: float(e[0] * (q - tip)[1] - e[1] * (q - tip)[0])  # noqa: E731
        forward = (side(copy[0]) > 0) == (side(p_in) > 0)
        walk = copy if forward else copy[::-1]
        unit_marks = marks if forward else marks[::-1]
        w_in = (walk[1] - walk[0]) / np.linalg.norm(walk[1] - walk[0])
        w_out = (walk[-1] - walk[-2]) / np.linalg.norm(walk[-1] - walk[-2])
        start = len(out)
        out += _connector(p_in, d_in, walk[0], w_in)
        out += list(walk)
        out += _connector(walk[-1], w_out, p_out, d_out)
        spans.append((start, len(out), a, b, list(unit_marks)))
        k_prev = i1
    out += list(pts[k_prev:])
    return np.asarray(out), main_marks, spans, mpp


def signs_of(points, main_marks, spans):
    """The composed strand's mark per pass: a pass inside a copy takes the copy's mark for
    that pass (in the copy's walking order), a pass of unit 4 its own."""
    passes, _ = _passes(points)
    cum = cumulative_length(points)
    bounds = [(cum[a], cum[b - 1], m) for a, b, _, _, m in spans]
    unit4 = iter(m for _, m in main_marks)
    counters = [iter(m) for _, _, m in bounds]
    out = []
    for s, _, _ in passes:
        inside = [k for k, (lo, hi, _) in enumerate(bounds) if lo <= s <= hi]
        out.append(next(counters[inside[0]]) if inside else next(unit4))
    return "".join(out)


def constraints_of(points, code, spans, tokens, bows, link_mm=None):
    """The Ruyi's distance constraints (module docstring) as (from token, to token, mm), in
    the composed code's labels: each copy's bows and, given ``link_mm``, the link into each
    copy from the nearer base of its bow of unit 4."""
    passes, _ = _passes(points)
    cum = cumulative_length(points)
    new = code.split()
    out = []
    main = [j for j, (s, _, _) in enumerate(passes)
            if not any(cum[a] <= s <= cum[b - 1] for a, b, _, _, _ in spans)]
    main_token = dict(zip(tokens, (new[j] for j in main)))
    for a, b, bow_a, bow_b, marks in spans:
        inside = [j for j, (s, _, _) in enumerate(passes) if cum[a] <= s <= cum[b - 1]]
        forward = marks == [t[-1] for t in tokens]
        copy = dict(zip(tokens if forward else tokens[::-1], (new[j] for j in inside)))
        for x, y in bows:
            first, second = sorted((copy[x], copy[y]), key=new.index)
            out.append((first, second, BOW_MM))
        if link_mm is not None:
            before = min((main_token[bow_a], main_token[bow_b]), key=new.index)
            out.append((before, new[inside[0]], float(link_mm)))
    return out


def ruyi_yaml(link_mm=None) -> str:
    points, main_marks, spans, mpp = compose()
    drawing = knotgen.check_drawing([points])
    signs = signs_of(points, main_marks, spans)
    (code,) = knotgen.gauss_codes(drawing, [signs])
    _, tokens, bows, _ = _cloverleaf()
    px = knotgen.to_px([points], mpp)
    lines = ["name: ruyi", "title: Ruyi knot", "derivation: |"]
    lines += [f"  {line}".rstrip() for line in __doc__.strip().splitlines()[2:]]
    lines += [f"  Drawing generated by tools/ruyi.py from knots/cloverleaf.yaml; {len(drawing.crossings)} crossings,",
              f"  least angle {min(drawing.angles_deg):.0f} deg.", "source:", f"  mm_per_px: {mpp}", "strands:",
              "  - id: a", *knotgen._points_yaml(px[0]), f'    gauss: "{code}"', "constraints:"]
    lines += [f'  - {{from: "{a}", to: "{b}", length_mm: {mm:g}}}'
              for a, b, mm in constraints_of(points, code, spans, tokens, bows, link_mm)]
    lines += ["fixture:", "  arrangement: spool        # no block fits a bed: a board of rods, as the thesis tied it",
              f"  spool_diameter_mm: {SPOOL_MM:g}     # the loose layout 1.83x the tight one (2.94x for a 20 mm spool)"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    links = sys.argv[sys.argv.index("--links") + 1] if "--links" in sys.argv else None
    sys.stdout.write(ruyi_yaml(None if links is None else float(links)))
