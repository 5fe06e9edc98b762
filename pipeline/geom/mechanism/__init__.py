"""The tightening mechanisms' motion model (thesis §4.3.2–§4.3.4): what a mechanism is
(sliders on tracks, a crank–slider linkage, a turning cam, a sliding cam plate, tilted
rods) and how it moves, with its synthesis and its kinematic certificate.

The drive stage (:mod:`pipeline.drive.stage`) designs a mechanism and its parts by it;
verify (:mod:`pipeline.verify.drive`) runs the same certificate again on the numbers
written. Pure geometry of points, tracks and angles in mm and degrees: no artifacts,
no solids.

* :mod:`.kinematics`: slider positions against the input angle (crank–slider, cam);
* :mod:`.synthesis`: ``Slider`` and ``Mechanism``, and the linkage and cam searches;
* :mod:`.check`: the kinematic certificate (end error, order, pressure angle,
  clearances between moving and fixed parts) and the ``Stack`` of plate heights;
* :mod:`.slide`, :mod:`.slide_check`: the sliding cam plate's geometry and certificate;
* :mod:`.tilted`: the tilted rods' axes and their certificate (Theorem 2).
"""
