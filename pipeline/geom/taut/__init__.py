"""The taut string among rod discs (thesis §4.2; Wang 2016 used 8 samples per disc,
this is exact).

* :mod:`~pipeline.geom.taut.path` — the solver: the shortest curve of a homotopy class
  among disjoint discs, its pieces, contacts and homotopy word;
* :mod:`~pipeline.geom.taut.sleeve` — the point-obstacle geodesic (sleeve and funnel);
* :mod:`~pipeline.geom.taut.discs` — the radius continuation from points to discs;
* :mod:`~pipeline.geom.taut.strings` — every strand at once, as the stages call it;
* :mod:`~pipeline.geom.taut.certify` — the cell test on taut strings, robust to passes
  that share a rod.
"""
