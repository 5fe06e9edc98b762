# expect: 'extends' names another knot
# expect: write the name of a knot in the library
# line: 4
extends: Double Coin
name: extends-bad-name
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
