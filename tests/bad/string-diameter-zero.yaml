# expect: material.string_diameter_mm
# expect: 0 in mm is outside the sensible range
# line: 13
name: string-diameter-zero
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
material:
  string_diameter_mm: 0
