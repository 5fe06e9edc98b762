# expect: title: the text holds the control character U+001B
# line: 4
name: control-character-escaped
title: "Bad input \e[31m case"
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
