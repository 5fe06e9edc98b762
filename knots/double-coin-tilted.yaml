name: double-coin-tilted
extends: double-coin
title: Double coin knot (six-piece fixture around tilted rods)
derivation: |
  The double coin knot of double-coin.yaml, built as the thesis built it (§4.2): a six-piece
  arrangement fixture closing around passive tilted rods that tighten the knot as the ends are
  pulled. Until the drive stage lands, the rods are checked as straight rods on the same bases.
fixture:
  arrangement: six-piece
  tightening: tilted
