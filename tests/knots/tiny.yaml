name: tiny
title: Overhand knot, spool plan (test-only)
derivation: |
  The overhand knot of knots/overhand.yaml (Gauss code from the thesis §3: 1+ 2- 3+ 1- 2+ 3-)
  with the spool threading plan instead of printed pieces, so a cold build takes seconds, not
  the pieces' minute of booleans: the knot the cache-rule tests of tests/test_dag.py build.
extends: overhand
fixture: {arrangement: spool}
