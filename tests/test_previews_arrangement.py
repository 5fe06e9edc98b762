"""Unit tests of pipeline.previews.arrangement helpers (no build)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from pipeline.previews.arrangement import _plan_dimensions


class _Recorder:
    """A stand-in for pipeline.svg.Frame that records the calls made on it."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        return lambda *args, **kwargs: self.calls.append(name)


def test_plan_dimensions_accepts_equal_runs_on_one_layer():
    """A symmetric knot (the Carrick bend) has two runs of the same length on the same layer."""
    run = [[0.0, 0.0], [10.0, 0.0], [20.0, 5.0], [30.0, 5.0]]
    arr = SimpleNamespace(block_mm=(100.0, 80.0, 20.0), channel_mm=7.5, sections=[], rods=[],
                          plan_runs=[(0, "top", run), (1, "top", np.array(run) + 40.0)])
    frame = _Recorder()
    _plan_dimensions(frame, arr, 4.0)
    assert frame.calls  # the block's dimensions and the channel's were drawn
