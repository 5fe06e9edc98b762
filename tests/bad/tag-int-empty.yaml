# expect: fixture.channel_mm: '' cannot be read as int
# line: 11
name: tag-int-empty
title: Bad input case
derivation: a one-crossing loop (bad-input test case); found by tests/test_fuzz.py (an IndexError in PyYAML's int constructor)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
fixture: {tightening: none, channel_mm: !!int ""}
