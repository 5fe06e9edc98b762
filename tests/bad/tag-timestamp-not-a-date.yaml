# expect: unexpected value 'x'
# expect: fix: quote it if it is text
# line: 5
name: tag-timestamp-not-a-date
title: !!timestamp x
derivation: a one-crossing loop (bad-input test case); found by tests/test_fuzz.py before the fixes (an AttributeError in PyYAML's constructor)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
