"""Stage ``arrangement`` (:mod:`pipeline.arrangement.stage`): the 3D string path and the
pieces of the arrangement fixture (thesis §4.1, §4.2), or the spool's threading plan
(§4.3.1), each part in a module of this folder. Their functions take the block's
dimensions as ``dim`` (a :class:`~pipeline.arrangement.block.Block`) and its plan size as
``X``, ``Y`` (mm, block frame: x along the layout's cut axis, the block's corner at 0).

* :mod:`~pipeline.arrangement.stage` — the stage function and its steps in order;
* :mod:`~pipeline.arrangement.block` — the block's heights, bend radius and slider;
* :mod:`~pipeline.arrangement.exits` — where the channel's ends leave the block;
* :mod:`~pipeline.arrangement.grooves` — the grooves and steep bends in plan;
* :mod:`~pipeline.arrangement.stairs` — the staircase cuts between the halves;
* :mod:`~pipeline.arrangement.solids` — voids, holes, bolts and keys; the pieces;
* :mod:`~pipeline.arrangement.air` — air inlets, inlet fittings and manifold plates;
* :mod:`~pipeline.arrangement.tiles` — tiles with dovetails for a block longer than the bed;
* :mod:`~pipeline.arrangement.parts` — parts in print pose, removal moves and notes;
* :mod:`~pipeline.arrangement.stats` — the channel's length and turns against the test rig;
* :mod:`~pipeline.arrangement.spool` — the spool's threading plan (no fixture printed), with
  the loose curve's crossings, rod passes and cells in :mod:`~pipeline.arrangement.spool_geometry`.
"""
