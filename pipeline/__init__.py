"""knotfix: design fixtures that tie a given knot with no sensing.

The pipeline follows W. Wang, "Constraint-based robot knot tying" (2016); see
``../shared/DESIGN.md`` for the stages and the properties they guarantee. This
package imports nothing heavy at top level, so that a fully cached build stays fast.
"""

__version__ = "0.1.0"
