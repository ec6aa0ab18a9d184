"""Checks every stage the tests write must pass: the USD validators and the MaterialX
standard library (usd-core has no MaterialX plugin, so ND_* ids are checked with materialx)."""

from __future__ import annotations

from pxr import Sdf, Usd, UsdShade, UsdValidation

# UsdShade value types by MaterialX type name
MTLX_TYPES = {
    "vector2": {Sdf.ValueTypeNames.Float2},
    "color3": {Sdf.ValueTypeNames.Color3f},
    "color4": {Sdf.ValueTypeNames.Color4f},
    "vector3": {Sdf.ValueTypeNames.Vector3f, Sdf.ValueTypeNames.Float3},
    "float": {Sdf.ValueTypeNames.Float},
    "filename": {Sdf.ValueTypeNames.Asset},
    "string": {Sdf.ValueTypeNames.String},
    "surfaceshader": {Sdf.ValueTypeNames.Token},
    "integer": {Sdf.ValueTypeNames.Int},
}


def validation_errors(stage: Usd.Stage) -> list[str]:
    """Every validator's errors, less ShaderSdrCompliance's 'not in sdrRegistry' for ND_* ids."""
    registry = UsdValidation.ValidationRegistry()
    context = UsdValidation.ValidationContext(registry.GetOrLoadAllValidators())
    out = []
    for error in context.Validate(stage):
        text = error.GetMessage()
        if error.GetName() == "MissingShaderIdInRegistry" and "'ND_" in text:
            continue
        out.append(f"{error.GetName()}: {text}")
    return out


def _mtlx_library():
    import MaterialX as mx

    lib = mx.createDocument()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), mx.getDefaultDataSearchPath(), lib)
    return lib


def materialx_errors(stage: Usd.Stage) -> list[str]:
    """Each ND_* shader's id, inputs and outputs, and their types, against the standard library."""
    lib = _mtlx_library()
    out = []
    for prim in stage.Traverse():
        shader = UsdShade.Shader(prim)
        if not shader:
            continue
        sid = shader.GetIdAttr().Get() or ""
        if not sid.startswith("ND_"):
            continue
        nodedef = lib.getNodeDef(sid)
        if nodedef is None:
            out.append(f"<{prim.GetPath()}>: {sid} is not in the MaterialX standard library")
            continue
        inputs = {i.getName(): i.getType() for i in nodedef.getActiveInputs()}
        outputs = {o.getName(): o.getType() for o in nodedef.getActiveOutputs()}
        for inp in shader.GetInputs():
            name = inp.GetBaseName()
            if name not in inputs:
                out.append(f"<{prim.GetPath()}>: {sid} has no input {name}")
            elif inp.GetTypeName() not in MTLX_TYPES.get(inputs[name], set()):
                out.append(f"<{prim.GetPath()}>: input {name} is {inp.GetTypeName()}, {sid} wants {inputs[name]}")
        for o in shader.GetOutputs():
            name = o.GetBaseName()
            if name not in outputs:
                out.append(f"<{prim.GetPath()}>: {sid} has no output {name}")
            elif o.GetTypeName() not in MTLX_TYPES.get(outputs[name], set()):
                out.append(f"<{prim.GetPath()}>: output {name} is {o.GetTypeName()}, {sid} wants {outputs[name]}")
    return out


def _source_of(inp):
    sources = inp.GetConnectedSources()[0] if inp else []
    return (UsdShade.Shader(sources[0].source.GetPrim()), sources[0].sourceName) if sources else (None, None)


def tile_images(node) -> list:
    """The ND_image_* nodes an input reads: [(None, image)] for one file, or for a UDIM set
    [(tile, image)] through the ND_add_* chain, each image reading at st - (u, v) of its tile
    with "constant" addressing (``usd_shade._mtlx_image``); [] when the network is not that."""
    if node is None:
        return []
    sid = node.GetIdAttr().Get()
    if sid.startswith("ND_add_"):
        parts = [tile_images(_source_of(node.GetInput(n))[0]) for n in ("in1", "in2")]
        return parts[0] + parts[1] if all(parts) and all(t is not None for p in parts for t, _ in p) else []
    if not sid.startswith("ND_image_"):
        return []
    shift, _ = _source_of(node.GetInput("texcoord"))
    if shift is None or shift.GetIdAttr().Get() != "ND_subtract_vector2":
        return [(None, node)]
    u, v = shift.GetInput("in2").Get()
    constant = all(node.GetInput(m) and node.GetInput(m).Get() == "constant" for m in ("uaddressmode", "vaddressmode"))
    return [(1001 + int(u) + 10 * int(v), node)] if constant and u == int(u) and v == int(v) else []


def morph_stage_errors(stage: Usd.Stage, source_points, target_points, start: float, end: float, keys: int = 5) -> list[str]:
    """Every point of the output stage's contract (issue 2, section 6) as a list of problems."""
    import numpy as np
    from pxr import UsdGeom

    errors = []

    def need(cond, text):
        if not cond:
            errors.append(text)

    default = stage.GetDefaultPrim()
    need(bool(default), "no defaultPrim")
    need((stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (start, end), "start/end time codes")
    meshes = [p for p in Usd.PrimRange(default) if p.IsA(UsdGeom.Mesh)] if default else []
    need(len(meshes) == 1, f"{len(meshes)} meshes under the defaultPrim")
    if len(meshes) != 1:
        return errors
    mesh = UsdGeom.Mesh(meshes[0])
    pts = mesh.GetPointsAttr()
    need(pts.GetNumTimeSamples() == 2, "points need exactly two samples")
    need(np.allclose(pts.Get(start), source_points, atol=1e-5), "points at START are not the source's")
    need(np.allclose(pts.Get(end), target_points, atol=1e-4 * max(1.0, float(np.abs(target_points).max()))), "points at END are not the target's")
    mid = 0.5 * (start + end)
    need(np.allclose(pts.Get(mid), 0.5 * (np.asarray(source_points) + np.asarray(target_points)), atol=1e-4 * max(1.0, float(np.abs(target_points).max()))),
         "points halfway are not the blend")
    need(list(mesh.GetExtentAttr().GetTimeSamples()) == list(pts.GetTimeSamples()), "extent not at every points sample")
    pv = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    need(pv and pv.GetTypeName() == Sdf.ValueTypeNames.TexCoord2fArray, "primvars:st is not texCoord2f[]")
    need(pv and pv.GetInterpolation() in ("vertex", "faceVarying"), "st interpolation")
    need(pv and pv.GetAttr().GetNumTimeSamples() == 0, "st is time-sampled")
    need(mesh.GetPrim().HasAPI(UsdShade.MaterialBindingAPI), "no MaterialBindingAPI")
    need("TextureMorphAPI" in mesh.GetPrim().GetAppliedSchemas(), "no TextureMorphAPI")
    material = UsdShade.MaterialBindingAPI(mesh).GetDirectBinding().GetMaterial()
    need(bool(material), "no bound material")
    if not material:
        return errors
    surface, _ = _source_of(material.GetSurfaceOutput("mtlx"))
    mix, _ = _source_of(surface.GetInput("diffuseColor")) if surface else (None, None)
    kind = "color3"
    if mix is not None and mix.GetIdAttr().Get() == "ND_convert_color4_color3":  # opacity from alpha
        kind = "color4"
        mix, _ = _source_of(mix.GetInput("in"))
        extract, _ = _source_of(surface.GetInput("opacity"))
        need(extract is not None and extract.GetIdAttr().Get() == "ND_extract_color4"
             and extract.GetInput("index").Get() == 3, "mtlx opacity is not the mix's alpha")
        if extract is not None:
            need(_source_of(extract.GetInput("in"))[0].GetPrim() == mix.GetPrim(), "mtlx opacity is not the mix's alpha")
    need(mix is not None and mix.GetIdAttr().Get() == f"ND_mix_{kind}", f"mtlx surface is not fed by ND_mix_{kind}")
    if mix is not None:
        bg, _ = _source_of(mix.GetInput("bg"))
        fg, _ = _source_of(mix.GetInput("fg"))
        for node, name in ((bg, "source_warped.exr"), (fg, "target_warped.exr")):
            tiles = tile_images(node)
            need(bool(tiles), f"mix input for {name} is missing")
            for tile, image in tiles:
                want = name if tile is None else name.replace(".exr", f".{tile}.exr")
                need(image.GetIdAttr().Get() == f"ND_image_{kind}", f"mix inputs are not ND_image_{kind}")
                f = image.GetInput("file").GetAttr()
                need(f.Get().path.endswith(want) and f.Get().resolvedPath, f"{want} not referenced or not found")
                need(bool(f.GetColorSpace()), f"no colorSpace on {want}")
        w = mix.GetInput("mix")
        weight_attr = w.GetAttr() if w.GetAttr().GetNumTimeSamples() else material.GetInput("morph_mix").GetAttr()
        values = [weight_attr.Get(t) for t in np.linspace(start, end, 17)]
        need(values[0] == 0.0 and values[-1] == 1.0 and all(b >= a for a, b in zip(values, values[1:])), "mix weight is not 0 -> 1, non-decreasing")
    preview, _ = _source_of(material.GetSurfaceOutput())
    need(preview is not None and preview.GetIdAttr().Get() == "UsdPreviewSurface", "no UsdPreviewSurface fallback")
    if preview is not None:
        tex, _ = _source_of(preview.GetInput("diffuseColor"))
        need(tex is not None and tex.GetIdAttr().Get() == "UsdUVTexture", "fallback not fed by UsdUVTexture")
        if kind == "color4":
            alpha, output = _source_of(preview.GetInput("opacity"))
            need(alpha is not None and tex is not None and alpha.GetPrim() == tex.GetPrim() and output == "a",
                 "fallback opacity is not the texture's a")
        if tex is not None:
            need(len(tex.GetInput("file").GetAttr().GetTimeSamples()) == keys, "fallback key count")
            udim = any(t is not None for t, _ in tile_images(bg)) if mix is not None else False
            first = tex.GetInput("file").GetAttr().Get(start)
            need(first is not None and ("<UDIM>" in first.path) == udim, "fallback file is not the <UDIM> set")
            need(tex.GetInput("sourceColorSpace").Get() == "raw", "fallback sourceColorSpace")
            reader, _ = _source_of(tex.GetInput("st"))
            need(reader is not None and reader.GetIdAttr().Get() == "UsdPrimvarReader_float2", "fallback st reader")
    errors += shader_default_errors(stage)
    errors += validation_errors(stage)
    errors += materialx_errors(stage)
    return errors


def shader_default_errors(stage: Usd.Stage) -> list[str]:
    """Every time-sampled shader or material input also has a default value (clients that read
    materials at the default time, Blender's importer among them, find one), the default is the
    value at the first sample (the source end), and no input is time-sampled with one value."""
    errors = []
    for prim in stage.Traverse():
        if not (prim.IsA(UsdShade.Shader) or prim.IsA(UsdShade.Material)):
            continue
        for attr in prim.GetAttributes():
            if not attr.GetName().startswith("inputs:") or not attr.GetNumTimeSamples():
                continue
            samples = attr.GetTimeSamples()
            default = attr.Get(Usd.TimeCode.Default())
            first = attr.Get(samples[0])
            if default is None:
                errors.append(f"{attr.GetPath()} is time-sampled with no default")
            elif default != first:
                errors.append(f"{attr.GetPath()} default {default} is not its first sample {first}")
            if len({str(attr.Get(t)) for t in samples}) == 1:
                errors.append(f"{attr.GetPath()} is time-sampled with one value (author a plain value)")
    return errors
