"""usdmorph: morph one textured UsdGeomMesh into another while painted features stay put.

    import usdmorph
    result = usdmorph.morph("cat.usda", "elephant.usda", "morph/cat_to_elephant.usdc", uv_blend=0.3)
    print(result.report["shared_uv"]["quality"]["flipped_triangles"])

    options = usdmorph.MorphOptions.from_flat({"frames": "1:24", "texture_size": 2048})
    usdmorph.morph("cat.usda", "elephant.usda", "out.usdc", options)
"""

from ._version import __version__
from .errors import ExitCode, UsdMorphError
from .options import MorphOptions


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
    from .pipeline import morph as _morph  # heavy imports (pxr, OIIO, the kernels) only when used

    return _morph(source, target, output, options, **keywords)


__all__ = ["morph", "MorphOptions", "UsdMorphError", "ExitCode", "__version__"]
