# expect: the drawing is 0.0012 mm across
# line: 7
name: drawing-tiny
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: 
  mm_per_px: 0.1

strands:
  - id: a
    points: [[0, 0.01], [0.01, 0], [0.012, 0.005], [0.01, 0.01], [0, 0]]
    gauss: "1+ 1-"
