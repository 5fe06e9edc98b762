"""Stage ``layout`` (:mod:`pipeline.layout.stage`): loose and tight rod positions,
tracks, tightening groups, constraints and the arrangement candidates, each in a
module of this folder."""
