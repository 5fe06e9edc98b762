# expect: token 1 '1234567890+' is not a crossing visit
# line: 10
name: label-too-long
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1234567890+ 1234567890-"
