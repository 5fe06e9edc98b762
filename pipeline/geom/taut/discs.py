"""Disc geometry and radius continuation for :mod:`pipeline.geom.taut.path`.

For a fixed list of anchors (P, discs with sides, Q) the taut path is closed
form (:func:`_realize`); :func:`_fixup` edits the anchor list at one radius
scale until the path is locally taut, keeping the homotopy class with
reference polylines; :func:`continuation` drives the radius scale t from 0
(the point-obstacle geodesic) to 1 and certifies each accepted step with the
homotopy word.  See the :mod:`pipeline.geom.taut.path` docstring for the maths.
All lengths in mm, angles in rad.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.geom.taut.sleeve import orient, orient_many
from pipeline.geom.taut.word import homotopy_word

_TWO_PI = 2.0 * math.pi
WORD_ARC_STEP = math.pi / 4  # chord step for homotopy sampling of arcs; must stay < pi
_MAX_STEPS = 400  # continuation steps (accepted + rejected) before giving up
_MIN_DT = 1e-9  # smallest continuation step in the radius scale t


def seg_dist(a, b, C):
    """(k, m) distances (mm) from centres C (m, 2) to segments a[j]->b[j] ((k, 2) each)."""
    return offset_distance((b[:, 0] - a[:, 0])[:, None], (b[:, 1] - a[:, 1])[:, None],
                           C[None, :, 0] - a[:, 0][:, None], C[None, :, 1] - a[:, 1][:, None])


def offset_distance(dx, dy, wx, wy):
    """Distances (mm) from points to segments, given each segment's vector (dx, dy) and the
    point less the segment's start (wx, wy), elementwise over any broadcast shape: the one
    formula of :func:`seg_dist` (all pairs) and of the intrusion check (chosen pairs,
    :mod:`pipeline.geom.taut.intrusion`), so both give the same floats."""
    ll = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (wx * dx + wy * dy) / ll
    s = np.where(ll > 0, np.clip(s, 0.0, 1.0), 0.0)
    return np.hypot(wx - s * dx, wy - s * dy)


def _winding(loops, C) -> np.ndarray:
    """(len(loops), m) int winding numbers of centres C (m, 2) about closed polygons.

    ``loops`` is a list of (p_i, 2) float arrays (mm), implicitly closed.  Crossing
    rule with half-open y intervals and exact orientation signs; O(sum p_i * m).
    """
    a = np.vstack(loops)
    b = np.vstack([np.roll(lp, -1, axis=0) for lp in loops])
    owner = np.repeat(np.arange(len(loops)), [len(lp) for lp in loops])
    ay, by, cy = a[:, 1][:, None], b[:, 1][:, None], C[:, 1][None, :]
    up = (ay <= cy) & (by > cy)
    down = (by <= cy) & (ay > cy)
    e, c = np.nonzero(up | down)
    W = np.zeros((len(loops), len(C)), dtype=np.int64)
    if len(e):
        o = orient_many(a[e], b[e], C[c])
        contrib = np.where(up[e, c], (o > 0).astype(np.int64), -(o < 0).astype(np.int64))
        np.add.at(W, (owner[e], c), contrib)
    return W


def _split_ref(ref, c):
    """Split reference polyline ``ref`` at its point p* closest to ``c`` and route both
    halves through c: (ref[..k], p*, c) and (c, p*, ref[k+1..])."""
    d = seg_dist(ref[:-1], ref[1:], c[None, :])[:, 0]
    k = int(np.argmin(d))
    a, e = ref[k], ref[k + 1] - ref[k]
    ll = float(e @ e)
    s = min(1.0, max(0.0, float((c - a) @ e) / ll)) if ll > 0 else 0.0
    p = a + s * e
    return np.vstack([ref[:k + 1], p, c]), np.vstack([c, p, ref[k + 1:]])


def _arc_chords(c, r, p_from, sweep) -> np.ndarray:
    """Interior chord vertices ((n-1, 2), mm) of an arc from p_from by ``sweep``, step < pi/4."""
    a0 = math.atan2(p_from[1] - c[1], p_from[0] - c[0])
    n = max(1, math.ceil(abs(sweep) / WORD_ARC_STEP))
    ang = a0 + sweep * np.arange(1, n) / n
    return np.c_[c[0] + r * np.cos(ang), c[1] + r * np.sin(ang)]


# --------------------------------------------------------------------------- #
# Disc geometry for a fixed anchor list                                        #
# --------------------------------------------------------------------------- #


def _realize(P0, Q0, C, R, ids, sig, refs, t):
    """Tangent geometry for anchors P, discs ids (sides sig), Q at radius scale t.

    Segment j joins anchor j to j+1.  With signed radii rho (= sigma*t*r, 0 at
    the ends) and D = c_{j+1} - c_j, Delta = rho_{j+1} - rho_j, the tangent
    direction is u = (L*D - Delta*perp(D)) / |D|^2, L = sqrt(|D|^2 - Delta^2),
    and the tangent points are c - rho*perp(u) (perp = +90 deg rotation).
    Returns (starts, ends, u, L, sweeps) or None when an anchor pair has no
    such tangent (same/overlapping disc).
    """
    k = len(ids)
    idx = np.asarray(ids, dtype=np.intp)
    A = np.empty((k + 2, 2))
    A[0], A[-1] = P0, Q0
    rho = np.zeros(k + 2)
    if k:
        A[1:-1] = C[idx]
        rho[1:-1] = t * np.asarray(sig, dtype=float) * R[idx]
    D = A[1:] - A[:-1]
    dd = np.einsum("ij,ij->i", D, D)
    delta = rho[1:] - rho[:-1]
    L2 = dd - delta * delta
    if np.any(L2 < -1e-9 * dd) or (k and np.any(dd == 0)):
        return None
    L = np.sqrt(np.maximum(L2, 0.0))
    pD = np.stack([-D[:, 1], D[:, 0]], axis=1)
    if np.any(dd == 0):  # P == Q, no contacts: any direction
        u = np.array([[1.0, 0.0]])
    else:
        u = (L[:, None] * D - delta[:, None] * pD) / dd[:, None]
        u /= np.hypot(u[:, 0], u[:, 1])[:, None]
    pu = np.stack([-u[:, 1], u[:, 0]], axis=1)
    starts = A[:-1] - rho[:-1, None] * pu
    ends = A[1:] - rho[1:, None] * pu
    starts[0], ends[-1] = P0, Q0
    d = np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0], np.einsum("ij,ij->i", u[:-1], u[1:]))
    ref = np.asarray(refs, dtype=float)
    sweeps = d + _TWO_PI * np.round((ref - d) / _TWO_PI)
    return starts, ends, u, L, sweeps


def _fixup(P0, Q0, C, R, ids, sig, refs, t, tol, max_iter, ref_polys):
    """Drop/insert anchors at scale t until locally taut; None if that fails.

    Homotopy bookkeeping: ``ref_polys[j]`` is a reference polyline for segment
    j in the right class (from the last accepted state, or the pre-drop
    geometry), running between points of the segment's two anchor discs, or
    None when the segment is itself known to be in the class.  The closed loop
    "segment + reversed reference" (closed by chords inside the anchor discs,
    which hold no other centre) winds around exactly the centres the segment
    has slid across; those discs are inserted (the farthest first: it is on the
    hull), on the side the reference passes them.  Discs merely cut by the
    segment are inserted on the side the segment passes their centre (same as
    the reference's, since the centre is outside the loop).  Only a state with
    no violation is used as reference for drops (sweep sign lost: the string
    leaves that disc; two passes of a disc that become adjacent merge, their
    sweeps adding up).  Clearance is cached per anchor pair (a segment's
    geometry depends only on its anchors at fixed t).
    """
    ids, sig, refs, ref_polys = list(ids), list(sig), list(refs), list(ref_polys)
    Rt = t * R
    cut_cache: dict = {}
    loop_cache: dict = {}
    for _ in range(max_iter):
        g = _realize(P0, Q0, C, R, ids, sig, refs, t)
        if g is None:
            return None
        starts, ends, u, L, sweeps = g
        refs = sweeps.tolist()
        k = len(ids)
        if len(C):
            keys = [(-1, 0)] + list(zip(ids, sig)) + [(-2, 0)]
            pair = list(zip(keys[:-1], keys[1:]))
            todo = [j for j in range(k + 1) if pair[j] not in cut_cache]
            if todo:
                pen = Rt[None, :] - seg_dist(starts[todo], ends[todo], C)
                for row, j in enumerate(todo):
                    for a_id, _ in pair[j]:  # tangent to its own discs: never "cuts" them
                        if a_id >= 0:
                            pen[row, a_id] = -np.inf
                    i = int(np.argmax(pen[row]))
                    cut_cache[pair[j]] = (float(pen[row, i]), i)
            todo = [j for j in range(k + 1) if ref_polys[j] is not None and (pair[j], id(ref_polys[j])) not in loop_cache]
            if todo:
                loops = [np.vstack([starts[j], ends[j], ref_polys[j][::-1]]) for j in todo]
                W = _winding(loops, C)
                for row, j in enumerate(todo):
                    w = W[row] != 0
                    for a_id, _ in pair[j]:
                        if a_id >= 0:
                            w[a_id] = False
                    inside = np.flatnonzero(w)
                    if len(inside):
                        dist = seg_dist(starts[j:j + 1], ends[j:j + 1], C[inside])[0]
                        hit = (float(dist.max()), int(inside[int(np.argmax(dist))]))
                    else:
                        hit = None
                    loop_cache[(pair[j], id(ref_polys[j]))] = (hit, ref_polys[j], w)
            best = None
            for j in range(k + 1):
                hit = loop_cache[(pair[j], id(ref_polys[j]))][0] if ref_polys[j] is not None else None
                if hit is not None:
                    cand = (2, hit[0], j, hit[1])  # slid across a centre: fix first
                else:
                    pen_j, i = cut_cache[pair[j]]
                    if pen_j <= tol:
                        continue
                    cand = (1, pen_j, j, i)
                if best is None or cand[:2] > best[:2]:
                    best = cand
            if best is not None:
                _, _, j, i = best
                o = orient(*starts[j], *ends[j], *C[i])
                if o == 0:
                    return None
                side = 1 if o > 0 else -1
                if ref_polys[j] is not None and loop_cache[(pair[j], id(ref_polys[j]))][2][i]:
                    side = -side  # the segment slid across this centre: go back round it
                ref = ref_polys[j] if ref_polys[j] is not None else np.stack([starts[j], ends[j]])
                left, right = _split_ref(ref, C[i])
                ids.insert(j, int(i))
                sig.insert(j, side)
                refs.insert(j, 0.0)
                ref_polys[j:j + 1] = [left, right]
                continue
        # No violation: every segment is clear and in the class; it is its own reference.
        ref_polys = [None] * (k + 1)
        if k:
            score = np.asarray(sig) * sweeps
            q = int(np.argmin(score))
            if score[q] <= 0.0:
                c, r = C[ids[q]], Rt[ids[q]]
                merged = np.vstack([starts[q], ends[q], _arc_chords(c, r, ends[q], refs[q]), starts[q + 1], ends[q + 1]])
                s_q = refs[q]
                del ids[q], sig[q], refs[q]
                ref_polys[q:q + 2] = [merged]
                if 0 < q < len(ids) and ids[q - 1] == ids[q]:
                    if sig[q - 1] != sig[q]:
                        return None
                    refs[q - 1] = refs[q - 1] + s_q + refs[q]
                    del ids[q], sig[q], refs[q]
                    del ref_polys[q]
                continue
        return ids, sig, refs, g
    return None


def _state_polyline(starts, ends, C, R, ids, sweeps, t):
    """(N, 2) polyline homotopic (rel. centres) to the realized path at scale t:
    arcs become chords of angular step < pi, which stay inside their own disc
    and so cross no other centre and keep the winding about their own."""
    out = [starts[:1], ends[:1]]
    for q, dsc in enumerate(ids):
        out += [_arc_chords(C[dsc], t * R[dsc], ends[q], sweeps[q]), starts[q + 1:q + 2], ends[q + 1:q + 2]]
    return np.vstack(out)


def continuation(P0, Q0, C, R, bends, target, tol):
    """Grow the radii from 0 (point geodesic) to their values; certified steps.

    Parameters
    ----------
    P0, Q0 : (2,) float, mm
        Fixed ends.
    C : (m, 2) float, mm
    R : (m,) float, mm
    bends : list of (int, int, float)
        Point geodesic from :func:`pipeline.geom.taut.sleeve.point_geodesic`.
    target : tuple
        Homotopy word of the input.
    tol : float, mm
        Clearance tolerance.

    Returns
    -------
    ids : list of int
        Discs touched, in path order.
    sig : list of int
        +1 ccw / -1 cw per contact.
    geometry : tuple
        ``(starts, ends, u, L, sweeps)`` of :func:`_realize` at t = 1.

    Notes
    -----
    A step t -> t' is accepted iff :func:`_fixup` converges and the word of
    the result equals ``target``; otherwise the step is halved (step doubles
    again after a success).  Raises RuntimeError below a 1e-9 step.
    """
    ids = [b[0] for b in bends]
    sig = [b[1] for b in bends]
    refs = [b[2] for b in bends]
    max_iter = _max_iter(ids, C)
    g0 = _realize(P0, Q0, C, R, ids, sig, refs, 0.0)  # the point geodesic itself
    ref_polys = [np.stack([a, b]) for a, b in zip(g0[0], g0[1])]
    t, dt = 0.0, 1.0
    for _ in range(_MAX_STEPS):
        t1 = 1.0 if t + dt >= 1.0 - 1e-15 else t + dt
        res = _certified_step(P0, Q0, C, R, ids, sig, refs, t1, tol, max_iter, ref_polys, target)
        if res is not None:
            ids, sig, refs, g = res
            t = t1
            if t1 == 1.0:
                return ids, sig, g
            ref_polys = [np.stack([a, b]) for a, b in zip(g[0], g[1])]
            dt = min(2.0 * dt, 1.0)
            continue
        dt *= 0.5
        if dt < _MIN_DT:
            break
    raise RuntimeError(f"taut-path continuation did not converge (reached radius scale t={t:.6g})")


def warm_start(P0, Q0, C, R, anchors, target, tol):
    """The taut path from a nearby solution's anchors, or None where that does not serve.

    ``anchors``: ((disc, side ±1, sweep rad), ...), the contacts of the taut path of a
    nearby configuration (the same discs, moved a little: a step of a motion). The
    fix-ups run once at full radius from them, with every segment taken as its own
    reference (no slid-across test, so a segment that has crossed a centre is caught by
    the word below instead). The result is accepted on the continuation's own terms:
    the fix-ups converged (every segment clears every disc, every arc wraps a positive
    angle) and its homotopy word is ``target``; then it is the unique locally shortest
    path of the class (see :mod:`pipeline.geom.taut.path`), the very anchors and sides
    the continuation from the point geodesic reaches, and the same floats (the sweeps'
    branch is the one nearest a reference within π of it, the true sweep). Otherwise
    None: the caller solves from scratch.

    Returns (ids, sig, geometry) as :func:`continuation`, or None.
    """
    if any(not 0 <= a[0] < len(C) for a in anchors):
        return None
    ids = [int(a[0]) for a in anchors]
    sig = [int(a[1]) for a in anchors]
    refs = [float(a[2]) for a in anchors]
    res = _certified_step(P0, Q0, C, R, ids, sig, refs, 1.0, tol, _max_iter(ids, C), [None] * (len(ids) + 1),
                          target)
    return None if res is None else (res[0], res[1], res[3])


def _max_iter(ids, C) -> int:
    """The fix-ups' iteration bound for a start of these anchors among discs C."""
    return 64 + 8 * (len(ids) + len(C))


def _certified_step(P0, Q0, C, R, ids, sig, refs, t, tol, max_iter, ref_polys, target):
    """One accepted state at radius scale ``t``, or None: the fix-ups from these anchors
    converge (:func:`_fixup`) and the result's homotopy word is ``target``. Returns
    ``(ids, sig, refs, geometry)`` as :func:`_fixup` does."""
    res = _fixup(P0, Q0, C, R, ids, sig, refs, t, tol, max_iter, ref_polys)
    if res is None:
        return None
    n_ids, _, _, g = res
    return res if homotopy_word(_state_polyline(g[0], g[1], C, R, n_ids, g[4], t), C) == target else None
