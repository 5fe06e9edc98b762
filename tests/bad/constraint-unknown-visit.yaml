# expect: visit '9+' is not in any strand's Gauss code
# line: 13
name: constraint-unknown-visit
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
constraints:
  - {from: "1+", to: "1-", length_mm: 100}
  - {from: "9+", to: "1-", length_mm: 100}
