# expect: visit 4 of strand 'a' is 2+ in the code
# expect: the drawing passes crossing 1 again here, at (104.7, 169.2) px
# line: 12
name: crossing-order
title: Bad input case
derivation: coarse overhand (trefoil) tracing, 3 right-handed crossings (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[82, 218], [109, 160], [132, 102], [180, 61], [242, 52], [279, 97], [251, 152], [195, 180],
             [132, 181], [74, 156], [41, 103], [72, 54], [134, 59], [184, 97], [210, 154], [234, 213]]
    gauss: "1+ 2- 3+ 2+ 1- 3-"
