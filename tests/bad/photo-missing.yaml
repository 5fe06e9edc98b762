# expect: source.photo: the photo
# expect: does not exist
# line: 7
name: photo-missing
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3, photo: photos/photo-missing.jpg}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
