# expect: the strands cross at only 11.4° at (175.0, 196.2) px; the minimum is 20°
# line: 9
name: shallow-crossing
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 200], [300, 190], [350, 250], [300, 215], [100, 185]]
    gauss: "1+ 1-"
