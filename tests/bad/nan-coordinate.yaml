# expect: strands[0].points[2][0]
# expect: nan is not a finite number
# line: 11
name: nan-coordinate
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100],
             [.nan, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
