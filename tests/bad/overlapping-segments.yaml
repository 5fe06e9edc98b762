# expect: overlapping segments at (100.0, 200.0) px
# expect: strand 'a' segment 0-1 and strand 'a' segment 3-4
# line: 10
name: overlapping-segments
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[0, 200], [200, 200], [200, 100], [300, 200], [100, 200], [100, 300]]
    gauss: "1+ 1-"
