"""Distance constraints along the string (thesis §4.3, §4.3.3: "we move the
corresponding static rods parallel to the direction of the contact normal at
mid-point of the string contact to meet the distance constraint").

For each ``{from, to, length_mm}`` the length along the taut tight string between
the two crossing visits must come within :data:`TOLERANCE` of the target. The length
is measured with the passes stacked as the string lies: where two passes share a rod
the outer lies on the inner (:mod:`pipeline.geom.stacking`; the order is the loose
string's), which moves the crossing at that rod and lengthens the outer pass — 2 to
12 mm on the cloverleaf's 200 mm bows. Two moves, tried in turn, each a 1-D root find
(Brent) on its displacement t (mm):

1. the stationary rods touched inside the stretch move by t along their contact
   normals (centre → midpoint of the contact arc; outwards lengthens the stretch),
   pushing the string with them;
2. a stretch with no such rod (a bridge between knot units) is lengthened by a ramp:
   everything past the stretch — strand and the rods beside it — moves by t along
   the stretch's chord, the stretch itself ramped (:func:`pipeline.geom.deform.ramp_translation`).

A displacement is admissible while the rods' discs stay disjoint and the taut string
keeps the knot (the certificate). A target outside the admissible range is a user
error naming the constraint and the lengths that can be reached.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.artifacts import LengthConstraint
from pipeline.errors import KnotError
from pipeline.geom.deform import ramp_translation
from pipeline.geom.planar import min_pair_distance
from pipeline.geom.polyline import cumulative_length
from pipeline.geom.stack_order import pass_order
from pipeline.geom.stacking import StackingError, stacked_strands
from pipeline.geom.topology import check_signed_code

TOLERANCE = 0.005  # issue #11: within 0.5 % for the passes' real stacking
SOLVE_TOLERANCE = 0.002  # aim well inside it
MAX_ROUNDS = 6
MAX_DISPLACEMENT_MM = 400.0
RAMP_MARGIN = 0.3  # of a bridge at each end moves rigidly with its unit


CARRY_STEP_SHARE = 0.25  # of the disc radius: carry_curve's safe step

NORMAL_MOVE = "stationary rods moved along their contact normals"
#: How a host knot's lengths were met: the rods held still for it move with the rest afterwards.
NORMAL_MOVE_THEN_FREE = "rods moved along their contact normals, then tightened with the rest"


def meet_constraints(knot, diagram, rods, tight, stationary, strands, certify, string_diameter_mm: float):
    """Move stationary rods (or stretch bridges) until every length constraint holds.

    Parameters
    ----------
    tight : dict rod id → (2,) float, mm
    strands : list of (n, 2) float, mm — the homotopy representatives
    certify : callable(strands, centres) → (paths, certified or None)
    string_diameter_mm : float — how far a stacked pass lies outside the one below

    Returns
    -------
    tight, strands, report, stacking : the moved rods and strands, one
        ``(from, to, target_mm, achieved_mm, error_pct, how)`` per constraint, and the
        stacking they were measured with (which pass lies inside which, per rod).
    """
    cons = [c for c in knot.constraints if isinstance(c, LengthConstraint)]
    if not cons:
        return tight, strands, [], ""
    measure = _stacked_measure(diagram, certify, rods.disc_radius_mm, string_diameter_mm)
    state = {"tight": dict(tight), "strands": [np.asarray(s) for s in strands]}
    how = {}
    for _ in range(MAX_ROUNDS):
        done = True
        for con in cons:
            length = measure(con, state["tight"], state["strands"])
            if length is None:
                raise KnotError("the tight configuration does not keep the knot", where=f"constraints[{con.index}]")
            if abs(length - con.length_mm) <= SOLVE_TOLERANCE * con.length_mm:
                continue
            done = False
            how[con.index] = _solve_one(con, diagram, rods, state, stationary, certify, length, measure)
        if done:
            break
    report = []
    for con in cons:
        length = measure(con, state["tight"], state["strands"])
        if length is None:
            raise KnotError(f"meeting constraint {con.from_visit} → {con.to_visit} loses the knot",
                            where=f"constraints[{con.index}]", fix="check the constraints' lengths")
        error = 100.0 * (length - con.length_mm) / con.length_mm
        if abs(error) > 100 * TOLERANCE:
            raise KnotError(f"constraint {con.from_visit} → {con.to_visit}: reached {length:.1f} mm of "
                            f"{con.length_mm:g} mm ({error:+.1f} %) after {MAX_ROUNDS} rounds",
                            where=f"constraints[{con.index}]", fix="the constraints pull against each other: "
                                                                   "check their lengths")
        report.append((con.from_visit, con.to_visit, con.length_mm, float(length), float(error),
                       how.get(con.index, "already met")))
    return state["tight"], state["strands"], report, measure.stacking(state["tight"], state["strands"])


def _stretch_on(check, diagram, con):
    for k, strand in enumerate(diagram.strands):
        if con.from_visit in strand.visits and con.to_visit in strand.visits:
            s = sorted(check.visit_s[k][strand.visits.index(v)] for v in (con.from_visit, con.to_visit))
            return k, s[0], s[1]
    raise KnotError(f"constraint {con.from_visit} → {con.to_visit} joins two different strands",
                    where=f"constraints[{con.index}]", fix="a length along the string needs both visits on one strand")


def _stacked_measure(diagram, certify, disc_r, string_d):
    """``measure(con, tight, strands)`` → the constraint's length (mm) along the taut string
    with its passes stacked, or None where the configuration does not keep the knot;
    ``measure.stacking(tight, strands)`` says which passes lie on which.

    The stacked curves are checked for the knot's signed code; where the stacking model
    does not apply (:class:`pipeline.geom.stacking.StackingError`) or its curves lose the
    code, the length is the unstacked certificate's and the note says why."""
    reference = diagram.signed_code()
    done: dict = {}

    def stacked(tight, strands):
        ids = sorted(tight)
        centres = [tight[i] for i in ids]
        try:
            paths, found = certify(strands, centres)
        except (ValueError, RuntimeError):
            return None
        if found is None:
            return None
        key = tuple(id(p) for p in paths)
        if key not in done:
            order = pass_order(paths, strands)
            note = "no two passes share an angle on a rod"
            check = found[1]
            if order:
                try:
                    result = stacked_strands(paths, centres, disc_r, string_d, order)
                    got = check_signed_code(list(result.curves), reference)
                    if got.ok:
                        check, note = got, _order_text(order, paths, ids)
                    else:
                        note = f"passes unstacked: stacked, the string would lose the knot ({got.reason})"
                except StackingError as e:
                    note = f"passes unstacked: {e}"
            done[key] = (paths, check, note)
        return done[key]

    def measure(con, tight, strands):
        got = stacked(tight, strands)
        if got is None:
            return None
        _, s0, s1 = _stretch_on(got[1], diagram, con)
        return s1 - s0

    measure.stacking = lambda tight, strands: (stacked(tight, strands) or (None, None, "no taut string"))[2]
    return measure


def _order_text(order, paths, ids) -> str:
    """'rod 3: the pass at 320 mm under the one at 731 mm; …' (s along the strand, inner first)."""
    parts = []
    for disc, passes in sorted(order.items()):
        where = []
        for k, piece in passes:
            c = next(c for c in paths[k].contacts if c.piece == piece)
            where.append(f"{(c.s_start + c.s_end) / 2:.0f} mm" + (f" of strand {k}" if len(paths) > 1 else ""))
        parts.append(f"rod {ids[disc]}: the pass at " + " inside the one at ".join(where))
    return "; ".join(parts)


def _admissible(tight, disc_r) -> bool:
    return min_pair_distance(list(tight.values())) >= 2 * disc_r


def _solve_one(con, diagram, rods, state, stationary, certify, length, measure):
    tight, strands = state["tight"], state["strands"]
    paths, found = certify(strands, [tight[i] for i in sorted(tight)])
    k, s0, s1 = _stretch_on(found[1], diagram, con)
    ids = sorted(tight)
    movers = {}
    for c in paths[k].contacts:
        rod = ids[c.disc]
        if rod in stationary and c.s_start >= s0 and c.s_end <= s1:  # wholly inside the stretch
            arc = paths[k].pieces[c.piece]
            mid = arc.start_angle + arc.sweep / 2
            movers[rod] = np.array([math.cos(mid), math.sin(mid)])
    attempts = []
    if movers:
        attempts.append((NORMAL_MOVE, _normal_move(tight, strands, movers, rods.disc_radius_mm)))
    attempts.append(("bridge stretched", _ramp_move(con, diagram, tight, strands, found[1], k)))
    reasons = []
    for how, move in attempts:
        result = _root(con, move, measure, rods.disc_radius_mm, length)
        if isinstance(result, tuple):
            state["tight"], state["strands"] = result
            return how
        reasons.append(result)
    raise KnotError(f"constraint {con.from_visit} → {con.to_visit} = {con.length_mm:g} mm cannot be met: "
                    + "; ".join(reasons), where=f"constraints[{con.index}]",
                    fix="choose a length the knot can take (see the reachable range) or drop the constraint")


def _normal_move(tight, strands, movers, disc_r):
    """Move ``movers`` along their normals; the strand goes with them (a rod pushes the
    string, it never passes through it: :func:`pipeline.geom.follow.carry_curve`).

    The string is carried on a fixed grid of ``t`` (steps of a quarter disc radius,
    carry_curve's safe step), each grid state kept, and from the last grid point short
    of ``t`` by one partial step: the root finder's trial moves then re-carry only the
    grid steps no trial has reached yet, not the whole way from 0 each time."""
    from pipeline.geom.follow import carry_curve

    ids = sorted(tight)
    before = np.array([tight[i] for i in ids])
    normal = np.array([movers[i] if i in movers else (0.0, 0.0) for i in ids], dtype=np.float64)
    h = CARRY_STEP_SHARE * disc_r
    grid = {(0, 1.0): [np.asarray(s, dtype=np.float64) for s in strands],
            (0, -1.0): [np.asarray(s, dtype=np.float64) for s in strands]}

    def at_grid(k, sign):
        done = max(j for j, g in grid if g == sign and j <= k)
        carried = grid[(done, sign)]
        for j in range(done, k):
            a, b = before + sign * j * h * normal, before + sign * (j + 1) * h * normal
            carried = [carry_curve(c, a, b) for c in carried]
            grid[(j + 1, sign)] = carried
        return carried

    def move(t):
        moved = dict(tight)
        for rod, n in movers.items():
            moved[rod] = tight[rod] + t * n
        sign = 1.0 if t >= 0 else -1.0
        k = int(math.floor(abs(t) / h))
        carried = at_grid(k, sign)
        if abs(t) > k * h:
            a, b = before + sign * k * h * normal, before + t * normal
            carried = [carry_curve(c, a, b) for c in carried]
        return moved, carried

    return move


def _ramp_move(con, diagram, tight, strands, check, k):
    """Translate everything past the stretch along its chord, ramping the stretch."""
    strand = strands[k]
    cum = cumulative_length(strand)
    visits = diagram.strands[k].visits
    frac = [diagram.strands[k].visit_s[visits.index(v)] / diagram.strands[k].length_mm
            for v in (con.from_visit, con.to_visit)]
    a, b = sorted(f * cum[-1] for f in frac)
    pa, pb = (np.array([np.interp(s, cum, strand[:, 0]), np.interp(s, cum, strand[:, 1])]) for s in (a, b))
    direction = (pb - pa) / max(np.hypot(*(pb - pa)), 1e-12)
    # Rods beside the part that moves go with it (nearest strand vertex past the stretch).
    after = {rod for rod, p in tight.items() if cum[int(np.argmin(np.hypot(*(strand - p).T)))] > b}

    # Ramp only the middle of the stretch: its ends run out of the knot units beside
    # rods that stay with their unit.
    ra, rb = a + RAMP_MARGIN * (b - a), b - RAMP_MARGIN * (b - a)

    def move(t):
        moved = {rod: (p + t * direction if rod in after else p) for rod, p in tight.items()}
        new = list(strands)
        new[k] = ramp_translation(strand, ra, rb, t * direction)
        return moved, new

    return move


def _root(con, move, measure, disc_r, length):
    """Solve length(t) = target by bracketing then Brent; return (tight, strands) or a reason."""
    from pipeline.geom.brent import brentq  # scipy's, step for step, without importing scipy.optimize

    moves, values = {}, {}

    def moved_at(t):
        # move and measure are pure in t: Brent's root is a point it evaluated, and it is
        # checked and returned, so each t is moved (carried, re-solved) once, not three times
        key = float(t).hex()   # -0.0 apart from 0.0
        if key not in moves:
            moves[key] = move(t)
        return moves[key]

    def f(t):
        key = float(t).hex()
        if key not in values:
            moved, new = moved_at(t)
            if not _admissible(moved, disc_r):
                values[key] = None
            else:
                got = measure(con, moved, new)
                values[key] = None if got is None else got - con.length_mm
        return values[key]

    sign = 1.0 if length < con.length_mm else -1.0
    lo, f_lo = 0.0, length - con.length_mm
    step, t = 1.0, 0.0
    reached = length
    while abs(t) < MAX_DISPLACEMENT_MM:
        t = lo + sign * step
        value = f(t)
        if value is None:
            if step < 0.05:
                break
            step /= 2.0
            continue
        reached = value + con.length_mm
        if value * f_lo <= 0:
            root = brentq(lambda x: _finite(f(x)), lo, t, xtol=1e-3)
            check = f(root)
            if check is None or abs(check) > SOLVE_TOLERANCE * con.length_mm:
                # Brent closed in on where the move stops being admissible, not on a root.
                return f"the length jumps at {reached:.1f} mm where the move stops keeping the knot"
            return moved_at(root)
        lo, f_lo = t, value
        step *= 2.0
    return f"moving that way reaches only {reached:.1f} mm (from {length:.1f} mm)"


def _finite(value):
    return 1e9 if value is None else value
