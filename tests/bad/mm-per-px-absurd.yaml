# expect: source.mm_per_px
# expect: 50 in mm per px is outside the sensible range
# line: 8
name: mm-per-px-absurd
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: 
  mm_per_px: 50

strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
