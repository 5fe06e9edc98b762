# expect: fixture.channel_mm
# expect: 99 in mm is outside the sensible range [2.0, 30.0]
# line: 14
name: channel-too-wide
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
fixture:
  arrangement: auto
  channel_mm: 99
