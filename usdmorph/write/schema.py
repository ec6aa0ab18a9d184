"""usdmorph's codeless schema (schemas/): registration with USD, and applying TextureMorphAPI.

USD builds its schema registry once, the first time any stage or schema is used, and ignores
plugins registered after that. ``import usdmorph`` therefore registers the plugin at once;
authoring does not depend on it (the attribute types come from generatedSchema.usda itself),
so a script that opened stages before importing usdmorph still writes the same stage.
Imported before USD itself, ``import usdmorph`` only names the folder in PXR_PLUGINPATH_NAME
(``schema_files.announce``), which USD reads when it starts: the same registration, without
loading USD at import.
"""

from __future__ import annotations

import functools
import os

from pxr import Plug, Sdf, Usd

from .schema_files import schema_dir

API_NAME = "TextureMorphAPI"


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
