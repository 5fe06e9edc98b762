# expect: material: expected a mapping (key: value), got a number
# line: 13
name: group-not-a-mapping
title: Bad input case
derivation: a one-crossing loop (bad-input test case); found by tests/test_fuzz.py (a TypeError before the fix)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
fixture:
  tightening: none
material: 5
