"""usdmorph's codeless schema (schemas/): registration with USD, and applying TextureMorphAPI.

USD builds its schema registry once, the first time any stage or schema is used, and ignores
plugins registered after that. ``import usdmorph`` therefore registers the plugin at once;
authoring does not depend on it (the attribute types come from generatedSchema.usda itself),
so a script that opened stages before importing usdmorph still writes the same stage.
"""

from __future__ import annotations

import functools
import os

from pxr import Plug, Sdf, Usd

API_NAME = "TextureMorphAPI"


def schema_dir() -> str:
    """The folder holding plugInfo.json: the installed ``usdmorph.schemas`` package (see
    pyproject.toml), or the repository's top-level ``schemas/`` when the package is imported
    from a source checkout."""
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # usdmorph/
    for folder in (os.path.join(package, "schemas"), os.path.join(os.path.dirname(package), "schemas")):
        if os.path.isfile(os.path.join(folder, "plugInfo.json")):
            return folder
    import importlib.util

    spec = importlib.util.find_spec("usdmorph.schemas")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("usdmorph's schema files are missing; reinstall usdmorph")
    return list(spec.submodule_search_locations)[0]


@functools.cache
def register() -> bool:
    """Register the plugin once per process. True when USD's schema registry knows the API
    (False when the registry was built before this call; authoring still works)."""
    Plug.Registry().RegisterPlugins(schema_dir())
    return Usd.SchemaRegistry().FindAppliedAPIPrimDefinition(API_NAME) is not None


@functools.cache
def attribute_types() -> dict[str, Sdf.ValueTypeName]:
    """Attribute name -> value type of TextureMorphAPI, read from generatedSchema.usda."""
    layer = Sdf.Layer.OpenAsAnonymous(os.path.join(schema_dir(), "generatedSchema.usda"))
    spec = layer.GetPrimAtPath("/" + API_NAME)
    return {p.name: p.typeName for p in spec.properties}


def apply_texture_morph_api(prim: Usd.Prim, values: dict[str, object]) -> None:
    """Apply TextureMorphAPI to ``prim`` and author ``values`` (property name -> value)."""
    types = attribute_types()
    unknown = sorted(set(values) - set(types))
    if unknown:
        raise KeyError(f"{API_NAME} has no attribute {', '.join(unknown)}")
    prim.AddAppliedSchema(API_NAME)
    for name, value in values.items():
        attr = prim.CreateAttribute(name, types[name], custom=False)
        if types[name] == Sdf.ValueTypeNames.Asset and isinstance(value, str):
            value = Sdf.AssetPath(value)
        elif types[name] == Sdf.ValueTypeNames.AssetArray:
            value = Sdf.AssetPathArray([Sdf.AssetPath(v) for v in value])
        attr.Set(value)
