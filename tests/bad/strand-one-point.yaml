# expect: strands[0].points
# expect: expected at least 2 entries, got 1
# line: 10
name: strand-one-point
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300]]
    gauss: "1+ 1-"
