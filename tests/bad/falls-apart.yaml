# expect: the drawing falls apart into 2 pieces
# line: 7
name: falls-apart
title: Bad input case
derivation: two separate one-crossing loops (test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
  - id: b
    points: [[500, 300], [700, 100], [750, 200], [700, 300], [500, 100]]
    gauss: "2+ 2-"
