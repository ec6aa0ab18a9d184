"""usdmorph: morph one textured UsdGeomMesh into another while painted features stay put.

    import usdmorph
    result = usdmorph.morph("cat.usda", "elephant.usda", "morph/cat_to_elephant.usdc")
    print(result.report["shared_uv"]["rotation_degrees"])
"""

__version__ = "0.1.0"

from .errors import ExitCode, UsdMorphError  # noqa: E402


def morph(*args, **kwargs):
    """See :func:`usdmorph.pipeline.morph`."""
    from .pipeline import morph as _morph  # heavy imports (pxr, OIIO, numba) only when used

    return _morph(*args, **kwargs)


__all__ = ["morph", "UsdMorphError", "ExitCode", "__version__"]
