"""The compiled kernels: every hot loop of usdmorph, in one room.

The loops are C++17 (``src/``, one file per subject: raster, sampling, gutter, pixels, seams,
path, charts, triangles), built into one extension module, ``_native``, when the package is
installed (``setup.py``): nothing is compiled when usdmorph runs. Each Python module here is the
typed face of one subject's loops and nothing else: it passes the arrays a caller prepared, the
tolerances they use and the thread count. Their callers are usdmorph's own faces
(``usdmorph/raster.py``, ``warp/resample.py`` ...), which hold the docstrings with shapes, dtypes
and units, and the checks; the kernels take arrays of the dtypes those faces prepare, write into
preallocated outputs, and refuse (TypeError) an array of another dtype rather than copy it.

The room owns one piece of process state: how many threads its loops use, set per calling
thread for a scope (``threads``) and restored on exit. The loops run with the GIL released, on
that many threads (the calling one among them); a loop launched from Python's main thread stops
within tens of milliseconds of a signal and raises what its handler raised.
``tests/unit/test_architecture.py`` names this room.
"""

from __future__ import annotations

import contextlib
import os
import threading

import numpy as np

try:
    from . import _native
except ImportError as exc:  # pragma: no cover - an install without its build step
    raise ImportError(f"usdmorph's compiled kernels are missing ({exc}); install usdmorph with pip (pip install .), "
                      "which builds them, rather than running it from a source folder that was never built "
                      "(pip install -e . builds them in place)") from None

_local = threading.local()


#: an input as the kernels read it: C-contiguous (itself when it already is; a copy of a strided
#: view otherwise). Outputs are never copied: the kernels refuse one that is not.
_c = np.ascontiguousarray


def thread_count() -> int:
    """The threads the kernels launched from this thread use: the innermost ``threads`` scope's
    count, else the machine's cores."""
    return getattr(_local, "count", 0) or (os.cpu_count() or 1)


@contextlib.contextmanager
def threads(count: int):
    """The kernels launched from this thread use at most ``count`` threads meanwhile (0: as they
    were), then as before."""
    saved = getattr(_local, "count", 0)
    if count:
        _local.count = max(1, int(count))
    try:
        yield
    finally:
        _local.count = saved


__all__ = ["thread_count", "threads", "_native"]
