# expect: this YAML tag is not allowed
# expect: fix: remove the tag
# line: 5
name: unsafe-yaml-scalar
title: !!python/name:os.system
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
