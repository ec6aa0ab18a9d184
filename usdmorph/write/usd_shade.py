"""The material network of the output stage, authored directly in UsdShade.

MaterialX (render context ``mtlx``)::

    ND_geompropvalue_vector2 (geomprop "st")
        -> ND_image_color3 (warped source EXR) -> ND_mix_color3.bg
        -> ND_image_color3 (warped target EXR) -> ND_mix_color3.fg
    ND_mix_color3.mix: time-sampled 0 at START, 1 at END
    ND_mix_color3 -> ND_UsdPreviewSurface_surfaceshader.diffuseColor -> outputs:mtlx:surface

Where an input's opacity is its texture's alpha, the images and the mix are color4, and
ND_convert_color4_color3 feeds diffuseColor and ND_extract_color4 (index 3) feeds opacity.
Every other morphed input (``material/inputs.py``) gets its own ND_image_<type> per textured end (a
constant on the mix for a constant end) and ND_mix_<type> with the same weight.

With ``--udim-out`` the texture paths hold ``<UDIM>``: each ND_image_* becomes one image per tile
(ND_subtract_vector2 shifts st into the tile, "constant" addressing reads black outside it,
ND_add_<type> sums the tiles), because MaterialX in Storm does not resolve ``<UDIM>``; the
fallback's UsdUVTexture keeps the ``<UDIM>`` path, which UsdUVTexture readers resolve.

Universal fallback (``outputs:surface``) for renderers without MaterialX::

    UsdPrimvarReader_float2 (st) -> UsdUVTexture (file time-sampled through K pre-blended
    keys, held between samples; sourceColorSpace "raw") -> UsdPreviewSurface.diffuseColor
    (and outputs:a -> opacity where the opacity is the alpha); one UsdUVTexture per other
    textured input, or the input itself time-sampled when both ends are constants
"""

from __future__ import annotations

from pxr import Gf, Sdf, Usd, UsdShade

from .plan import InputShading, ShadingPlan

MIX_INPUT = "morph_mix"


def _shader(stage: Usd.Stage, path: Sdf.Path, shader_id: str) -> UsdShade.Shader:
    shader = UsdShade.Shader.Define(stage, path)
    shader.CreateIdAttr(shader_id)
    return shader


def build_material(stage: Usd.Stage, material_path: Sdf.Path, plan: ShadingPlan) -> UsdShade.Material:
    """Author the morph material at ``material_path`` and return it."""
    material = UsdShade.Material.Define(stage, material_path)
    # the colour space the warped textures are in, for everything under the material
    Usd.ColorSpaceAPI.Apply(material.GetPrim()).CreateColorSpaceNameAttr(plan.usd_color_space)

    # --- MaterialX network --------------------------------------------------------------
    st = _shader(stage, material_path.AppendChild("mtlx_st"), "ND_geompropvalue_vector2")
    st.CreateInput("geomprop", Sdf.ValueTypeNames.String).Set(plan.uv_primvar)
    st_out = st.CreateOutput("out", Sdf.ValueTypeNames.Float2)

    # colour and opacity together (color4) where the opacity is the textures' alpha; a one-channel
    # file read as color3 repeats its channel into r, g and b (MaterialX's image node)
    kind, vtype = ("color4", Sdf.ValueTypeNames.Color4f) if plan.opacity else ("color3", Sdf.ValueTypeNames.Color3f)
    images = {role: _mtlx_image(stage, material_path, f"mtlx_{role}_image", kind, asset, st_out, plan.color_space, plan)
              for role, asset in (("source", plan.source_texture), ("target", plan.target_texture))}

    mix = _shader(stage, material_path.AppendChild("mtlx_mix"), f"ND_mix_{kind}")
    mix.CreateInput("bg", vtype).ConnectToSource(images["source"])
    mix.CreateInput("fg", vtype).ConnectToSource(images["target"])
    mix_input = mix.CreateInput("mix", Sdf.ValueTypeNames.Float)
    if plan.material_interface:
        weight = material.CreateInput(MIX_INPUT, Sdf.ValueTypeNames.Float)
        mix_input.ConnectToSource(weight)
        weight_attr = weight.GetAttr()
    else:
        weight_attr = mix_input.GetAttr()
    _weight(weight_attr, plan)
    mix_out = mix.CreateOutput("out", vtype)

    surface = _shader(stage, material_path.AppendChild("mtlx_surface"), "ND_UsdPreviewSurface_surfaceshader")
    diffuse = surface.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f)
    if plan.opacity:
        rgb = _shader(stage, material_path.AppendChild("mtlx_rgb"), "ND_convert_color4_color3")
        rgb.CreateInput("in", vtype).ConnectToSource(mix_out)
        diffuse.ConnectToSource(rgb.CreateOutput("out", Sdf.ValueTypeNames.Color3f))
        alpha = _shader(stage, material_path.AppendChild("mtlx_alpha"), "ND_extract_color4")
        alpha.CreateInput("in", vtype).ConnectToSource(mix_out)
        alpha.CreateInput("index", Sdf.ValueTypeNames.Int).Set(3)
        surface.CreateInput("opacity", Sdf.ValueTypeNames.Float).ConnectToSource(
            alpha.CreateOutput("out", Sdf.ValueTypeNames.Float))
    else:
        diffuse.ConnectToSource(mix_out)
    for inp in plan.inputs:
        _mtlx_input(stage, material_path, material, surface, st_out, inp, plan)
    surface_out = surface.CreateOutput("out", Sdf.ValueTypeNames.Token)
    material.CreateSurfaceOutput("mtlx").ConnectToSource(surface_out)

    # --- universal fallback ---------------------------------------------------------------
    reader = _shader(stage, material_path.AppendChild("preview_st"), "UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set(plan.uv_primvar)
    reader_out = reader.CreateOutput("result", Sdf.ValueTypeNames.Float2)

    tex = _key_texture(stage, material_path.AppendChild("preview_texture"), plan.fallback_keys, reader_out)
    rgb = tex.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)

    preview = _shader(stage, material_path.AppendChild("preview_surface"), "UsdPreviewSurface")
    preview.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(rgb)
    if plan.opacity:  # a one-channel file's a output is 1, a two-channel file's its second channel
        preview.CreateInput("opacity", Sdf.ValueTypeNames.Float).ConnectToSource(tex.CreateOutput("a", Sdf.ValueTypeNames.Float))
    if not any(inp.name == "roughness" for inp in plan.inputs):
        preview.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(0.6)
    for inp in plan.inputs:
        _preview_input(stage, material_path, preview, reader_out, inp, plan)
    material.CreateSurfaceOutput().ConnectToSource(preview.CreateOutput("surface", Sdf.ValueTypeNames.Token))
    return material


_TYPES = {"float": Sdf.ValueTypeNames.Float, "color3": Sdf.ValueTypeNames.Color3f, "color4": Sdf.ValueTypeNames.Color4f,
          "vector3": Sdf.ValueTypeNames.Vector3f}
#: the UsdPreviewSurface fallback's own input types where they differ from MaterialX's
_PREVIEW_TYPES = {"normal": Sdf.ValueTypeNames.Normal3f}


def _mtlx_image(stage, material_path: Sdf.Path, name: str, mx_type: str, asset: str, st_out, color_space: str | None,
                plan: ShadingPlan):
    """An ND_image_<type> of ``asset`` at the shared st; its output. For a UDIM set, one image
    per tile instead (MaterialX in Storm does not resolve ``<UDIM>``): tile 1001 + u + 10 v reads
    its file at st - (u, v), black outside [0, 1]² ("constant" addressing), and the tiles are
    summed, so each shading point takes the one tile it lies in."""
    vtype = _TYPES[mx_type]

    def image(path: Sdf.Path, file: str, texcoord, constant: bool):
        node = _shader(stage, path, f"ND_image_{mx_type}")
        file_input = node.CreateInput("file", Sdf.ValueTypeNames.Asset)
        file_input.Set(Sdf.AssetPath(file))
        if color_space:
            file_input.GetAttr().SetColorSpace(color_space)
        node.CreateInput("texcoord", Sdf.ValueTypeNames.Float2).ConnectToSource(texcoord)
        if constant:
            node.CreateInput("uaddressmode", Sdf.ValueTypeNames.String).Set("constant")
            node.CreateInput("vaddressmode", Sdf.ValueTypeNames.String).Set("constant")
        return node.CreateOutput("out", vtype)

    if not plan.udim_tiles:
        return image(material_path.AppendChild(name), asset, st_out, False)
    total = None
    for tile in plan.udim_tiles:
        u, v = (tile - 1001) % 10, (tile - 1001) // 10
        shift = _shader(stage, material_path.AppendChild(f"{name}_{tile}_st"), "ND_subtract_vector2")
        shift.CreateInput("in1", Sdf.ValueTypeNames.Float2).ConnectToSource(st_out)
        shift.CreateInput("in2", Sdf.ValueTypeNames.Float2).Set(Gf.Vec2f(u, v))
        out = image(material_path.AppendChild(f"{name}_{tile}"), asset.replace("<UDIM>", str(tile)),
                    shift.CreateOutput("out", Sdf.ValueTypeNames.Float2), True)
        if total is None:
            total = out
            continue
        add = _shader(stage, material_path.AppendChild(f"{name}_{tile}_add"), f"ND_add_{mx_type}")
        add.CreateInput("in1", vtype).ConnectToSource(total)
        add.CreateInput("in2", vtype).ConnectToSource(out)
        total = add.CreateOutput("out", vtype)
    return total


def _key_texture(stage, path: Sdf.Path, keys, reader_out) -> UsdShade.Shader:
    """A UsdUVTexture whose file steps through pre-blended keys (held between samples), read
    raw and clamped, at the shared st."""
    tex = _shader(stage, path, "UsdUVTexture")
    file_input = tex.CreateInput("file", Sdf.ValueTypeNames.Asset)
    # the default is the source end: clients that read material inputs at the default time
    # (Blender's importer) find a file there instead of none
    file_input.Set(Sdf.AssetPath(keys[0][2]))
    for time, _weight, asset in keys:
        file_input.Set(Sdf.AssetPath(asset), Usd.TimeCode(time))
    tex.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("raw")
    tex.CreateInput("wrapS", Sdf.ValueTypeNames.Token).Set("clamp")
    tex.CreateInput("wrapT", Sdf.ValueTypeNames.Token).Set("clamp")
    tex.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader_out)
    return tex


def _weight(attr: Usd.Attribute, plan: ShadingPlan) -> None:
    """The morph's weight: 0 at START, 1 at END, linear between; 0 (the source) by default."""
    attr.Set(0.0)
    attr.Set(0.0, Usd.TimeCode(plan.start))
    attr.Set(1.0, Usd.TimeCode(plan.end))


def _value(inp: InputShading, i: int):
    v = inp.values[i]
    return float(v) if inp.mx_type == "float" else Gf.Vec3f(*v)


def _is_normal(inp: InputShading) -> bool:
    return inp.mx_type == "vector3"


def _mtlx_input(stage, material_path, material, surface, st_out, inp: InputShading, plan: ShadingPlan) -> None:
    """ND_image_<type> for each textured end (the constant of a constant end instead), mixed by
    the morph's weight into the surface's input of the same name."""
    vtype = _TYPES[inp.mx_type]
    mix = _shader(stage, material_path.AppendChild(f"mtlx_{inp.name}_mix"), f"ND_mix_{inp.mx_type}")
    for end, side, asset in ((0, "bg", inp.source_texture), (1, "fg", inp.target_texture)):
        port = mix.CreateInput(side, vtype)
        if asset:
            role = "source" if end == 0 else "target"
            port.ConnectToSource(_mtlx_image(stage, material_path, f"mtlx_{inp.name}_{role}_image", inp.mx_type, asset,
                                             st_out, plan.color_space if inp.colour else None, plan))
        else:
            port.Set(_value(inp, end))
    weight = mix.CreateInput("mix", Sdf.ValueTypeNames.Float)
    if plan.material_interface:
        weight.ConnectToSource(material.GetInput(MIX_INPUT))
    else:
        _weight(weight.GetAttr(), plan)
    out = mix.CreateOutput("out", vtype)
    if _is_normal(inp):  # a blend of unit vectors is shorter than one
        unit = _shader(stage, material_path.AppendChild(f"mtlx_{inp.name}_normalize"), "ND_normalize_vector3")
        unit.CreateInput("in", vtype).ConnectToSource(out)
        out = unit.CreateOutput("out", vtype)
    surface.CreateInput(inp.name, vtype).ConnectToSource(out)


def _preview_input(stage, material_path, preview, reader_out, inp: InputShading, plan: ShadingPlan) -> None:
    """A UsdUVTexture stepping through the pre-blended keys, or, for two constants, the input
    itself time-sampled from one to the other."""
    vtype = _PREVIEW_TYPES.get(inp.name, _TYPES[inp.mx_type])
    target = preview.CreateInput(inp.name, vtype)
    if not inp.fallback_keys:
        start, end = _value(inp, 0), _value(inp, 1)
        target.Set(start)  # the default (the source end), or the one value when nothing changes
        if end != start:
            target.Set(start, Usd.TimeCode(plan.start))
            target.Set(end, Usd.TimeCode(plan.end))
        return
    tex = _key_texture(stage, material_path.AppendChild(f"preview_{inp.name}"), inp.fallback_keys, reader_out)
    if inp.mx_type == "float":
        target.ConnectToSource(tex.CreateOutput("r", Sdf.ValueTypeNames.Float))
    else:
        target.ConnectToSource(tex.CreateOutput("rgb", Sdf.ValueTypeNames.Float3))
