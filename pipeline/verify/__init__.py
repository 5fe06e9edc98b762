"""The ``verify`` stage (:mod:`pipeline.verify.stage`): the checks of DESIGN §5 on the
bytes as written, one module per group — ``printable``, ``assembled``,
``string_in_place``, ``separation``, the ``spool`` variant's and the ``drive``'s — with
what they share in ``measure``."""
