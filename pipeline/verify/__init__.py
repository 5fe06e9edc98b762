"""The ``verify`` stage: the checks of DESIGN §5 on the bytes as written (see :mod:`pipeline.verify.stage`)."""
