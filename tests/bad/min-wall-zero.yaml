# expect: tolerance.min_wall_mm: a 0 mm wall is thinner than one nozzle width
# expect: raise tolerance.min_wall_mm to at least 0.4 mm
# line: 13
name: min-wall-zero
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
tolerance:
  min_wall_mm: 0
