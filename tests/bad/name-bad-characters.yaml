# expect: name: 'Over_Hand!' is not allowed here
# expect: lower-case letters, digits and '-'
# line: 4
name: "Over_Hand!"
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
