# expect: strands[0].points[1]
# expect: expected 2 entries, got 3
# line: 10
name: point-three-coordinates
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100, 5], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
