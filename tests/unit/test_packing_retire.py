"""xatlas atlases are destroyed late (``uv/packing._retire``): never at once after their
``generate``, where xatlas's scheduler can lose its workers' shutdown wake-up and hang."""

from __future__ import annotations

import numpy as np
import pytest

from usdmorph.uv import packing


def test_an_atlas_outlives_the_packing_that_made_it_and_goes_later(monkeypatch):
    pytest.importorskip("xatlas")
    clock = [100.0]
    monkeypatch.setattr(packing.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(packing, "_retired", [])
    uv = np.array([[0, 0], [1, 0], [0, 1]], dtype=np.float32)
    idx = np.array([[0, 1, 2]], dtype=np.uint32)
    mats = np.zeros((1, 1), dtype=np.uint32)
    packing._run_xatlas(uv, idx, mats, 64.0, 0, 2)
    assert len(packing._retired) == 1  # kept after the call that made it
    clock[0] += 0.01
    packing._run_xatlas(uv, idx, mats, 64.0, 0, 2)
    assert len(packing._retired) == 2  # too young to go
    clock[0] += packing.RETIRE_AFTER_S
    packing._retire()
    assert packing._retired == []  # old enough: destroyed


def test_the_end_of_a_run_releases_every_atlas_it_kept(monkeypatch):
    pytest.importorskip("xatlas")
    monkeypatch.setattr(packing, "_retired", [])
    monkeypatch.setattr(packing, "RETIRE_AFTER_S", 0.05)
    uv = np.array([[0, 0], [1, 0], [0, 1]], dtype=np.float32)
    packing._run_xatlas(uv, np.array([[0, 1, 2]], dtype=np.uint32), np.zeros((1, 1), dtype=np.uint32), 64.0, 0, 2)
    assert packing._retired
    packing.release()
    assert packing._retired == []
