"""usdmorph: morph one textured UsdGeomMesh into another while painted features stay put.

    import usdmorph
    result = usdmorph.morph("cat.usda", "elephant.usda", "morph/cat_to_elephant.usdc", uv_blend=0.3)
    print(result.report["shared_uv"]["quality"]["flipped_triangles"])

    options = usdmorph.MorphOptions.from_flat({"frames": "1:24", "texture_size": 2048})
    usdmorph.morph("cat.usda", "elephant.usda", "out.usdc", options)
"""

import os as _os


def _numba_cache_dir() -> None:
    """Keep numba's compiled-kernel cache out of the installed package: beside the code it
    lands in site-packages/usdmorph/*/__pycache__, which pip's uninstall leaves behind and which
    then shadows an editable install of the same package. A user cache folder instead
    ($XDG_CACHE_HOME or ~/.cache, /usdmorph/numba); NUMBA_CACHE_DIR, when set, wins. Set before
    numba is first imported, which reads it once."""
    if _os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    folder = _os.path.join(base, "usdmorph", "numba")
    try:
        _os.makedirs(folder, exist_ok=True)
    except OSError:  # no writable home (a locked-down farm node): a folder of the temp dir
        import tempfile

        folder = _os.path.join(tempfile.gettempdir(), f"usdmorph-numba-{_os.getuid() if hasattr(_os, 'getuid') else 0}")
        try:
            _os.makedirs(folder, exist_ok=True)
        except OSError:
            return  # numba keeps its own default
    _os.environ["NUMBA_CACHE_DIR"] = folder


_numba_cache_dir()

from ._version import __version__  # noqa: E402 - after the cache folder is chosen
from .errors import ExitCode, UsdMorphError  # noqa: E402
from .options import MorphOptions  # noqa: E402


def _register_schema() -> None:
    # USD reads schema plugins once, when its schema registry is first used: register ours on
    # import, so HasAPI("TextureMorphAPI") works in the importing process. Before USD is loaded
    # that is one environment variable (USD then registers it as it starts); after, USD's call.
    from .write.schema_files import announce

    if not announce():
        from .write.schema import register

        register()


_register_schema()


def morph(source: str, target: str, output: str, options: MorphOptions | None = None, **keywords):
    """See :func:`usdmorph.pipeline.morph`."""
    from .pipeline import morph as _morph  # heavy imports (pxr, OIIO, numba) only when used

    return _morph(source, target, output, options, **keywords)


__all__ = ["morph", "MorphOptions", "UsdMorphError", "ExitCode", "__version__"]
