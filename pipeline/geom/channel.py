"""The arrangement channel's centreline: two layers joined by vertical sections.

The string runs on the top layer (height ``z_top``) at its over-crossings and on
the bottom layer (``z_bottom``) at its under-crossings; on every c-path that changes
layer it climbs or drops through a vertical section at the position the layout's
occlusion plan chose (DESIGN §5, thesis §4.1). A section is two planar 90° bends
of centreline radius R joined by a straight vertical run through the middle slab:

    bottom run … → bend (radius R, in the bottom piece) → vertical hole (middle slab)
                 → bend (radius R, in the top piece) → … top run

Each bend is a quarter circle of radius R in the developed (arc length, z) plane over
the plan curve, so the channel's top view is the loose strand itself (whose signed
Gauss code the layout certified) and the hole is exactly where the occlusion plan put
it; the bend's curvature combines 1/R with the plan curvature, and the slider check
uses that combination.

All lengths in mm, in the arrangement frame (x along the cut axis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.geom.polyline import cumulative_length, point_at, resample, sub_polyline

BEND_STEPS = 9  # points per 90° bend (10° apart)


@dataclass(frozen=True)
class Run:
    """A horizontal stretch of channel on one layer.

    Attributes
    ----------
    strand : int
    layer : str
        ``"top"`` or ``"bottom"``.
    points : (n, 2) float, mm
        Plan polyline in the direction of travel.
    starts_at_end, ends_at_end : bool
        Whether the run begins / finishes at an open end of the string (else at a bend).
    """

    strand: int
    layer: str
    points: np.ndarray
    starts_at_end: bool
    ends_at_end: bool


@dataclass(frozen=True)
class Section:
    """A vertical section: hole centre ``q`` (plan, mm), plan direction of travel ``t``
    (unit), the layers it leaves and enters, and its arc position on the loose strand."""

    strand: int
    key: str
    q: tuple
    t: tuple
    from_layer: str
    to_layer: str
    s_mm: float


@dataclass(frozen=True)
class Route:
    runs: tuple
    sections: tuple
    plan: tuple  # per strand (n, 2): the top view of the channel centreline
    path3d: tuple  # per strand (n, 3): the channel centreline, inlet to outlet
    layer_z: dict  # {"top": z, "bottom": z}


def layer_of(token: str) -> str:
    return "top" if token.endswith("+") else "bottom"


def build_route(strands, visits, visit_s, sections, *, channel_mm: float, bend_radius_mm: float,
                z_bottom: float, z_top: float, extend=None) -> Route:
    """The channel centreline of every strand.

    Parameters
    ----------
    strands : list of (n, 2) float, mm
        The loose strands in the arrangement frame, densified (:func:`densify`).
    visits : list of list of str
        Per strand, its crossing tokens in order (``"3+"``: over at crossing 3).
    visit_s : list of list of float
        Arc length (mm) of each visit on ``strands``.
    sections : list of (strand, key, position (2,), from token, to token)
        The layout's vertical sections (hole positions in the same frame).
    channel_mm, bend_radius_mm : float
        Channel side c and bend centreline radius R.
    z_bottom, z_top : float
        Layer heights (channel centres), mm.
    extend : list of ((m, 2) or None, (m, 2) or None), optional
        Per strand, polylines that prolong its first run (ending next to its first point)
        and its last run (starting next to its last point) to the block's faces.

    Raises
    ------
    ValueError
        If a section's straight zone would reach a crossing or the strand's end.
    """
    c, R = float(channel_mm), float(bend_radius_mm)
    zl = {"top": float(z_top), "bottom": float(z_bottom)}
    runs, out_sections, plans, paths = [], [], [], []
    for k, pts in enumerate(strands):
        pts = np.asarray(pts, dtype=np.float64)
        cum = cumulative_length(pts)
        total = float(cum[-1])
        mine = sorted((s for s in sections if s[0] == k), key=lambda s: _arc_of(pts, cum, s[2]))
        cur_s, layer = 0.0, layer_of(visits[k][0])
        start_end = True
        path_parts = []
        vs = list(visit_s[k])
        for _, key, pos, a_tok, b_tok in mine:
            s_e = _arc_of(pts, cum, pos)
            q = point_at(pts, cum, s_e)
            # room on either side: to the nearest visit (less half a channel) or the end
            left = min([s_e - v - c / 2 for v in vs if v < s_e] + [s_e - cur_s])
            right = min([v - s_e - c / 2 for v in vs if v > s_e] + [total - s_e])
            if min(left, right) < R + 1.0:
                raise ValueError(f"the vertical section {key} has no room for its {R:.1f} mm bends "
                                 f"({left:.1f} and {right:.1f} mm to its neighbours)")
            if layer_of(a_tok) != layer:
                raise ValueError(f"section {key} leaves the {layer_of(a_tok)} layer but the string is on {layer}")
            to_layer = layer_of(b_tok)
            run_pts = sub_polyline(pts, cum, cur_s, s_e - R)
            runs.append(Run(k, layer, _dedupe(run_pts), start_end, False))
            path_parts.append(np.column_stack([run_pts, np.full(len(run_pts), zl[layer])]))
            path_parts.append(_section_points(pts, cum, s_e, R, zl[layer], zl[to_layer]))
            t = point_at(pts, cum, min(total, s_e + 1.0)) - point_at(pts, cum, max(0.0, s_e - 1.0))
            t = t / np.linalg.norm(t)
            out_sections.append(Section(k, key, tuple(map(float, q)), tuple(map(float, t)), layer, to_layer,
                                        float(s_e)))
            cur_s, layer, start_end = s_e + R, to_layer, False
        run_pts = sub_polyline(pts, cum, cur_s, total)
        runs.append(Run(k, layer, _dedupe(run_pts), start_end, True))
        path_parts.append(np.column_stack([run_pts, np.full(len(run_pts), zl[layer])]))
        plan = pts
        if extend is not None:
            head, tail = extend[k]  # polylines: from the face to the first point / from the last to the face
            first = next(i for i, r in enumerate(runs) if r.strand == k)
            last = len(runs) - 1
            if head is not None and len(head):
                head = np.asarray(head, dtype=np.float64)
                r = runs[first]
                runs[first] = Run(k, r.layer, _dedupe(np.vstack([head, r.points])), True, r.ends_at_end)
                path_parts[0] = np.vstack([np.column_stack([head, np.full(len(head), zl[r.layer])]), path_parts[0]])
                plan = np.vstack([head, plan])
            if tail is not None and len(tail):
                tail = np.asarray(tail, dtype=np.float64)
                r = runs[last]
                runs[last] = Run(k, r.layer, _dedupe(np.vstack([r.points, tail])), r.starts_at_end, True)
                path_parts[-1] = np.vstack([path_parts[-1], np.column_stack([tail, np.full(len(tail), zl[r.layer])])])
                plan = np.vstack([plan, tail])
        plans.append(_dedupe(plan))
        paths.append(_dedupe(np.vstack(path_parts)))
    return Route(tuple(runs), tuple(out_sections), tuple(plans), tuple(paths), zl)


def densify(strands, spacing: float = 0.5) -> list:
    """Strands resampled every ``spacing`` mm, with no crossing on a vertex.

    Uniform resampling of a symmetric drawing can put a vertex of both passes exactly on
    a crossing, which the exact crossing test rightly calls degenerate; such vertices
    are dropped (each is interior to a straight-enough stretch at this spacing).
    """
    from pipeline.geom.topology import plane_crossings

    out = [resample(np.asarray(s, dtype=np.float64), spacing) for s in strands]
    for _ in range(8):
        pc = plane_crossings(out, vertex_gap=1e-9, eps=1e-9)
        bad = [h.point for h in pc.degenerate]
        if not bad:
            return out
        for k, s in enumerate(out):
            drop = np.zeros(len(s), dtype=bool)
            for p in bad:
                drop |= np.hypot(s[:, 0] - p[0], s[:, 1] - p[1]) < 1e-6
            drop[0] = drop[-1] = False
            out[k] = s[~drop]
    raise ValueError("the densified strands keep a crossing on a vertex")


def top_view_fault(paths3d, reference, visits, layer_z, strand_ids) -> str | None:
    """Why a 3D channel centreline does not tie the knot, or None when it does.

    Its top view (vertical runs collapsed) must have the reference's signed Gauss code,
    and at every visit the path must be at its layer's height: ``layer_z["top"]`` where
    the code says over, ``layer_z["bottom"]`` where under (to 1e-6 mm).

    Parameters
    ----------
    paths3d : list of (n, 3) float, mm
    reference : per strand, the (label, over, handedness) of Diagram.signed_code()
    visits : per strand, its tokens (``"3+"``) in order
    layer_z : dict, mm
    strand_ids : per strand, its name for the message
    """
    from pipeline.geom.topology import check_signed_code

    plans = []
    for path in paths3d:
        p = np.asarray(path)
        keep = np.ones(len(p), dtype=bool)
        keep[1:] = np.hypot(*np.diff(p[:, :2], axis=0).T) > 1e-9
        plans.append(p[keep])
    got = check_signed_code([p[:, :2] for p in plans], reference)
    if not got.ok:
        return f"top view lost the knot ({got.reason})"
    for k, (p, ss) in enumerate(zip(plans, got.visit_s)):
        z = np.interp(ss, cumulative_length(p[:, :2]), p[:, 2])
        for token, zk in zip(visits[k], z):
            want = layer_z[layer_of(token)]
            if abs(zk - want) > 1e-6:
                return (f"visit {token} of strand {strand_ids[k]} is at z = {zk:.2f} mm, not on its layer "
                        f"({want:.2f} mm)")
    return None


def _arc_of(pts, cum, p) -> float:
    """Arc length of the point of the polyline nearest to p."""
    p = np.asarray(p, dtype=np.float64)
    a, b = pts[:-1], pts[1:]
    d = b - a
    ll = np.einsum("ij,ij->i", d, d)
    u = np.clip(np.einsum("ij,ij->i", p - a, d) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    foot = a + u[:, None] * d
    i = int(np.argmin(np.einsum("ij,ij->i", foot - p, foot - p)))
    return float(cum[i] + u[i] * math.sqrt(ll[i]))


def _section_points(pts, cum, s_e, R, z_from, z_to) -> np.ndarray:
    """3D points of bend, vertical run, bend (the runs' end and start points excluded).

    Each bend is a quarter circle of radius R in the developed (arc length, z) plane
    over the plan curve, so the top view stays the loose strand itself; its tangent is
    vertical at the hole centre q = P(s_e).
    """
    up = 1.0 if z_to > z_from else -1.0
    phi = np.linspace(0.0, math.pi / 2, BEND_STEPS + 1)[1:]
    sig_a = -R + R * np.sin(phi)
    xy_a = np.array([point_at(pts, cum, s_e + s) for s in sig_a])
    bend_a = np.column_stack([xy_a, z_from + up * (R - R * np.cos(phi))])
    psi = np.linspace(0.0, math.pi / 2, BEND_STEPS + 1)[:-1]
    sig_b = R * (1 - np.cos(psi))
    xy_b = np.array([point_at(pts, cum, s_e + s) for s in sig_b])
    bend_b = np.column_stack([xy_b, z_to - up * R + up * R * np.sin(psi)])
    return np.vstack([bend_a, bend_b])


def bend_slices(plan, s_e: float, side: int, layer: str, *, R: float, c: float, floor_z: float, face_z: float,
                layer_z: float, overshoot: float = 0.5) -> list:
    """Convex slabs whose union is one bend's groove, open towards its piece's face.

    The outer wall of the bend, in the developed (σ, z) plane with σ the arc offset
    from the hole centre along the plan curve (σ < 0 before it for ``side`` −1, > 0
    after it for +1), is σ = side·(R − (R + c/2) sin φ), z = layer ± (R − (R + c/2) cos φ)
    for φ in [0, 90°]; the groove is everything between that wall and the piece's face
    ``face_z`` (plus ``overshoot``), across the channel width c. Returns (8, 3) point
    arrays, one convex slab per profile step (their hulls are unioned by the caller).
    """
    pts = np.asarray(plan, dtype=np.float64)
    cum = cumulative_length(pts)
    total = float(cum[-1])
    sgn = 1.0 if layer == "bottom" else -1.0  # bottom: floor rises to the face above
    phi = np.linspace(0.0, math.pi / 2, 19)
    sig = side * (R - (R + c / 2) * np.sin(phi))
    z = layer_z + sgn * (R - (R + c / 2) * np.cos(phi))
    sig = np.concatenate([[side * (R + overshoot)], sig])
    z = np.concatenate([[floor_z], z])
    top = face_z + sgn * overshoot
    out = []
    frames = []
    for s_, z_ in zip(sig, z):
        s_abs = min(total, max(0.0, s_e + s_))
        p = point_at(pts, cum, s_abs)
        d = point_at(pts, cum, min(total, s_abs + 0.5)) - point_at(pts, cum, max(0.0, s_abs - 0.5))
        d = d / np.linalg.norm(d)
        n = np.array([-d[1], d[0]]) * (c / 2)
        frames.append((p, n, z_))
    for (p0, n0, z0), (p1, n1, z1) in zip(frames, frames[1:]):
        quad = []
        for p, n, zz in ((p0, n0, z0), (p1, n1, z1)):
            for e in (p + n, p - n):
                quad += [[e[0], e[1], zz], [e[0], e[1], top]]
        out.append(np.array(quad))
    return out


def _dedupe(points) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(p, axis=0)) > 1e-9, axis=1)
    return np.ascontiguousarray(p[keep])


def min_plan_radius(points, spacing: float = 2.0) -> float:
    """Smallest radius of curvature (mm) of a plan polyline, from circumcircles of points
    ``spacing`` apart along it (inf for a straight line)."""
    pts = resample(np.asarray(points, dtype=np.float64), spacing / 2)
    if len(pts) < 5:
        return math.inf
    a, b, c = pts[:-4], pts[2:-2], pts[4:]
    ab, bc, ca = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(cross > 1e-12, ab * bc * ca / (2 * cross), np.inf)
    return float(r.min())


def turning_deg(points) -> float:
    """Total absolute turning of a plan polyline, degrees."""
    p = np.asarray(points, dtype=np.float64)
    d = np.diff(p, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    if len(d) < 2:
        return 0.0
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.angle(np.exp(1j * np.diff(ang)))
    return float(np.degrees(np.abs(turn).sum()))


def path_length(points) -> float:
    p = np.asarray(points, dtype=np.float64)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def slider_min_radius(channel_mm: float, slider_diameter_mm: float, slider_length_mm: float) -> float:
    """Least centreline radius of a bend a rigid slider passes (closed form).

    A slider of length l and diameter d in a square channel of side c bent to
    centreline radius R fits the annulus between r_i = R − c/2 and r_o = R + c/2 when
    its outer corners stay inside: (r_i + d)² + (l/2)² ≤ r_o², i.e.
    R ≥ ((d − c/2)² − (c/2)² + l²/4) / (2 (c − d)). Needs d < c.
    """
    c, d, l = float(channel_mm), float(slider_diameter_mm), float(slider_length_mm)
    if d >= c:
        return math.inf
    a, b = d - c / 2, c / 2
    return max(0.0, (a * a - b * b + l * l / 4) / (2 * (b - a)))


def slider_fits(channel_mm, slider_diameter_mm, slider_length_mm, radius_mm) -> bool:
    """Direct form of the slider test (used to check :func:`slider_min_radius`)."""
    c, d, l, R = map(float, (channel_mm, slider_diameter_mm, slider_length_mm, radius_mm))
    return d < c and (R - c / 2 + d) ** 2 + (l / 2) ** 2 <= (R + c / 2) ** 2 + 1e-9
