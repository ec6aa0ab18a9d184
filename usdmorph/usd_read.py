"""pxr boundary in: open a layer, pick the mesh, read it into numpy (model.MeshData).

Every pxr warning or invalid object becomes a ``UsdMorphError`` here; nothing past this module
sees a pxr type.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
from pxr import Ar, Sdf, Tf, Usd, UsdGeom, UsdShade, UsdUtils

from .errors import InputError, InputNotFoundError, UsageError, exception_text, library_text, quote_path, safe_text
from .magic import mismatch
from .mesh import check_mesh, check_same_topology
from .model import SURFACE_INPUTS, MaterialInput, MeshData, TextureRef, UVSet

USD_EXTENSIONS = (".usda", ".usdc", ".usd", ".usdz")
_WRAPS = {"repeat": "repeat", "clamp": "clamp", "mirror": "mirror", "black": "black", "useMetadata": "repeat"}


def open_stage(path: str, role: str, notes: list[str] | None = None) -> Usd.Stage:
    """Open ``path`` read-only with every layer detached from its file (faults.md R2).

    USD's warnings while opening are collected into ``notes`` instead of printed (R8)."""
    if not os.path.exists(path):
        raise InputNotFoundError(f"{role} layer {quote_path(path)} does not exist; check the path or the mount.")
    if not os.path.isfile(path):
        raise InputNotFoundError(f"{role} layer {quote_path(path)} is not a file; pass a .usda, .usdc, .usd or .usdz layer.")
    if not os.access(path, os.R_OK):
        raise InputNotFoundError(f"{role} layer {quote_path(path)} cannot be read (permission denied); fix its permissions.")
    if os.path.splitext(path)[1].lower() not in USD_EXTENSIONS:
        raise InputError(f"{role} layer {quote_path(path)} is not a USD layer; pass a .usda, .usdc, .usd or .usdz file.")
    if os.path.getsize(path) == 0:
        raise InputError(f"{role} layer {quote_path(path)} is empty (0 bytes); the copy is incomplete or the export failed.")
    Sdf.Layer.SetDetachedLayerRules(Sdf.Layer.DetachedLayerRules().IncludeAll())
    delegate = UsdUtils.CoalescingDiagnosticDelegate()
    try:
        stage = Usd.Stage.Open(os.path.abspath(path), Usd.Stage.LoadAll)
    except Tf.ErrorException as exc:
        text = exception_text(exc)
        hint = " The file looks truncated (an incomplete copy?)." if "truncated" in text else ""
        raise InputError(f"{role} layer {quote_path(path)} cannot be opened{_sniff(path)}: {text}.{hint} Re-export it.") from None
    finally:
        for d in delegate.TakeUncoalescedDiagnostics():
            try:
                text = library_text(d.commentary)
            except Exception:  # noqa: BLE001 - faults.md D3: the text itself may not decode
                text = "(a warning whose text does not decode)"
            if notes is not None:
                notes.append(f"{role} layer {safe_text(path)}: {text}")
    if stage is None:
        raise InputError(f"{role} layer {quote_path(path)} cannot be opened; re-export it.")
    return stage


def _sniff(path: str) -> str:
    """' (its bytes are a PNG image)' when the content does not match the extension."""
    ext = os.path.splitext(path)[1].lower()
    expected = {".usdc": "usdc", ".usda": "usda", ".usdz": "usdz"}.get(ext)
    return mismatch(path, expected, " (its bytes are not USD)" if expected else "")


def check_composition(stage: Usd.Stage, path: str, prim: Usd.Prim) -> None:
    """Refuse composition errors (missing references, sublayers, cycles ...) that can change
    ``prim``: errors at the prim, its ancestors (the pseudo-root for sublayers) or below it."""
    target = prim.GetPath()
    for error in stage.GetCompositionErrors():
        try:
            site = error.rootSite.path
        except Exception:  # noqa: BLE001
            site = Sdf.Path.absoluteRootPath
        if target.HasPrefix(site) or site.HasPrefix(target):
            raise InputError(
                f"composition error in {quote_path(path)} affecting <{target}>: {library_text(error)}; "
                "fix or remove that reference, payload or sublayer."
            )


def _meshes(stage: Usd.Stage, root: Usd.Prim | None = None) -> list[Usd.Prim]:
    prims = Usd.PrimRange(root, Usd.TraverseInstanceProxies()) if root else stage.Traverse(Usd.TraverseInstanceProxies())
    return [p for p in prims if p.IsA(UsdGeom.Mesh)]


def _list(prims: list[Usd.Prim], limit: int = 8) -> str:
    names = [f"<{p.GetPath()}>" for p in prims[:limit]]
    more = f" and {len(prims) - limit} more" if len(prims) > limit else ""
    return ", ".join(names) + more


def find_mesh(stage: Usd.Stage, path: str, prim_path: str | None, role: str) -> Usd.Prim:
    """The mesh to morph: ``prim_path`` if given, else the single Mesh under the defaultPrim,
    else the single Mesh in the stage."""
    flag = f"--{role}-prim"
    if prim_path:
        if not Sdf.Path.IsValidPathString(prim_path) or not Sdf.Path(prim_path).IsAbsolutePath() or not Sdf.Path(prim_path).IsPrimPath():
            raise UsageError(f"{flag} {prim_path!r} is not an absolute prim path; write it like /World/Cat.")
        prim = stage.GetPrimAtPath(prim_path)
        if not prim or not prim.IsValid():
            meshes = _meshes(stage)
            hint = f"meshes there: {_list(meshes)}" if meshes else "it has no meshes"
            variants = _variant_hint(stage, Sdf.Path(prim_path))
            if variants:
                hint += f"; it may be in an unselected variant ({variants}): select it in the layer"
            raise InputNotFoundError(f"no prim at <{prim_path}> in {quote_path(path)}; {hint}. Pass one with {flag}.")
        if not prim.IsA(UsdGeom.Mesh):
            meshes = _meshes(stage, prim) or _meshes(stage)
            raise InputError(
                f"<{prim_path}> in {quote_path(path)} is a {prim.GetTypeName() or 'typeless prim'}, not a Mesh; "
                f"meshes: {_list(meshes) or 'none'}. Pass one with {flag}."
            )
        return prim
    default = stage.GetDefaultPrim()
    candidates = _meshes(stage, default) if default else []
    if len(candidates) != 1:
        everywhere = _meshes(stage)
        if len(everywhere) == 1:
            return everywhere[0]
        if not candidates:
            candidates = everywhere
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        raise InputError(f"{role} layer {quote_path(path)} holds no Mesh prim; pass a layer with a UsdGeom.Mesh.")
    raise InputError(f"{role} layer {quote_path(path)} holds {len(candidates)} meshes: {_list(candidates)}; choose one with {flag}.")


def _variant_hint(stage: Usd.Stage, path: Sdf.Path) -> str:
    """The variant sets on the existing ancestors of ``path``, with their selections."""
    out = []
    for ancestor in path.GetPrefixes():
        prim = stage.GetPrimAtPath(ancestor)
        if not prim:
            break
        vsets = prim.GetVariantSets()
        for name in vsets.GetNames():
            vs = vsets.GetVariantSet(name)
            out.append(f"<{ancestor}> {name} = {vs.GetVariantSelection() or '(none)'} of {', '.join(vs.GetVariantNames())}")
    return "; ".join(out)


def _time_for(attr: Usd.Attribute, time: float | None) -> tuple[Usd.TimeCode, str]:
    if time is not None:
        return Usd.TimeCode(time), f"{time:g}"
    if attr.HasAuthoredValue() and attr.Get(Usd.TimeCode.Default()) is not None:
        return Usd.TimeCode.Default(), "default"
    samples = attr.GetTimeSamples()
    if samples:
        return Usd.TimeCode(samples[0]), f"{samples[0]:g} (first time sample)"
    return Usd.TimeCode.Default(), "default"


def _array(attr: Usd.Attribute, time: Usd.TimeCode, dtype, where: str, what: str) -> np.ndarray:
    value = attr.Get(time)
    if value is None:
        raise InputError(f"mesh {where} has no {what} value at that time; author {attr.GetName()}.")
    try:
        return np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise InputError(f"mesh {where} {attr.GetName()} holds {attr.GetTypeName()} values that are not numbers; "
                         "fix the mesh's export.") from None


def _authored_type(attr: Usd.Attribute) -> Sdf.ValueTypeName:
    """The type the strongest opinion was written with (GetTypeName gives the schema's)."""
    stack = attr.GetPropertyStack(Usd.TimeCode.Default())
    if not stack:
        return attr.GetTypeName()
    type_name = getattr(stack[0], "typeName", None)  # a damaged layer can hold a relationship here
    if type_name is None:
        raise InputError(f"<{attr.GetPath()}> is authored as a relationship, not an attribute; the layer is damaged.")
    return type_name


def _read_uv(prim: Usd.Prim, name: str, time: Usd.TimeCode, face_indices: np.ndarray, n_points: int, where: str) -> UVSet:
    api = UsdGeom.PrimvarsAPI(prim)
    pv = api.GetPrimvar(name)
    if not pv or not pv.HasValue():
        others = [p.GetPrimvarName() for p in api.GetPrimvarsWithValues()
                  if p.GetTypeName() in (Sdf.ValueTypeNames.TexCoord2fArray, Sdf.ValueTypeNames.Float2Array,
                                         Sdf.ValueTypeNames.TexCoord2dArray, Sdf.ValueTypeNames.Double2Array)]
        hint = f"its 2D primvars: {', '.join(others)}; pass one with --uv-primvar" if others else "add a texCoord2f[] primvars:st"
        raise InputError(f"mesh {where} has no primvars:{name}; {hint}.")
    interp = pv.GetInterpolation()
    if interp == UsdGeom.Tokens.varying:
        interp = UsdGeom.Tokens.vertex  # the same for polygonal meshes
    if interp not in (UsdGeom.Tokens.vertex, UsdGeom.Tokens.faceVarying):
        raise InputError(f"mesh {where} primvars:{name} has interpolation '{interp}'; UVs need 'vertex' or 'faceVarying'.")
    raw = pv.Get(time)
    if raw is None:
        samples = pv.GetAttr().GetTimeSamples()
        raw = pv.Get(Usd.TimeCode(samples[0])) if samples else None
    values = np.asarray(raw, dtype=np.float64) if raw is not None else np.zeros((0, 2))
    if values.ndim != 2 or values.shape[1] != 2:
        raise InputError(f"mesh {where} primvars:{name} is of type {pv.GetTypeName()}; UVs need 2 components (texCoord2f[]).")
    expected = n_points if interp == UsdGeom.Tokens.vertex else len(face_indices)
    if pv.IsIndexed():
        idx = np.asarray(pv.GetIndices(time), dtype=np.int64)
        if len(idx) != expected:
            raise InputError(f"mesh {where} primvars:{name}:indices has {len(idx)} entries, {interp} needs {expected}; fix the UVs.")
        if len(idx) and (idx.min() < 0 or idx.max() >= len(values)):
            k = int(np.nonzero((idx < 0) | (idx >= len(values)))[0][0])
            raise InputError(f"mesh {where} primvars:{name}:indices[{k}] = {int(idx[k])} is outside [0, {len(values)}); fix the UVs.")
    else:
        if len(values) != expected:
            raise InputError(f"mesh {where} primvars:{name} has {len(values)} values, {interp} needs {expected}; fix the UVs.")
        idx = np.arange(expected, dtype=np.int64)
    corner = idx[face_indices] if interp == UsdGeom.Tokens.vertex else idx
    if interp == UsdGeom.Tokens.vertex and pv.IsIndexed():
        # expand to one value per point so corner indices are point indices
        values, corner = values[idx], face_indices.copy()
    return UVSet(name=name, values=values, corner_index=corner.astype(np.int64), interpolation=str(interp))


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
                      fallback=_vec4(tex, "fallback", 0.0)[:3] + (_vec4(tex, "fallback", 1.0)[3],))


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


def find_texture(prim: Usd.Prim, where: str, role: str, scratch: str | None = None) -> TextureRef:
    """The colour texture of the material bound to ``prim``: UsdPreviewSurface
    ``inputs:diffuseColor`` <- UsdUVTexture ``inputs:file``."""
    flag = f"--{role}-texture"
    surface = _surface_of(prim, where, flag)
    colour = surface.own_name("diffuseColor")
    tex, _output = _uv_texture(surface, "diffuseColor", where)
    if tex is None:
        raise InputError(f"<{surface.GetPath()}.inputs:{colour}> of mesh {where} is not textured; pass {flag} FILE.")
    if not tex or tex.GetIdAttr().Get() not in _TEXTURE_IDS:
        raise InputError(f"<{surface.GetPath()}.inputs:{colour}> of mesh {where} is not fed by a UsdUVTexture "
                         f"or a MaterialX image; pass {flag} FILE.")
    ref = _texture_ref(tex, where, flag, scratch)
    # the material's opacity comes from this texture's alpha: the morph's opacity will too
    opacity_tex, output = _uv_texture(surface, "opacity", where)
    from_alpha = opacity_tex is not None and opacity_tex.GetPrim() == tex.GetPrim() and output == "a"
    return dataclasses.replace(ref, opacity_from_alpha=from_alpha, weight=surface.weight("diffuseColor", where))


def _vec4(tex: UsdShade.Shader, name: str, default: float) -> tuple[float, float, float, float]:
    inp = tex.GetInput(name)
    value = inp.Get() if inp else None
    if value is None:
        return (default,) * 4
    out = tuple(float(v) for v in value)
    return (out + (default,) * 4)[:4] if len(out) < 4 else out[:4]


def read_material_inputs(prim: Usd.Prim, where: str, role: str, scratch: str | None = None,
                         notes: list[str] | None = None) -> tuple[MaterialInput, ...]:
    """The bound UsdPreviewSurface's other inputs (``model.SURFACE_INPUTS``) that are authored:
    textured (UsdUVTexture: file, output, scale, bias, wrap) or constant. An opacity taken from
    the diffuse texture's alpha travels with that texture instead."""
    flag = f"--{role}-texture"
    try:
        surface = _surface_of(prim, where, flag)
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


def read_inputs(source: str, target: str, source_prim: str | None, target_prim: str | None,
                time: float | None, uv_primvar: str, source_texture: str | None, target_texture: str | None,
                source_colorspace: str | None, target_colorspace: str | None,
                scratch: str | None) -> tuple[MeshData, MeshData, list[str]]:
    """Open both layers, pick and check both meshes, and put the target into the source's frame.

    Runs in a child process (see ``isolate.py``): only numpy data and notes come back."""
    notes: list[str] = []
    stages: dict[str, Usd.Stage] = {}
    meshes = []
    for role, path, prim_path, texture, space in (("source", source, source_prim, source_texture, source_colorspace),
                                                  ("target", target, target_prim, target_texture, target_colorspace)):
        key = os.path.realpath(path)
        try:
            if key not in stages:
                stages[key] = open_stage(path, role, notes)
            stage = stages[key]
            prim = find_mesh(stage, path, prim_path, role)
            check_composition(stage, path, prim)
            mesh = read_mesh(stage, path, prim, role, time=time, uv_primvar=uv_primvar,
                             texture_override=texture, texture_color_space=space, scratch=scratch, notes=notes)
        except Tf.ErrorException as exc:  # values of a crate are decoded lazily: damage shows here
            raise InputError(f"{role} layer {quote_path(path)} is damaged: {exception_text(exc)}; re-export it.") from None
        except UnicodeDecodeError:  # a name, token or string whose bytes are not UTF-8
            raise InputError(f"{role} layer {quote_path(path)} is damaged: it holds text that is not UTF-8; re-export it.") from None
        except (TypeError, ValueError, AttributeError, OverflowError) as exc:
            # found by fuzzing: corrupt layers that open but hold values of impossible types
            # (an unregistered value type, a relationship where an attribute belongs)
            raise InputError(f"{role} layer {quote_path(path)} is damaged: it holds data of the wrong kind "
                             f"({type(exc).__name__}: {library_text(exc, 120)}); re-export it.") from None
        check_mesh(mesh)
        meshes.append(mesh)
    src, tgt = meshes
    check_same_topology(src, tgt)
    converted, note = convert_frame(tgt.points, tgt.up_axis, tgt.meters_per_unit, src.up_axis, src.meters_per_unit)
    tgt = dataclasses.replace(tgt, points=converted, conversion=note)
    return src, tgt, notes


def convert_frame(points: np.ndarray, from_up: str, from_mpu: float, to_up: str, to_mpu: float) -> tuple[np.ndarray, str]:
    """Express points authored in (from_up, from_mpu) in the frame (to_up, to_mpu)."""
    out = np.asarray(points, dtype=np.float64)
    notes = []
    if from_mpu != to_mpu:
        out = out * (from_mpu / to_mpu)
        notes.append(f"scaled by {from_mpu / to_mpu:g} (metersPerUnit {from_mpu:g} -> {to_mpu:g})")
    if from_up != to_up:
        x, y, z = out[:, 0], out[:, 1], out[:, 2]
        if from_up == "Y" and to_up == "Z":  # +90 degrees about X: +Y becomes +Z
            out = np.stack([x, -z, y], axis=1)
        else:  # Z-up -> Y-up: -90 degrees about X
            out = np.stack([x, z, -y], axis=1)
        notes.append(f"rotated {from_up}-up -> {to_up}-up about X")
    return out, "; ".join(notes)


def read_mesh(
    stage: Usd.Stage,
    path: str,
    prim: Usd.Prim,
    role: str,
    time: float | None = None,
    uv_primvar: str = "st",
    texture_override: str | None = None,
    texture_color_space: str | None = None,
    scratch: str | None = None,
    notes: list[str] | None = None,
) -> MeshData:
    """Read the mesh at ``prim`` (points at ``time``: default value, else first sample)."""
    mesh = UsdGeom.Mesh(prim)
    where = f"{quote_path(path)} <{prim.GetPath()}>"
    points_attr = mesh.GetPointsAttr()
    for attr, wanted in ((mesh.GetFaceVertexCountsAttr(), Sdf.ValueTypeNames.IntArray),
                         (mesh.GetFaceVertexIndicesAttr(), Sdf.ValueTypeNames.IntArray)):
        if attr.HasAuthoredValue() and _authored_type(attr) != wanted:
            raise InputError(f"mesh {where} {attr.GetName()} is {_authored_type(attr)}, USD wants {wanted}; fix the mesh's export.")
    points_type = _authored_type(points_attr)
    if points_attr.HasAuthoredValue() and points_type not in (
            Sdf.ValueTypeNames.Point3fArray, Sdf.ValueTypeNames.Float3Array, Sdf.ValueTypeNames.Vector3fArray):
        if points_type not in (Sdf.ValueTypeNames.Point3dArray, Sdf.ValueTypeNames.Double3Array):
            raise InputError(f"mesh {where} points is {points_type}, USD wants point3f[]; fix the mesh's export.")
        if notes is not None:
            notes.append(f"mesh {where} points is {points_type}, not point3f[]: read as doubles, written as floats")
    tc, time_text = _time_for(points_attr, time)
    points = _array(points_attr, tc, np.float64, where, "points").reshape(-1, 3)
    counts = _array(mesh.GetFaceVertexCountsAttr(), tc, np.int64, where, "faceVertexCounts").reshape(-1)
    indices = _array(mesh.GetFaceVertexIndicesAttr(), tc, np.int64, where, "faceVertexIndices").reshape(-1)
    for attr in (mesh.GetFaceVertexCountsAttr(), mesh.GetFaceVertexIndicesAttr()):
        if attr.GetNumTimeSamples() > 1:
            raise InputError(f"mesh {where} has time-sampled {attr.GetName()} (changing topology); usdmorph needs fixed topology.")
    if len(counts) and int(counts.sum()) != len(indices):
        raise InputError(f"mesh {where} faceVertexCounts sum to {int(counts.sum())} but it has {len(indices)} faceVertexIndices; fix the mesh.")
    if len(indices) and (indices.min() < 0 or indices.max() >= len(points)):
        raise InputError(f"mesh {where} has faceVertexIndices outside [0, {len(points)}); fix the mesh.")
    uv = _read_uv(prim, uv_primvar, tc, indices, len(points), where)
    material = read_material_inputs(prim, where, role, scratch, notes)
    if texture_override:
        texture = TextureRef(resolved=texture_override, authored=texture_override, origin=f"--{role}-texture",
                             color_space=texture_color_space or "auto")
    else:
        texture = find_texture(prim, where, role, scratch)
        if texture_color_space:
            texture = dataclasses.replace(texture, color_space=texture_color_space)
    meters_per_unit = float(UsdGeom.GetStageMetersPerUnit(stage))
    if not (np.isfinite(meters_per_unit) and meters_per_unit > 0):  # found by fuzzing: 0 divides
        raise InputError(f"{role} layer {quote_path(path)} has metersPerUnit {meters_per_unit:g}; set a positive value "
                         "(1 for metres, 0.01 for centimetres).")
    up_axis = str(UsdGeom.GetStageUpAxis(stage))
    if up_axis not in ("Y", "Z"):
        raise InputError(f"{role} layer {quote_path(path)} has upAxis {up_axis!r}; set \"Y\" or \"Z\".")
    return MeshData(
        layer=path,
        prim_path=str(prim.GetPath()),
        points=points,
        face_counts=counts,
        face_indices=indices,
        orientation=str(mesh.GetOrientationAttr().Get() or "rightHanded"),
        subdivision_scheme=str(mesh.GetSubdivisionSchemeAttr().Get() or "catmullClark"),
        uv=uv,
        texture=texture,
        up_axis=up_axis,
        meters_per_unit=meters_per_unit,
        time=time_text,
        material=material,
    )


def job_record(output: str, digest_attr: str, inputs_attr: str) -> tuple[str, list[str]] | None:
    """(digest, input files as absolute paths) a usdmorph output records (``digest.py``), or
    None when it records none or does not open."""
    try:
        layer = Sdf.Layer.OpenAsAnonymous(output)
    except Exception:  # noqa: BLE001 - an unreadable output is simply not up to date
        return None
    if layer is None:
        return None
    stage = Usd.Stage.Open(layer)
    base = os.path.dirname(os.path.abspath(output))
    for prim in stage.Traverse():
        attr = prim.GetAttribute(digest_attr)
        if attr and attr.Get():
            files = prim.GetAttribute(inputs_attr).Get() or []
            return str(attr.Get()), [os.path.normpath(os.path.join(base, f)) for f in files]
    return None
