name: tiny-thick
title: Overhand knot, spool plan, thicker string (test-only)
derivation: |
  tests/knots/tiny.yaml with a 4 mm string: a second small knot, for builds of several knots.
extends: tiny
material: {string_diameter_mm: 4.0}
