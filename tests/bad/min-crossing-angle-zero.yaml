# expect: tolerance.min_crossing_angle_deg: 0 in degrees is outside the sensible range [10.0, 90.0]
# expect: nearly a tangency
# line: 13
name: min-crossing-angle-zero
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
tolerance:
  min_crossing_angle_deg: 0
