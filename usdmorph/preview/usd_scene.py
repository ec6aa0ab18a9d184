"""What ``usdmorph preview`` renders (``preview/render.py``), read from a morph stage the way a renderer reads it: the
mesh's points at each time, its st, and the MaterialX surface's diffuse colour: the two image
nodes (or their UDIM tiles) the mix reads and the mix weight at that time. Runs in a child
process (``runtime/isolate.py``), since the stage is a file a user names."""

from __future__ import annotations

import os

import numpy as np
from pxr import Usd, UsdGeom, UsdShade

from ..errors import InputError, InputNotFoundError, quote_path


def _source(inp):
    sources = inp.GetConnectedSources()[0] if inp else []
    return (UsdShade.Shader(sources[0].source.GetPrim()), sources[0]) if sources else (None, None)


def _images(node) -> list[tuple[int, str, str]]:
    """(UDIM tile or 0, resolved file, colorSpace) of every image an input sums (one without
    UDIM tiles); [] when the network is not usdmorph's."""
    if node is None:
        return []
    sid = node.GetIdAttr().Get() or ""
    if sid.startswith("ND_add_"):
        return _images(_source(node.GetInput("in1"))[0]) + _images(_source(node.GetInput("in2"))[0])
    if not sid.startswith("ND_image_"):
        return []
    attr = node.GetInput("file").GetAttr()
    asset = attr.Get()
    tile = 0
    shift, _ = _source(node.GetInput("texcoord"))
    if shift is not None and shift.GetIdAttr().Get() == "ND_subtract_vector2":
        u, v = shift.GetInput("in2").Get()
        tile = 1001 + int(u) + 10 * int(v)
    return [(tile, asset.resolvedPath or asset.path, attr.GetColorSpace() or "")]


def _weight(mix, material, time: float) -> float:  # noqa: ARG001 - read like the other inputs
    inp = mix.GetInput("mix")
    connected = inp.GetConnectedSources()[0]
    if connected:  # the morph_mix material input
        attr = connected[0].source.GetPrim().GetAttribute("inputs:" + str(connected[0].sourceName))
        return float(attr.Get(time))
    return float(inp.GetAttr().Get(time))


def read_scene(stage_path: str, fractions: list[float]) -> dict:
    """Everything to render ``stage_path`` at ``fractions`` of its frame range."""
    if not os.path.isfile(stage_path):
        raise InputNotFoundError(f"stage {quote_path(stage_path)} does not exist; check the path.")
    stage = Usd.Stage.Open(stage_path)
    if stage is None:
        raise InputError(f"cannot open {quote_path(stage_path)} as a USD stage; give a stage written by usdmorph morph.")
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    morphs = [p for p in meshes if "TextureMorphAPI" in p.GetAppliedSchemas()] or meshes
    if not morphs:
        raise InputError(f"{quote_path(stage_path)} holds no mesh; give a stage written by usdmorph morph.")
    if len(morphs) > 1:  # a whole asset's meshes: one surface, one material
        return _joined([read_scene_mesh(stage, stage_path, p, fractions) for p in morphs])
    return read_scene_mesh(stage, stage_path, morphs[0], fractions)


def _joined(scenes: list[dict]) -> dict:
    """Several meshes of one morph (a whole asset's) as one: faces after faces, st per corner."""
    first = scenes[0]
    counts, indices, st, offset = [], [], [], 0
    for sc in scenes:
        counts.append(sc["counts"])
        indices.append(sc["indices"] + offset)
        st.append(sc["st"] if sc["st_interpolation"] == "faceVarying" else sc["st"][sc["indices"]])
        offset += len(sc["frames"][0]["points"])
    frames = [dict(f, points=np.concatenate([sc["frames"][k]["points"] for sc in scenes]))
              for k, f in enumerate(first["frames"])]
    return dict(first, prim=f"{first['prim']} and {len(scenes) - 1} more meshes", counts=np.concatenate(counts),
                indices=np.concatenate(indices), st=np.concatenate(st), st_interpolation="faceVarying", frames=frames)


def read_scene_mesh(stage, stage_path: str, prim, fractions: list[float]) -> dict:
    """``read_scene`` for one mesh ``prim`` of the stage (its points in world space)."""
    where = f"<{prim.GetPath()}> in {quote_path(stage_path)}"
    mesh = UsdGeom.Mesh(prim)
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get(), dtype=np.int64)
    indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get(), dtype=np.int64)
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("st")
    material = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]
    surface = material.ComputeSurfaceSource("mtlx")[0] if material else None
    mix, _ = _source(surface.GetInput("diffuseColor")) if surface else (None, None)
    alpha = False
    if mix is not None and mix.GetIdAttr().Get() == "ND_convert_color4_color3":
        mix, _ = _source(mix.GetInput("in"))
        alpha = True
    if not pv or mix is None or not (mix.GetIdAttr().Get() or "").startswith("ND_mix_"):
        raise InputError(f"mesh {where} has no st primvar or no MaterialX mix feeding its diffuse colour; "
                         "give a stage written by usdmorph morph.")
    st = np.asarray(pv.ComputeFlattened(), dtype=np.float64)
    images = {side: _images(_source(mix.GetInput(side))[0]) for side in ("bg", "fg")}
    if not images["bg"] or not images["fg"]:
        raise InputError(f"the mix of mesh {where} is not fed by MaterialX images; give a stage written by usdmorph morph.")
    start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
    frames = []
    for f in fractions:
        t = start + f * (end - start)
        xf = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(t), dtype=np.float64)
        points = np.asarray(mesh.GetPointsAttr().Get(t), dtype=np.float64) @ xf[:3, :3] + xf[3, :3]
        frames.append({"fraction": float(f), "time": float(t), "points": points,
                       "weight": _weight(mix, material, t)})
    return {
        "prim": str(prim.GetPath()), "counts": counts, "indices": indices, "st": st,
        "st_interpolation": pv.GetInterpolation(), "orientation": mesh.GetOrientationAttr().Get(),
        "up_axis": UsdGeom.GetStageUpAxis(stage), "frames": frames, "alpha": alpha,
        "source_images": images["bg"], "target_images": images["fg"],
    }
