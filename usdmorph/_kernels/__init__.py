"""The compiled kernels: every hot loop of usdmorph, in one room.

Each module here holds the loops of one subject (``raster``, ``sampling``, ``gutter``,
``pixels``, ``seams``, ``path``, ``charts``, ``triangles``) and nothing else: no checks, no
defaults, no conversions. Their typed Python faces stay where the flow uses them
(``usdmorph/raster.py``, ``warp/resample.py`` ...), with the docstrings that give shapes, dtypes
and units, and are the only callers. The kernels take contiguous arrays of the dtypes their face
prepares and write into preallocated outputs where they can.

The room owns its process state: how many threads its loops use (``threads``, scoped, restored
on exit) and, while numba compiles them, where its cache lives (``_jit``), without writing the
environment. ``tests/unit/test_architecture.py`` names this room as the only importer of numba.
"""

from __future__ import annotations

from ._jit import load_cached, thread_count, threads

__all__ = ["load_cached", "thread_count", "threads"]
