"""Pure geometry helpers (no I/O, no state): polylines, planar arrangements, the taut string."""
