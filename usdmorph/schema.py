"""Registers usdmorph's codeless schema (schemas/) with USD and applies TextureMorphAPI."""

from __future__ import annotations

import os

from pxr import Plug, Sdf, Usd

API_NAME = "TextureMorphAPI"
_registered = False


def schema_dir() -> str:
    """The folder holding plugInfo.json: the installed ``usdmorph.schemas`` package."""
    from . import schemas  # noqa: F401  (installed as a sub-package, see pyproject.toml)

    return os.path.dirname(os.path.abspath(schemas.__file__))


def register() -> None:
    """Register the plugin once per process, before any stage is opened."""
    global _registered
    if _registered:
        return
    Plug.Registry().RegisterPlugins(schema_dir())
    _registered = True
    if Usd.SchemaRegistry().FindAppliedAPIPrimDefinition(API_NAME) is None:
        raise RuntimeError(f"usdmorph's {API_NAME} schema did not register from {schema_dir()}")


def apply_texture_morph_api(prim: Usd.Prim, values: dict[str, object]) -> None:
    """Apply TextureMorphAPI to ``prim`` and author ``values`` (property name -> value)."""
    register()
    prim.ApplyAPI(API_NAME)
    definition = Usd.SchemaRegistry().FindAppliedAPIPrimDefinition(API_NAME)
    for name, value in values.items():
        prop = definition.GetAttributeDefinition(name)
        if not prop:
            raise KeyError(f"{API_NAME} has no attribute {name}")
        attr = prim.CreateAttribute(name, prop.GetTypeName(), custom=False)
        if prop.GetTypeName() == Sdf.ValueTypeNames.Asset and isinstance(value, str):
            value = Sdf.AssetPath(value)
        attr.Set(value)
