# expect: photo path '../../etc/passwd' leaves the knot library
# line: 7
name: photo-parent
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: 
  photo: ../../etc/passwd
  mm_per_px: 0.3

strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
