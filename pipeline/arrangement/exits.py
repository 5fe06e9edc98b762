"""Where the channel's ends leave the block: per strand, the paths from its two ends to the
block's faces, square enough to the face and clear of every other channel (mm, block frame)."""

from __future__ import annotations

import math

import numpy as np

EXIT_MIN_DEG = 45.0  # a channel leaves the block at least this far from along its face
EXIT_TURNS_DEG = (0, 15, -15, 30, -30, 45, -45, 60, -60, 75, -75, 90, -90, 105, -105, 120, -120)


def exits(route, strands, lo, X, Y, dim, rods, rod_hole):
    """Per strand, the (head, tail) polylines from its ends to the block faces.

    Each end first tries its tangent; then arcs of radius 2c + R turning by 15°, 30°, …
    either way, then straight on. An exit is taken when it meets its face within 45° of
    square (``EXIT_MIN_DEG``) and keeps a channel and a wall from every other channel,
    vertical hole, rod and earlier exit (mm, block frame).
    """
    from shapely.geometry import LineString, Point
    from shapely.ops import substring

    c, wall, R = dim.c, dim.wall, dim.R
    need = c + wall + 0.5
    runs = [(r.strand, np.asarray(r.points) - lo) for r in route.runs]
    holes = [Point(np.asarray(s.q) - lo) for s in route.sections]
    rod_pts = [Point(p) for p in rods]
    placed, out = [], []
    for k, s in enumerate(strands):
        pts = np.asarray(s, dtype=np.float64) - lo
        ends = []
        for which, p, d in (("start", pts[0], pts[0] - pts[min(3, len(pts) - 1)]),
                            ("end", pts[-1], pts[-1] - pts[max(-4, -len(pts))])):
            others = [LineString(rp) for kk, rp in runs if kk != k]
            # the own strand, less the first 3 channels of it from this end (by arc length)
            own = pts if which == "start" else pts[::-1]
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(own, axis=0).T))])
            far = own[arc >= 3 * need]
            if len(far) > 1:
                others.append(LineString(far))
            near_own = LineString(own[arc < 3 * need + 1.0]) if (arc < 3 * need + 1.0).sum() > 1 else None
            chosen = None
            for turn in EXIT_TURNS_DEG:
                path = _exit_path(p, d, turn, 2 * c + R, X, Y)
                line = LineString(np.vstack([[p], path]))
                skip = c / 2 + wall + 0.5
                crosses_own = near_own is not None and line.length > skip and \
                    substring(line, skip, line.length).distance(near_own) < c / 2 + wall
                if not crosses_own and meets_face_at(np.vstack([[p], path]), X, Y) >= EXIT_MIN_DEG and \
                        all(line.distance(o) >= need for o in others + placed) and \
                        all(line.distance(h) >= need for h in holes) and \
                        all(line.distance(r) >= rod_hole + c / 2 + wall for r in rod_pts):
                    chosen = path
                    break
            if chosen is None:
                raise ValueError(f"the {which} of strand {k + 1} cannot reach the block's side a channel and a "
                                 f"wall clear of the other channels")
            placed.append(LineString(np.vstack([[p], chosen])))
            ends.append(chosen)
        out.append((ends[0][::-1], ends[1]))
    return out


def meets_face_at(path, X, Y) -> float:
    """The angle (degrees) between a channel's last stretch and the block face it ends on
    (90: square to the face). A channel meeting its face at a glancing angle leaves a
    feather edge of material between them, thinner than any wall."""
    a, b = np.asarray(path[-2], dtype=np.float64), np.asarray(path[-1], dtype=np.float64)
    d = b - a
    n = float(np.hypot(*d))
    if n < 1e-9:
        return 90.0
    on_x = min(abs(b[0]), abs(b[0] - X)) <= min(abs(b[1]), abs(b[1] - Y))
    return math.degrees(math.asin(min(1.0, abs(d[0 if on_x else 1]) / n)))


def _exit_path(p, d, turn_deg, radius, X, Y):
    """Points after p: an arc of ``radius`` turning by ``turn_deg`` (0: none) from direction
    d, then straight on to the face of [0, X] × [0, Y] (the last point is on the face)."""
    d = np.asarray(d, dtype=np.float64) / np.linalg.norm(d)
    pts, q = [], np.asarray(p, dtype=np.float64)
    if turn_deg:
        sgn = 1.0 if turn_deg > 0 else -1.0
        n = np.array([-d[1], d[0]]) * sgn
        centre = q + radius * n
        steps = max(2, int(abs(turn_deg) / 5))
        for a in np.radians(np.linspace(0, abs(turn_deg), steps + 1)[1:]):
            v = q - centre
            rot = np.array([[math.cos(sgn * a), -math.sin(sgn * a)], [math.sin(sgn * a), math.cos(sgn * a)]])
            pts.append(centre + rot @ v)
        t = math.radians(turn_deg)
        d = np.array([d[0] * math.cos(t) - d[1] * math.sin(t), d[0] * math.sin(t) + d[1] * math.cos(t)])
    seq = [q] + pts
    for i in range(1, len(seq)):  # the arc itself may reach the face
        a, b = seq[i - 1], seq[i]
        if not (0 <= b[0] <= X and 0 <= b[1] <= Y):
            face = _to_face(a, b - a, X, Y)
            return np.array(pts[:i - 1] + [face])
    return np.array(pts + [_to_face(seq[-1], d, X, Y)])


def _to_face(p, direction, X, Y):
    """Where the ray from p along direction leaves the rectangle [0, X] × [0, Y]."""
    d = np.asarray(direction, dtype=np.float64)
    n = np.linalg.norm(d)
    if n < 1e-9:
        return None
    d = d / n
    ts = []
    for i, (lo_, hi_) in enumerate(((0.0, X), (0.0, Y))):
        if d[i] > 1e-12:
            ts.append((hi_ - p[i]) / d[i])
        elif d[i] < -1e-12:
            ts.append((lo_ - p[i]) / d[i])
    t = min(ts)
    return p + t * d
