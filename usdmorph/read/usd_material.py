"""pxr boundary in: the bound material's surface (UsdPreviewSurface, or MaterialX's
ND_UsdPreviewSurface / ND_standard_surface / ND_open_pbr_surface), its colour texture and
its other inputs, each as a ``model.TextureRef`` or a constant.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
from pxr import Ar, Sdf, Usd, UsdGeom, UsdShade

from .. import texcoord
from ..errors import InputError, InputNotFoundError, quote_path
from ..model import SURFACE_INPUTS, MaterialInput, TextureRef

_WRAPS = {"repeat": "repeat", "clamp": "clamp", "mirror": "mirror", "black": "black", "useMetadata": "repeat"}


def _asset(attr: Usd.Attribute) -> tuple[str, str]:
    """(authored, resolved) for an asset attribute, resolving relative to its authoring layer."""
    value = attr.Get()
    if value is None:
        return "", ""
    authored = value.path
    resolved = value.resolvedPath
    if not resolved and authored:
        stack = attr.GetPropertyStack(Usd.TimeCode.Default())
        layer = stack[0].layer if stack else None
        if layer is not None and not layer.anonymous:
            resolved = Sdf.ComputeAssetPathRelativeToLayer(layer, authored)
    return authored, resolved


def _extract_packaged(resolved: str, scratch: str, origin: str, flag: str) -> str:
    """Copy a texture inside a package (``scene.usdz[tex.png]``) to ``scratch``, so the image
    reader gets a plain file."""
    asset = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(resolved))
    if asset is None:
        raise InputNotFoundError(f"texture {quote_path(resolved)} of {origin} cannot be read from its package; fix the package or pass {flag} FILE.")
    inner = Ar.SplitPackageRelativePathInner(resolved)[1]
    folder = os.path.join(scratch, str(len(os.listdir(scratch))))
    os.makedirs(folder)
    path = os.path.join(folder, os.path.basename(inner))
    with open(path, "wb") as f:
        f.write(bytes(asset.GetBuffer()))
    return path


#: MaterialX image nodes read like a UsdUVTexture: id -> the output they stand for
_MTLX_IMAGES = {"ND_image_color3": "rgb", "ND_image_color4": "rgb", "ND_image_vector3": "rgb", "ND_image_float": "r"}


_MTLX_WRAPS = {"periodic": "repeat", "clamp": "clamp", "mirror": "mirror", "constant": "black"}


_TEXTURE_IDS = ("UsdUVTexture", *_MTLX_IMAGES)


#: what the MaterialX physically based surfaces call UsdPreviewSurface's inputs: preview name ->
#: (their input, the weight input it is multiplied by or "", that weight's default, their own
#: default where it differs from UsdPreviewSurface's, else None). An input whose weight is 0 is
#: not read. ``base_color`` stands for diffuseColor.
SURFACE_NAMES = {
    "ND_standard_surface_surfaceshader": {
        "diffuseColor": ("base_color", "base", 0.8, None),
        "roughness": ("specular_roughness", "", 1.0, 0.2),
        "metallic": ("metalness", "", 1.0, None),
        "emissiveColor": ("emission_color", "emission", 0.0, None),
        "clearcoat": ("coat", "", 1.0, None),
        "clearcoatRoughness": ("coat_roughness", "", 1.0, 0.1),
        "ior": ("specular_IOR", "", 1.0, None),
        "normal": ("normal", "", 1.0, None),
    },
    "ND_open_pbr_surface_surfaceshader": {
        "diffuseColor": ("base_color", "base_weight", 1.0, None),
        "roughness": ("specular_roughness", "", 1.0, 0.3),
        "metallic": ("base_metalness", "", 1.0, None),
        "clearcoat": ("coat_weight", "", 1.0, None),
        "clearcoatRoughness": ("coat_roughness", "", 1.0, 0.0),
        "ior": ("specular_ior", "", 1.0, None),
        "opacity": ("geometry_opacity", "", 1.0, None),
        "normal": ("geometry_normal", "", 1.0, None),
    },
}


_NORMAL_MAPS = ("ND_normalmap", "ND_normalmap_float", "ND_normalmap_vector2")


@dataclasses.dataclass(frozen=True)
class Surface:
    """The surface shader a material's inputs are read from, and what it calls them."""

    shader: UsdShade.Shader
    names: dict  # preview name -> SURFACE_NAMES's row; {} for UsdPreviewSurface's own names

    def GetPath(self):
        return self.shader.GetPath()

    def input(self, name: str):
        """The shader's input standing for UsdPreviewSurface's ``name`` (None if it has none)."""
        if not self.names:
            return self.shader.GetInput(name)
        return self.shader.GetInput(self.names[name][0]) if name in self.names else None

    def through_normal_map(self) -> bool:
        """The normal comes through a MaterialX ND_normalmap node (which decodes [0, 1] itself)."""
        inp = self.input("normal")
        sources = inp.GetConnectedSources()[0] if inp else []
        return bool(sources) and UsdShade.Shader(sources[0].source.GetPrim()).GetIdAttr().Get() in _NORMAL_MAPS

    def own_name(self, name: str) -> str:
        return self.names[name][0] if self.names else name

    def weight(self, name: str, where: str) -> float:
        """The constant weight the input is multiplied by (1 when it has none)."""
        if not self.names or not self.names.get(name, ("", ""))[1]:
            return 1.0
        _own, weight, default, _own_default = self.names[name]
        inp = self.shader.GetInput(weight)
        if inp and inp.GetConnectedSources()[0]:
            raise InputError(f"<{self.shader.GetPath()}.inputs:{weight}> of mesh {where} is textured; usdmorph reads "
                             f"it only as a constant: bake it into {self.names[name][0]}.")
        value = inp.Get() if inp else None
        return float(default if value is None else value)


def _surface_of(prim: Usd.Prim, where: str, flag: str) -> Surface:
    """The bound material's UsdPreviewSurface (its universal outputs:surface), else its MaterialX
    outputs:mtlx:surface: ND_UsdPreviewSurface_surfaceshader, whose inputs have the same names,
    or ND_standard_surface / ND_open_pbr_surface, read through ``SURFACE_NAMES``."""
    material, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
    if not material:
        raise InputError(f"mesh {where} has no bound material to take a texture from; pass {flag} FILE.")
    surface = material.ComputeSurfaceSource()[0]
    if surface and surface.GetIdAttr().Get() == "UsdPreviewSurface":
        return Surface(surface, {})
    mtlx = material.ComputeSurfaceSource("mtlx")[0]
    kind = mtlx.GetIdAttr().Get() if mtlx else None
    if kind == "ND_UsdPreviewSurface_surfaceshader":
        return Surface(mtlx, {})
    if kind in SURFACE_NAMES:
        return Surface(mtlx, SURFACE_NAMES[kind])
    raise InputError(
        f"material <{material.GetPath()}> of mesh {where} has no UsdPreviewSurface on outputs:surface and no "
        f"ND_UsdPreviewSurface_surfaceshader, ND_standard_surface or ND_open_pbr_surface on outputs:mtlx:surface; "
        f"pass {flag} FILE."
    )


def _uv_texture(surface: Surface, name: str, where: str = ""):
    """(UsdUVTexture shader, output name) feeding ``inputs:name``, or (None, "") when it is not
    connected, or (the other shader, "") when something else feeds it. A MaterialX normal map
    node (ND_normalmap, tangent space) is looked through to the image feeding it."""
    inp = surface.input(name)
    sources = inp.GetConnectedSources()[0] if inp else []
    if not sources:
        return None, ""
    shader = UsdShade.Shader(sources[0].source.GetPrim())
    kind = shader.GetIdAttr().Get() if shader else None
    if name == "normal" and kind in _NORMAL_MAPS:
        space = shader.GetInput("space").Get() if shader.GetInput("space") else None
        scale = shader.GetInput("scale").Get() if shader.GetInput("scale") else None
        if space not in (None, "tangent") or scale not in (None, 1.0) or (scale is not None and not np.isscalar(scale)):
            raise InputError(f"<{shader.GetPath()}> feeding the normal of mesh {where} is not a plain tangent-space "
                             "normal map (space or scale authored); bake it into the normal map's image.")
        sources = shader.GetInput("in").GetConnectedSources()[0] if shader.GetInput("in") else []
        if not sources:
            return None, ""
        shader = UsdShade.Shader(sources[0].source.GetPrim())
        kind = shader.GetIdAttr().Get() if shader else None
    if kind in _MTLX_IMAGES:  # a MaterialX image's one output stands for rgb or r
        return shader, _MTLX_IMAGES[kind]
    return shader, str(sources[0].sourceName)


def _texture_ref(tex: UsdShade.Shader, where: str, flag: str, scratch: str | None) -> TextureRef:
    """The file, wrap modes and colour space of a UsdUVTexture."""
    file_input = tex.GetInput("file")
    origin = f"<{tex.GetPath()}.inputs:file>"
    fix = f" or pass {flag} FILE" if flag else ""
    if not file_input:
        raise InputError(f"{origin} of mesh {where} is not authored; author it{fix}.")
    authored, resolved = _asset(file_input.GetAttr())
    identifier = resolved
    tiles: tuple[tuple[int, str], ...] = ()
    if UsdShade.UdimUtils.IsUdimIdentifier(authored):
        resolved, tiles = _udim_tiles(file_input.GetAttr(), authored, origin, where)
        identifier = resolved
    elif resolved and scratch and Ar.IsPackageRelativePath(resolved):
        resolved = _extract_packaged(resolved, scratch, origin, flag)
    if not tiles and (not resolved or not os.path.isfile(resolved)):
        shown = f" (resolved to {quote_path(resolved)})" if resolved else ""
        raise InputNotFoundError(f"texture @{authored}@ of {origin} (mesh {where}){shown} does not exist; "
                                 f"fix the asset path{fix}.")

    def _get(name: str, default: str) -> str:
        inp = tex.GetInput(name)
        value = inp.Get() if inp else None
        return str(value) if value else default

    wrap = (_WRAPS.get(_get("wrapS", "useMetadata"), "repeat"), _WRAPS.get(_get("wrapT", "useMetadata"), "repeat"))
    color_space = _get("sourceColorSpace", "auto")
    if tex.GetIdAttr().Get() in _MTLX_IMAGES:  # MaterialX: address modes, and colorSpace metadata on the file
        wrap = (_MTLX_WRAPS.get(_get("uaddressmode", "periodic"), "repeat"),
                _MTLX_WRAPS.get(_get("vaddressmode", "periodic"), "repeat"))
        declared = (file_input.GetAttr().GetColorSpace() or "").lower()
        color_space = "sRGB" if "srgb" in declared else "raw"  # no colorspace: MaterialX transforms nothing
    if tiles:  # the tiles lie side by side: a lookup must not wrap into another tile
        wrap = ("clamp", "clamp")
    return TextureRef(resolved=resolved, authored=authored, origin=origin, wrap=wrap,
                      color_space=color_space, identifier=identifier, udim_tiles=tiles,
                      fallback=_vec4(tex, "fallback", 0.0)[:3] + (_vec4(tex, "fallback", 1.0)[3],),
                      transform=st_transform(tex))


def _value(shader: UsdShade.Shader, name: str, default):
    inp = shader.GetInput(name)
    value = inp.Get() if inp else None
    if value is None:
        return default
    return tuple(float(v) for v in value) if hasattr(value, "__len__") else float(value)


#: transforms of st followed at most, one after another
_TRANSFORM_CHAIN = 8


def st_transform(tex: UsdShade.Shader) -> tuple:
    """The map from the mesh's UVs to the st ``tex`` is looked up at (``texcoord.py``): every
    UsdTransform2d or MaterialX place2d between its ``st`` / ``texcoord`` input and the primvar
    reader, composed; () when there is none."""
    out: tuple = ()
    inp = tex.GetInput("st") or tex.GetInput("texcoord")
    for _ in range(_TRANSFORM_CHAIN):
        sources = inp.GetConnectedSources()[0] if inp else []
        if not sources:
            break
        node = UsdShade.Shader(sources[0].source.GetPrim())
        kind = node.GetIdAttr().Get() if node else None
        if kind == "UsdTransform2d":
            step = texcoord.transform2d(_value(node, "scale", (1.0, 1.0)), _value(node, "rotation", 0.0),
                                        _value(node, "translation", (0.0, 0.0)))
            inp = node.GetInput("in")
        elif kind == "ND_place2d_vector2":
            step = texcoord.place2d(_value(node, "pivot", (0.0, 0.0)), _value(node, "scale", (1.0, 1.0)),
                                    _value(node, "rotate", 0.0), _value(node, "offset", (0.0, 0.0)),
                                    int(_value(node, "operationorder", 0.0)))
            inp = node.GetInput("texcoord")
        else:
            break
        out = texcoord.compose(out, step)
    return out


def _udim_tiles(attr: Usd.Attribute, authored: str, origin: str, where: str) -> tuple[str, tuple[tuple[int, str], ...]]:
    """The resolved ``<UDIM>`` path and its tiles 1001-1100 that exist, found with USD's own UDIM
    helpers."""
    stack = attr.GetPropertyStack(Usd.TimeCode.Default())
    layer = stack[0].layer if stack else None
    if layer is None or layer.anonymous:
        raise InputError(f"{origin} of mesh {where} holds a <UDIM> path in an unsaved layer; save the layer first.")
    template = UsdShade.UdimUtils.ResolveUdimPath(authored, layer)
    found = UsdShade.UdimUtils.ResolveUdimTilePaths(template, layer) if template else []
    tiles = sorted((int(tile), path) for path, tile in found if str(tile).isdigit() and 1001 <= int(tile) <= 1100)
    if not tiles:
        raise InputNotFoundError(f"texture @{authored}@ of {origin} (mesh {where}) does not exist: none of its UDIM "
                                 "tiles 1001-1100 is there; fix the asset path or render the tiles.")
    return template, tuple(tiles)


#: the shaders that read a UV set (UsdPreviewSurface's reader, MaterialX's geompropvalue and texcoord)
_UV_READERS = ("UsdPrimvarReader_float2", "ND_geompropvalue_vector2", "ND_texcoord_vector2")


def texture_uv_set(prim: Usd.Prim) -> str | None:
    """The UV set the colour texture of the material bound to ``prim`` reads: the primvar its
    ``st`` (MaterialX: ``texcoord``) input's reader names (``varname``, ``geomprop``); None when
    the material does not say (no material, no texture, an unconnected or unnamed reader).
    A mesh with no material of its own answers with its first ``materialBind`` GeomSubset's."""
    if prim.IsA(UsdGeom.Mesh) and not UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]:
        for subset in UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets():
            named = texture_uv_set(subset.GetPrim())
            if named:
                return named
    try:
        surface = _surface_of(prim, "", "")
        tex, _output = _uv_texture(surface, "diffuseColor")
    except InputError:
        return None
    if not tex:
        return None
    for name in ("st", "texcoord"):
        inp = tex.GetInput(name)
        sources = inp.GetConnectedSources()[0] if inp else []
        if not sources:
            continue
        reader = UsdShade.Shader(sources[0].source.GetPrim())
        if not reader or reader.GetIdAttr().Get() not in _UV_READERS:
            return None
        named = reader.GetInput("varname") or reader.GetInput("geomprop")
        value = named.Get() if named else None
        return str(value) if value else None
    return None


#: the shaders that read a primvar as a colour (UsdPreviewSurface's reader, MaterialX's geompropvalue)
_PRIMVAR_READERS = ("UsdPrimvarReader_float3", "ND_geompropvalue_color3", "ND_geompropvalue_vector3")

#: UsdPreviewSurface's diffuseColor when none is authored, and MaterialX surfaces' base_color
_DIFFUSE_DEFAULT = (0.18, 0.18, 0.18)
_MTLX_BASE_DEFAULT = (0.8, 0.8, 0.8)


def find_texture(prim: Usd.Prim, where: str, role: str, scratch: str | None = None, bake=None,
                 binding: Usd.Prim | None = None) -> TextureRef:
    """The colour texture of the material bound to ``prim``: UsdPreviewSurface
    ``inputs:diffuseColor`` <- UsdUVTexture ``inputs:file``. A colour no texture holds is baked
    into one (``read/image_bake``) when ``bake`` = (corner st (c, 2), face counts, time code)
    and ``scratch`` are given: a constant (authored, else the shader's default) or a primvar
    read by a ``UsdPrimvarReader_float3`` (``displayColor``), of any interpolation.
    ``binding``: the prim whose bound material is read (a GeomSubset of the mesh), else ``prim``."""
    flag = f"--{role}-texture"
    document = mtlx_binding(binding or prim)
    if document is not None:  # bound into a MaterialX document USD could not compose
        return _document_colour(document, where, role, scratch)
    surface = _surface_of(binding or prim, where, flag)
    colour = surface.own_name("diffuseColor")
    tex, _output = _uv_texture(surface, "diffuseColor", where)
    kind = tex.GetIdAttr().Get() if tex else None
    if (tex is None or kind in _PRIMVAR_READERS) and bake is not None and scratch:
        return _baked_colour(prim, surface, tex, where, role, scratch, bake)
    if tex is None:
        raise InputError(f"<{surface.GetPath()}.inputs:{colour}> of mesh {where} is not textured; pass {flag} FILE.")
    if not tex or kind not in _TEXTURE_IDS:
        raise InputError(f"<{surface.GetPath()}.inputs:{colour}> of mesh {where} is not fed by a UsdUVTexture, "
                         f"a MaterialX image, a constant or a primvar reader; pass {flag} FILE.")
    ref = _texture_ref(tex, where, flag, scratch)
    # the material's opacity comes from this texture's alpha: the morph's opacity will too
    opacity_tex, output = _uv_texture(surface, "opacity", where)
    from_alpha = opacity_tex is not None and opacity_tex.GetPrim() == tex.GetPrim() and output == "a"
    return dataclasses.replace(ref, opacity_from_alpha=from_alpha, weight=surface.weight("diffuseColor", where),
                               scale=_vec4(tex, "scale", 1.0), bias=_vec4(tex, "bias", 0.0))


def mtlx_binding(prim: Usd.Prim) -> tuple[str, str] | None:
    """(document, material name) when ``prim`` has no bound material because its binding points
    into a MaterialX document referenced into USD (``references = @look.mtlx@</MaterialX/Materials>``,
    which usd-core cannot compose): the document's path and the material's name under the
    referencing prim. None otherwise."""
    if UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]:
        return None
    rel = UsdShade.MaterialBindingAPI(prim).GetDirectBindingRel()
    targets = rel.GetTargets() if rel else []
    if not targets:
        return None
    target, stage = targets[0], prim.GetStage()
    for ancestor in target.GetAncestorsRange():
        holder = stage.GetPrimAtPath(ancestor)
        if not holder or ancestor == target:
            continue
        for spec in holder.GetPrimStack():
            refs = spec.referenceList
            for ref in (*refs.explicitItems, *refs.prependedItems, *refs.appendedItems, *refs.addedItems):
                if ref.assetPath.lower().endswith(".mtlx"):
                    name = target.MakeRelativePath(ancestor).pathString.split("/")[0]
                    return spec.layer.ComputeAbsolutePath(ref.assetPath), name
    return None


def _document_colour(document: tuple[str, str], where: str, role: str, scratch: str | None) -> TextureRef:
    """The colour texture (or the baked constant) of the MaterialX document's material."""
    from .mtlx_document import material_colour

    path, name = document
    if not os.path.isfile(path):
        raise InputNotFoundError(f"MaterialX document {quote_path(path)} (bound to mesh {where}) does not exist; "
                                 f"fix the reference or pass --{role}-texture FILE.")
    colour = material_colour(path, name, where)
    if colour.file:
        if not os.path.isfile(colour.file):
            raise InputNotFoundError(f"texture {quote_path(colour.file)} (from {colour.origin}) does not exist; fix the "
                                     f"document's file or fileprefix, or pass --{role}-texture FILE.")
        return TextureRef(resolved=colour.file, authored=colour.file, origin=colour.origin, color_space=colour.colorspace,
                          weight=colour.weight, transform=colour.transform)
    if not scratch:
        raise InputError(f"{colour.origin} is a constant colour and there is no scratch folder to bake it in; "
                         f"pass --{role}-texture FILE.")
    from .image_bake import bake_constant

    baked = bake_constant(colour.value, os.path.join(scratch, f"baked-{role}"), "document.exr")
    return TextureRef(resolved=baked, authored="", origin=f"{colour.origin} (constant, baked)", color_space="raw",
                      identifier=path, weight=colour.weight)


def _document_inputs(document: tuple[str, str], where: str) -> tuple[MaterialInput, ...]:
    """The other surface inputs of a MaterialX document's material (``mtlx_document.material_inputs``)."""
    from .mtlx_document import material_inputs

    path, name = document
    if not os.path.isfile(path):
        return ()
    types = {n: mx_type for n, (_kind, mx_type, _default) in SURFACE_INPUTS.items()}
    out = []
    for got in material_inputs(path, name, where, SURFACE_NAMES, types):
        if got.file:
            ref = TextureRef(resolved=got.file, authored=got.file, origin=f"{quote_path(path)} material {name!r}",
                             color_space=got.colorspace, transform=got.transform)
            out.append(MaterialInput(name=got.name, texture=ref, output=got.output, scale=got.scale, bias=got.bias))
        else:
            out.append(MaterialInput(name=got.name, value=got.value))
    return tuple(out)


def _baked_colour(prim: Usd.Prim, surface: Surface, reader, where: str, role: str, scratch: str, bake) -> TextureRef:
    """The TextureRef of the colour baked into ``scratch``: ``reader`` None for the input's
    constant, else the primvar reader's primvar over the mesh's UV map."""
    from .image_bake import bake_constant, bake_corners

    corner_st, face_counts, time = bake
    name = surface.own_name("diffuseColor")
    origin = f"<{surface.GetPath()}.inputs:{name}>"
    folder = os.path.join(scratch, f"baked-{role}")
    layer = prim.GetStage().GetRootLayer().realPath
    if reader is None:
        inp = surface.input("diffuseColor")
        value = inp.Get() if inp is not None and inp.GetAttr().HasAuthoredValue() else None
        if value is None:  # the shader's own default: standard_surface's and open_pbr's base_color is 0.8
            value = _MTLX_BASE_DEFAULT if surface.names else _DIFFUSE_DEFAULT
        rgb = tuple(float(v) for v in value)[:3]
        path = bake_constant(rgb, folder, "constant.exr")
        return TextureRef(resolved=path, authored="", origin=f"{origin} (constant {rgb[0]:g}, {rgb[1]:g}, {rgb[2]:g}, baked)",
                          color_space="raw", identifier=layer, weight=surface.weight("diffuseColor", where))
    varname = reader.GetInput("varname") or reader.GetInput("geomprop")
    primvar_name = str(varname.Get()) if varname and varname.Get() else ""
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(primvar_name) if primvar_name else None
    if not pv or not pv.HasValue():
        fallback = reader.GetInput("fallback") or reader.GetInput("default")
        value = fallback.Get() if fallback else None
        rgb = tuple(float(v) for v in (value if value is not None else (0.0, 0.0, 0.0)))[:3]
        path = bake_constant(rgb, folder, "fallback.exr")
        return TextureRef(resolved=path, authored="", origin=f"<{reader.GetPath()}> (primvar {primvar_name!r} absent: "
                          "its fallback, baked)", color_space="raw", identifier=layer,
                          weight=surface.weight("diffuseColor", where))
    values = np.asarray(pv.ComputeFlattened(time), dtype=np.float64).reshape(-1, 3)
    interp = str(pv.GetInterpolation())
    counts = np.asarray(face_counts, dtype=np.int64)
    corners = int(counts.sum())
    indices = np.asarray(UsdGeom.Mesh(prim).GetFaceVertexIndicesAttr().Get(time), dtype=np.int64)
    expected = {"constant": 1, "uniform": len(counts), "vertex": int(indices.max(initial=-1)) + 1, "varying": int(indices.max(initial=-1)) + 1,
                "faceVarying": corners}.get(interp)
    if expected is None or len(values) < expected:
        raise InputError(f"primvars:{primvar_name} of mesh {where} ({interp}) has {len(values)} values, too few for its "
                         f"interpolation; fix the primvar or pass --{role}-texture FILE.")
    if interp == "constant":
        rgb = tuple(float(v) for v in values[0])
        path = bake_constant(rgb, folder, f"{primvar_name}.exr")
    else:
        if interp == "uniform":
            per_corner = np.repeat(values[: len(counts)], counts, axis=0)
        elif interp in ("vertex", "varying"):
            per_corner = values[indices]
        else:
            per_corner = values[:corners]
        path = bake_corners(corner_st, per_corner, counts, folder, f"{primvar_name}.exr")
    return TextureRef(resolved=path, authored="", origin=f"<{reader.GetPath()}> (primvars:{primvar_name}, {interp}, baked)",
                      color_space="raw", identifier=layer, weight=surface.weight("diffuseColor", where))


def _vec4(tex: UsdShade.Shader, name: str, default: float) -> tuple[float, float, float, float]:
    inp = tex.GetInput(name)
    value = inp.Get() if inp else None
    if value is None:
        return (default,) * 4
    out = tuple(float(v) for v in value)
    return (out + (default,) * 4)[:4] if len(out) < 4 else out[:4]


def read_material_inputs(prim: Usd.Prim, where: str, role: str, scratch: str | None = None,
                         notes: list[str] | None = None, binding: Usd.Prim | None = None) -> tuple[MaterialInput, ...]:
    """The bound UsdPreviewSurface's other inputs (``model.SURFACE_INPUTS``) that are authored:
    textured (UsdUVTexture: file, output, scale, bias, wrap) or constant. An opacity taken from
    the diffuse texture's alpha travels with that texture instead. ``binding``: the prim whose
    bound material is read (a GeomSubset of the mesh), else ``prim``."""
    flag = f"--{role}-texture"
    document = mtlx_binding(binding or prim)
    if document is not None:
        return _document_inputs(document, where)
    try:
        surface = _surface_of(binding or prim, where, flag)
    except InputError:
        return ()
    diffuse_tex, _ = _uv_texture(surface, "diffuseColor", where)
    out = []
    if surface.names and notes is not None:
        _note_unread(surface, where, notes)
    for name, (_kind, mx_type, _default) in SURFACE_INPUTS.items():
        inp = surface.input(name)
        own_default = surface.names[name][3] if name in surface.names else None
        if not inp or not (inp.GetConnectedSources()[0] or inp.GetAttr().HasAuthoredValue()):
            if own_default is not None:  # the surface's own default, where UsdPreviewSurface's differs
                out.append(MaterialInput(name=name, value=float(own_default)))
            continue
        weight = surface.weight(name, where)
        if weight == 0.0:  # standard_surface's emission is off unless its weight is set
            continue
        tex, output = _uv_texture(surface, name, where)
        if tex is not None:
            if not tex or tex.GetIdAttr().Get() not in _TEXTURE_IDS:
                raise InputError(f"<{surface.GetPath()}.inputs:{surface.own_name(name)}> of mesh {where} is fed by "
                                 f"{tex.GetIdAttr().Get() if tex else 'nothing valid'}, not a UsdUVTexture or MaterialX image; "
                                 "bake it to a texture first.")
            if name == "opacity" and diffuse_tex is not None and tex.GetPrim() == diffuse_tex.GetPrim():
                continue  # the colour texture's alpha
            if output not in ("rgb", "r", "g", "b", "a"):
                raise InputError(f"<{surface.GetPath()}.inputs:{surface.own_name(name)}> of mesh {where} reads output {output!r} of "
                                 f"<{tex.GetPath()}>; usdmorph reads rgb, r, g, b or a.")
            if (mx_type == "float") != (output != "rgb"):
                raise InputError(f"<{surface.GetPath()}.inputs:{surface.own_name(name)}> of mesh {where} reads output {output!r}, "
                                 f"which does not fit its type; connect {'r, g, b or a' if mx_type == 'float' else 'rgb'}.")
            scale, bias = _vec4(tex, "scale", 1.0), _vec4(tex, "bias", 0.0)
            if name == "normal" and surface.through_normal_map():  # ND_normalmap: n = 2 x - 1
                scale, bias = (2.0, 2.0, 2.0, 1.0), (-1.0, -1.0, -1.0, 0.0)
            if weight != 1.0:  # (x * scale + bias) * weight
                scale = tuple(v * weight for v in scale[:3]) + scale[3:]
                bias = tuple(v * weight for v in bias[:3]) + bias[3:]
            out.append(MaterialInput(name=name, texture=_texture_ref(tex, where, "", scratch), output=output,
                                     scale=scale, bias=bias))
        elif inp.GetAttr().HasAuthoredValue():
            value = inp.Get()
            if mx_type == "float":
                value = float(value if np.isscalar(value) else value[0]) * weight
            else:
                value = tuple(float(v) * weight for v in value)
            out.append(MaterialInput(name=name, value=value))
    return tuple(out)


def _note_unread(surface: Surface, where: str, notes: list[str]) -> None:
    """Note the inputs of a standard_surface / open_pbr_surface that the morph's
    UsdPreviewSurface has no place for (sheen, subsurface, transmission, ...)."""
    known = {row[0] for row in surface.names.values()} | {row[1] for row in surface.names.values() if row[1]}
    unread = sorted(i.GetBaseName() for i in surface.shader.GetInputs()
                    if i.GetBaseName() not in known and (i.GetConnectedSources()[0] or i.GetAttr().HasAuthoredValue()))
    if unread:
        notes.append(f"<{surface.GetPath()}> of mesh {where}: {', '.join(unread)} have no UsdPreviewSurface "
                     "counterpart and are not carried into the morph")

