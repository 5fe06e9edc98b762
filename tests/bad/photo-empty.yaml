# expect: source.photo: the text is empty
# line: 6
name: photo-empty
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3, photo: ''}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
