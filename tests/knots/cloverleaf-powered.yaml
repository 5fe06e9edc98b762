name: cloverleaf-powered
title: Cloverleaf knot with a powered rod (test-only)
derivation: |
  knots/cloverleaf.yaml with fixture.min_tension_ratio raised from 0.25 to 0.32, so that
  the capstan estimate flags stationary rod 0 (its least contact tension is 0.308 of the end
  tension; the next lowest, moving rod 1, is at 0.339): the knot the powered-rod tests build.
extends: cloverleaf
fixture: {min_tension_ratio: 0.32}
