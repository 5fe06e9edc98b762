# expect: a crossing lies on a traced point at (200.0, 200.0) px
# expect: strand 'a' segment 0-1 and strand 'a' segment 3-4
# line: 10
name: crossing-on-vertex
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [200, 200], [100, 100]]
    gauss: "1+ 1-"
