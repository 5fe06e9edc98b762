# expect: strand id 'a' is used twice
# line: 11
name: duplicate-strand-id
title: Bad input case
derivation: two one-crossing loops crossing each other, same id (test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
  - id: a
    points: [[150, 300], [350, 100], [400, 200], [350, 300], [150, 100]]
    gauss: "2+ 2-"
