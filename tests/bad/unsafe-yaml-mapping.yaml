# expect: this YAML tag is not allowed: tag:yaml.org,2002:python/object:os.system
# line: 11
name: unsafe-yaml-mapping
title: Bad input case
derivation: a one-crossing loop (bad-input test case)
source: {mm_per_px: 0.3}
strands:
  - id: a
    points: [[100, 300], [300, 100], [350, 200], [300, 300], [100, 100]]
    gauss: "1+ 1-"
fixture: !!python/object:os.system {channel_mm: 7.5}
