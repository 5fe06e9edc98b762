"""Harness bend (ABOK #1474): the description tools/knotgen.py draws knots/harness-bend.yaml from.

Built in space, so that its over/under is that of a real curve: each strand is given as control
points (x, y, z), mm, z towards the viewer, and the generator reads every crossing's over and under
off the heights. Strand b is strand a turned half round the z axis (x, y, z) → (−x, −y, z).
"""

E = 22.0  # half the eye's height: a's body runs along y = +E, b's along y = −E


def _hitch_of_a():
    """Strand a: its standing part from the left along the top of the eye, then its hitch round b's
    body at the right (down in front of b, round behind it, and back up), then its end, which
    passes under a's own loaded part into the eye and leaves it under b's body (every end of a
    fixture's string must reach the block's outside)."""
    body = [(-100, E, 0), (-70, E, 0), (-40, E, 0), (-10, E, 0), (14, E, 0), (30, E - 2, 0.5)]
    down = [(41, E - 12, 2), (44, -6, 4), (46, -E, 7), (49, -E - 14, 4)]  # in front of b (over it)
    round_ = [(65, -E - 24, 0), (81, -E - 14, -4), (84, -E, -7), (82, -E + 10, -5)]  # behind b
    end = [(72, -6, -4), (56, -7, -3), (40, -8, -3), (24, -10, -3)]  # under a's own part, into the eye
    out = [(14, -16, -3), (9, -E - 4, -3), (7, -E - 16, -2), (6, -E - 28, -1)]  # out of the eye, under b
    return body + down + round_ + end + out


A = _hitch_of_a()
B = [(-x, -y, z) for x, y, z in A]

KNOT = {
    "name": "harness-bend",
    "title": "Harness bend",
    "size_mm": 176,
    "mm_per_px": 0.2,
    "strands": [
        {"id": "a", "controls": A},
        {"id": "b", "controls": B},
    ],
    "derivation": """
Harness bend (parcel or drawing bend), ABOK #1474; two strands. No code in the thesis text
(Table 4.1 shows a photo): derived from the descriptions of ABOK #1474 and #1420 and the
Wikipedia article, built as a curve in space and projected. ABOK ties it as a crossing knot made
by one end round the other rope, drawn up under tension, then the other end half hitched round the
first rope's standing part: each rope makes one hitch round the other's body, and both ends are
caught between the two ropes in the elliptical eye between the hitches. Both hitches have one form
here (ABOK's crossing knot and half hitch differ in how they are tied and drawn up, not in their
crossings): the end goes down in front of the other rope, back up behind it, and under its own
loaded part into the eye, three crossings each. A fixture's string must leave the block, so each
end then leaves the eye under the other rope's body: eight crossings. Strand a's standing part is
at the upper left, its hitch round b at the right; b is a turned half round. Read a from its
standing end, then b from its standing end; crossings numbered by first meeting; the over/under of
each crossing is read off the heights of the curve in space (tools/knotgen.py).
Closed without a new crossing, round the outside (SnapPy): each strand on itself gives the Hopf
link (linking number -1: the two hitches hook the ropes together once); a's tail joined to b's
standing end and b's tail to a's standing end give the unknot.
""",
    "tail": """
fixture:
  tightening: none         # pulling the standing parts apart tightens it (thesis §4.2): four pieces, no rods
""",
}
