"""usdmorph: morph one textured UsdGeomMesh into another while painted features stay put.

    import usdmorph
    result = usdmorph.morph("cat.usda", "elephant.usda", "morph/cat_to_elephant.usdc")
    print(result.report["shared_uv"]["quality"]["flipped_triangles"])
"""

__version__ = "0.4.0"

from .errors import ExitCode, UsdMorphError  # noqa: E402


def _register_schema() -> None:
    # USD reads schema plugins once, when its schema registry is first used: register ours on
    # import, so HasAPI("TextureMorphAPI") works in the importing process.
    from .schema import register

    register()


_register_schema()


def morph(*args, **kwargs):
    """See :func:`usdmorph.pipeline.morph`."""
    from .pipeline import morph as _morph  # heavy imports (pxr, OIIO, numba) only when used

    return _morph(*args, **kwargs)


__all__ = ["morph", "UsdMorphError", "ExitCode", "__version__"]
