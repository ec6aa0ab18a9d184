"""numba's machine code for usdmorph's kernels, loaded from its cache ahead of their first call
(``pipeline._preload`` does it in a thread while the reader child works)."""

from __future__ import annotations


def load_cached_kernels(which=None) -> None:
    """Each of usdmorph's numba kernels compiled for the signatures its cache holds (a cache
    hit: machine code loaded, not compiled), so their first call does not pay for it; only
    those whose "module.name" ``which`` accepts, when given. Uses numba's cache index, which
    is not a public interface: any surprise leaves the loading to the first call."""
    import sys

    from numba.core.registry import CPUDispatcher

    for name, module in list(sys.modules.items()):
        if not name.startswith("usdmorph.") or module is None:
            continue
        for attr, value in list(vars(module).items()):
            if not isinstance(value, CPUDispatcher) or getattr(value, "__module__", "") != name:
                continue
            if which is not None and not which(f"{name}.{attr}"):
                continue
            cache = getattr(value, "_cache", None)
            index = getattr(getattr(cache, "_cache_file", None), "_load_index", None)
            if index is None:
                continue
            for key in index():
                value.compile(key[0])
