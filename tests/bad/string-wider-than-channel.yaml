# expect: material.string_diameter_mm: a 7.5 mm channel cannot hold a 20 mm string
# expect: fix: use a string of at most 6.9 mm
# line: 13
name: string-wider-than-channel
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
material:
  string_diameter_mm: 20
