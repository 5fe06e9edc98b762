"""The ``drive`` stage: tightening hardware (see :mod:`pipeline.drive.stage`)."""
