# expect: 'maybe' cannot be read as bool
# line: 11
name: tag-bool-not-a-bool
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
fixture: {tightening: !!bool maybe}
