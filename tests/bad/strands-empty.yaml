# expect: strands
# expect: expected at least 1 entries, got 0
# line: 8
name: strands-empty
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands: []
