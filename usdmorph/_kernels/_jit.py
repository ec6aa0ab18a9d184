"""How the room's loops are compiled and run (numba): the decorators every kernel module uses,
the kernels' thread count, and loading their machine code from numba's cache ahead of use.

numba's kernel cache goes to a user cache folder ($XDG_CACHE_HOME or ~/.cache, then
/usdmorph/numba; a folder of the temp dir when home is not writable; ``NUMBA_CACHE_DIR`` when
set wins), not beside the code: in site-packages, pip's uninstall leaves those files behind and
they then shadow an editable install. The folder is given to numba's configuration only while
this room's kernels are declared (numba fixes each kernel's cache path then) and numba's own
setting is put back after: the process's environment and numba's configuration stay as found.

Parallel kernels run one at a time in the process (``_launch``): numba's workqueue threading
layer, which numba falls back to where neither OpenMP nor TBB is present, aborts the process
when two threads launch parallel kernels at once. Each kernel already takes every core it is
given, so two morphs in two threads lose nothing by taking turns.
"""

from __future__ import annotations

import contextlib
import functools
import os
import tempfile
import threading

import numba

_launch = threading.RLock()


def _cache_folder() -> str | None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None  # numba read it itself
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    for folder in (os.path.join(base, "usdmorph", "numba"),
                   os.path.join(tempfile.gettempdir(), f"usdmorph-numba-{os.getuid() if hasattr(os, 'getuid') else 0}")):
        try:
            os.makedirs(folder, exist_ok=True)
            return folder
        except OSError:  # no writable home (a locked-down farm node): the temp dir's
            continue
    return None  # numba keeps its own default


_FOLDER = _cache_folder()


@contextlib.contextmanager
def _cache_in_folder():
    """numba's cache folder is ours while a kernel is declared, then numba's own again."""
    if _FOLDER is None:
        yield
        return
    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = _FOLDER
    try:
        yield
    finally:
        numba.config.CACHE_DIR = saved


def kernel(fn):
    """A compiled loop on the calling thread (the GIL released)."""
    with _cache_in_folder():
        return numba.njit(cache=True, nogil=True)(fn)


def inline(fn):
    """A compiled helper inlined into the kernels that call it."""
    with _cache_in_folder():
        return numba.njit(cache=True, nogil=True, inline="always")(fn)


def parallel(fn):
    """A compiled loop over ``numba.prange`` on the room's threads (``threads``), one such
    launch at a time in the process (see the module)."""
    with _cache_in_folder():
        dispatcher = numba.njit(cache=True, nogil=True, parallel=True)(fn)

    @functools.wraps(fn)
    def launch(*args):
        with _launch:
            return dispatcher(*args)

    launch.dispatcher = dispatcher
    _DISPATCHERS.append(dispatcher)
    return launch


_DISPATCHERS: list = []  # the parallel kernels' dispatchers, for ``load_cached``

prange = numba.prange


def thread_count() -> int:
    """The threads the kernels launched from this thread use."""
    return numba.get_num_threads()


@contextlib.contextmanager
def threads(count: int):
    """The kernels launched from this thread use at most ``count`` threads meanwhile (0: as
    they were; numba's setting is per thread), then as before."""
    saved = numba.get_num_threads()
    if count:
        numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(saved)


def load_cached(modules) -> None:
    """The kernels of the room's ``modules`` (names such as "raster") compiled for the
    signatures numba's cache holds (machine code loaded, not compiled), so that their first
    call does not pay for it. Reads numba's cache index, which is not a public interface: any
    surprise leaves the loading to the first call."""
    import importlib

    from numba.core.registry import CPUDispatcher

    for name in modules:
        module = importlib.import_module(f"{__package__}.{name}")
        for value in list(vars(module).values()):
            dispatcher = getattr(value, "dispatcher", value)
            if not isinstance(dispatcher, CPUDispatcher) or dispatcher.py_func.__module__ != module.__name__:
                continue
            cache = getattr(dispatcher, "_cache", None)
            index = getattr(getattr(cache, "_cache_file", None), "_load_index", None)
            if index is None:
                continue
            for key in index():
                dispatcher.compile(key[0])
