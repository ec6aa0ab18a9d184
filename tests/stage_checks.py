"""Checks every stage the tests write must pass: the USD validators and the MaterialX
standard library (usd-core has no MaterialX plugin, so ND_* ids are checked with materialx)."""

from __future__ import annotations

from pxr import Sdf, Usd, UsdShade, UsdValidation

# UsdShade value types by MaterialX type name
MTLX_TYPES = {
    "vector2": {Sdf.ValueTypeNames.Float2},
    "color3": {Sdf.ValueTypeNames.Color3f},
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
