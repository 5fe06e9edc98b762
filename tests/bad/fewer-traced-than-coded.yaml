# expect: passes 2 crossings in the drawing but its code lists 6
# expect: 1 crossings drawn in all, 3 coded
# expect: the drawing has fewer crossings than the code
# line: 12
name: fewer-traced-than-coded
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 2- 3+ 1- 2+ 3-"
