# expect: three or more strands pass through one point at (200.0, 200.0) px
# line: 7
name: three-strands-one-point
title: Bad input case
derivation: three straight strands through one point (test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 200], [300, 200]]
    gauss: "1+ 2+"
  - id: b
    points: [[200, 100], [200, 300]]
    gauss: "1- 3+"
  - id: c
    points: [[100, 100], [300, 300]]
    gauss: "2- 3-"
