"""pxr boundary in: both inputs read into numpy (``model.MeshData``): points at the read
time, topology, the UV primvar, the colour texture and the material's other inputs, and the
target put into the source's frame (upAxis, metersPerUnit).

``read_inputs`` is what the reader's child process runs (``runtime/isolate.py``).
"""

from __future__ import annotations

import dataclasses
import os
import re

import numpy as np
from pxr import Sdf, Tf, Usd, UsdGeom, UsdShade

from ..errors import InputError, exception_text, library_text, quote_path
from ..mesh import check_mesh, convert_frame
from ..model import FaceSubset, Look, MeshData, Part, TextureRef, UVSet
from .usd_material import find_texture, mtlx_binding, read_material_inputs, texture_uv_set
from .usd_stage import check_composition, find_meshes, open_stage, start_usd, variant_selections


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


#: the primvar types a UV set is written with
UV_TYPES = (Sdf.ValueTypeNames.TexCoord2fArray, Sdf.ValueTypeNames.Float2Array, Sdf.ValueTypeNames.TexCoord2dArray,
            Sdf.ValueTypeNames.Double2Array, Sdf.ValueTypeNames.TexCoord2hArray, Sdf.ValueTypeNames.Half2Array)

#: the UV primvar's name when the command line names none (``--uv-primvar``'s default)
DEFAULT_UV = "st"


def _read_uv(prim: Usd.Prim, name: str, time: Usd.TimeCode, face_indices: np.ndarray, n_points: int, where: str,
             notes: list[str] | None = None) -> UVSet:
    api = UsdGeom.PrimvarsAPI(prim)
    pv = api.GetPrimvar(name)
    if not pv or not pv.HasValue():
        others = [p.GetPrimvarName() for p in api.GetPrimvarsWithValues() if p.GetTypeName() in UV_TYPES]
        if name == DEFAULT_UV and len(others) == 1:  # no st, one UV set (Maya's map1): that one
            if notes is not None:
                notes.append(f"mesh {where} has no primvars:st; its only UV set, primvars:{others[0]}, is read instead")
            return _read_uv(prim, others[0], time, face_indices, n_points, where)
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


def read_inputs(source: str, target: str, source_prim: str | None, target_prim: str | None,
                time: float | None, uv_primvar: str, source_texture: str | None, target_texture: str | None,
                source_colorspace: str | None, target_colorspace: str | None,
                scratch: str | None, source_variants: tuple = (), target_variants: tuple = ()
                ) -> tuple[MeshData, MeshData, list[str]]:
    """Open both layers (each under its variant selections: one file read twice under two
    selections is two stages), pick and check both meshes, and put the target into the source's
    frame.

    Runs in a child process (see ``runtime/isolate.py``): only numpy data and notes come back."""
    notes: list[str] = []
    stages: dict[tuple, Usd.Stage] = {}
    meshes = []
    for role, path, prim_path, texture, space, variants in (
            ("source", source, source_prim, source_texture, source_colorspace, tuple(source_variants)),
            ("target", target, target_prim, target_texture, target_colorspace, tuple(target_variants))):
        key = (os.path.realpath(path), variants)
        try:
            if key not in stages:
                stages[key] = open_stage(path, role, notes, variants)
            stage = stages[key]
            prims = find_meshes(stage, path, prim_path, role, notes)
            parts = []
            for prim in prims:
                check_composition(stage, path, prim)
                parts.append(read_mesh(stage, path, prim, role, time=time, uv_primvar=uv_primvar,
                                       texture_override=texture, texture_color_space=space, scratch=scratch,
                                       notes=notes))
            mesh = parts[0] if len(parts) == 1 else combine_parts(parts, _read_root(stage, prim_path))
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
    notes = _coalesced(notes)
    converted, note = convert_frame(tgt.points, tgt.up_axis, tgt.meters_per_unit, src.up_axis, src.meters_per_unit)
    tgt = dataclasses.replace(tgt, points=converted, conversion=note)
    return src, tgt, notes


_ONLY_UV_SET = re.compile(r"^mesh (?P<layer>'.*') (?P<prim><[^>]*>) has no primvars:st; its only UV set, "
                          r"primvars:(?P<name>\S+), is read instead$")


def _coalesced(notes: list[str]) -> list[str]:
    """The notes with one line for all the meshes of a layer read through the same only UV set
    (a car kit's five meshes and their ``map1``), where there would be one line each."""
    groups: dict = {}
    for k, note in enumerate(notes):
        m = _ONLY_UV_SET.match(note)
        if m:
            groups.setdefault((m["layer"], m["name"]), []).append((k, m["prim"]))
    drop, first = set(), {}
    for (layer, name), found in groups.items():
        if len(found) > 1:
            drop |= {k for k, _p in found[1:]}
            distinct = list(dict.fromkeys(p for _k, p in found))  # one layer as both inputs: each mesh once
            prims = ", ".join(distinct[:6]) + (" ..." if len(distinct) > 6 else "")
            first[found[0][0]] = (f"{len(distinct)} meshes of {layer} have no primvars:st; each one's only UV set, "
                                  f"primvars:{name}, is read instead: {prims}")
    return [first.get(k, note) for k, note in enumerate(notes) if k not in drop]


def _read_root(stage: Usd.Stage, prim_path: str | None) -> str:
    """The prim the side's meshes were found under: the one named, else the default prim, else
    the pseudo-root (its parts are named by their paths below it)."""
    if prim_path:
        return prim_path
    default = stage.GetDefaultPrim()
    return str(default.GetPath()) if default else "/"


def _reversal(face_counts: np.ndarray) -> np.ndarray:
    """(c,) the corner order that reverses every face's winding, keeping its first corner."""
    starts = np.repeat(np.concatenate([[0], np.cumsum(face_counts)[:-1]]), face_counts)
    within = np.arange(int(face_counts.sum())) - starts
    counts = np.repeat(face_counts, face_counts)
    return starts + np.where(within == 0, 0, counts - within)


def _look_key(look: Look) -> tuple:
    """What a look shows, whoever binds it: its textures' files and settings and its inputs'
    values (two wheels' copies of one material are one look), not where they were found."""
    def plain(ref):
        return dataclasses.replace(ref, origin="", identifier="") if ref is not None else None

    return plain(look.texture), tuple(dataclasses.replace(m, texture=plain(m.texture)) for m in look.material)


def combine_parts(meshes: list[MeshData], root: str) -> MeshData:
    """The meshes of one side (each in world space) as one surface: points, faces and UVs one
    after another (a part's faces are turned to the first part's orientation where theirs
    differs), every part's looks with their faces counted on the whole, and ``parts`` saying
    where each mesh lies in it. Looks that are the same material collapse into one; one look
    left is the side's texture and material, as for one mesh."""
    first = meshes[0]
    points, counts, indices, uv_values, uv_index, looks, parts = [], [], [], [], [], [], []
    p0 = f0 = c0 = v0 = 0
    for mesh in meshes:
        n, nf, nc = len(mesh.points), len(mesh.face_counts), len(mesh.face_indices)
        face_indices, corner_index = mesh.face_indices, mesh.uv.corner_index
        turned = mesh.orientation != first.orientation
        if turned:
            order = _reversal(mesh.face_counts)
            face_indices, corner_index = face_indices[order], corner_index[order]
        points.append(mesh.points)
        counts.append(mesh.face_counts)
        indices.append(face_indices + p0)
        uv_values.append(mesh.uv.values)
        uv_index.append(corner_index + v0)
        own = mesh.looks or (Look(faces=np.arange(nf, dtype=np.int64), texture=mesh.texture, material=mesh.material,
                                  binding=f"<{mesh.prim_path}>"),)
        looks += [dataclasses.replace(look, faces=look.faces + f0) for look in own]
        name = mesh.prim_path[len(root):].lstrip("/") if mesh.prim_path.startswith(root.rstrip("/") + "/") else mesh.prim_path.lstrip("/")
        parts.append(Part(name=name, prim_path=mesh.prim_path, points=(p0, p0 + n), faces=(f0, f0 + nf),
                          corners=(c0, c0 + nc), subdivision_scheme=mesh.subdivision_scheme, subsets=mesh.subsets,
                          reversed=turned))
        p0, f0, c0, v0 = p0 + n, f0 + nf, c0 + nc, v0 + len(mesh.uv.values)
    merged: dict = {}
    for look in looks:  # one look per material: the same texture and inputs wherever it is bound
        key = _look_key(look)
        merged[key] = merged[key] + [look] if key in merged else [look]
    looks = [dataclasses.replace(group[0], faces=np.sort(np.concatenate([g.faces for g in group])),
                                 binding=", ".join(dict.fromkeys(g.binding for g in group)))
             for group in merged.values()]
    interpolation = first.uv.interpolation if all(m.uv.interpolation == first.uv.interpolation for m in meshes) \
        else "faceVarying"
    uv = UVSet(name=first.uv.name, values=np.concatenate(uv_values), corner_index=np.concatenate(uv_index),
               interpolation=interpolation)
    return dataclasses.replace(
        first, prim_path=root, points=np.concatenate(points), face_counts=np.concatenate(counts),
        face_indices=np.concatenate(indices), uv=uv, texture=looks[0].texture,
        material=looks[0].material if len(looks) == 1 else (), transform=(), subsets=(),
        looks=tuple(looks) if len(looks) > 1 else (), parts=tuple(parts))


def _world_transform(prim: Usd.Prim, tc: Usd.TimeCode) -> tuple[np.ndarray, str]:
    """The prim's local-to-world transform (4x4, points as rows: p' = p M) at ``tc``. At the
    default time, a transform that only has time samples (an animated parent) has no value, so
    it is read at its first time sample instead, and the text says so."""
    xf = UsdGeom.Xformable(prim)
    varying = []
    p = prim
    while p and not p.IsPseudoRoot():
        if p.IsA(UsdGeom.Xformable):
            able = UsdGeom.Xformable(p)
            for op in able.GetOrderedXformOps():
                if op.GetNumTimeSamples() and op.GetAttr().Get(Usd.TimeCode.Default()) is None:
                    varying += list(op.GetTimeSamples())
        p = p.GetParent()
    if tc.IsDefault() and varying:
        first = min(varying)
        return np.array(xf.ComputeLocalToWorldTransform(Usd.TimeCode(first)), dtype=np.float64), f"{first:g} (first time sample)"
    when = "default" if tc.IsDefault() else f"{tc.GetValue():g}"
    return np.array(xf.ComputeLocalToWorldTransform(tc), dtype=np.float64), when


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
    if uv_primvar == DEFAULT_UV:  # no --uv-primvar: the set the material's texture reads, where the mesh has it
        named = texture_uv_set(prim)
        if named and named != DEFAULT_UV and UsdGeom.PrimvarsAPI(prim).GetPrimvar(named).HasValue():
            uv_primvar = named
            if notes is not None:
                notes.append(f"mesh {where}: its material's texture reads primvars:{named}, which is read as its UVs")
    uv = _read_uv(prim, uv_primvar, tc, indices, len(points), where, notes)
    matrix, transform_time = _world_transform(prim, tc)
    transform: tuple = ()
    orientation = str(mesh.GetOrientationAttr().Get() or "rightHanded")
    if not np.allclose(matrix, np.eye(4), rtol=0.0, atol=1e-12):
        if not np.all(np.isfinite(matrix)) or abs(np.linalg.det(matrix[:3, :3])) < 1e-30:
            raise InputError(f"mesh {where} has a transform that is not invertible (scale 0, or not finite) at "
                             f"{transform_time}; fix its xformOps.")
        points = points @ matrix[:3, :3] + matrix[3, :3]
        transform = tuple(tuple(float(v) for v in row) for row in matrix)
        if np.linalg.det(matrix[:3, :3]) < 0:  # a mirroring transform turns the faces inside out
            orientation = "leftHanded" if orientation == "rightHanded" else "rightHanded"
            if notes is not None:
                notes.append(f"mesh {where} is mirrored by its transform: its points are baked into world space "
                             f"with orientation {orientation}, so its faces still face out")
    skinned = [name for name in ("skel:skeleton", "skel:blendShapes", "skel:blendShapeTargets", "primvars:skel:jointIndices")
               if prim.HasProperty(name)]
    if skinned and notes is not None:  # kept, not refused: the rest pose is a fine end of a morph
        notes.append(f"mesh {where} is bound to UsdSkel ({', '.join(skinned)}): it is read as its own points at "
                     f"{time_text}, its skinning and blend shapes are not evaluated or carried into the morph")
    subsets = _read_subsets(mesh, tc, len(counts), where)
    looks: tuple = ()
    if texture_override:
        material = read_material_inputs(prim, where, role, scratch, notes)
        texture = TextureRef(resolved=texture_override, authored=texture_override, origin=f"--{role}-texture",
                             color_space=texture_color_space or "auto")
    else:
        looks = _read_looks(prim, path, where, role, scratch, (uv.corners(), counts, tc), len(counts), notes)
        if texture_color_space:
            looks = tuple(dataclasses.replace(look, texture=dataclasses.replace(look.texture, color_space=texture_color_space))
                          for look in looks)
        texture, material = looks[0].texture, looks[0].material
        if len(looks) == 1:
            looks = ()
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
        orientation=orientation,
        subdivision_scheme=str(mesh.GetSubdivisionSchemeAttr().Get() or "catmullClark"),
        uv=uv,
        texture=texture,
        up_axis=up_axis,
        meters_per_unit=meters_per_unit,
        time=time_text,
        material=material,
        transform=transform,
        transform_time=transform_time,
        variants=variant_selections(prim),
        subsets=subsets,
        looks=looks,
    )


#: the colour of faces no material is bound to: UsdPreviewSurface's diffuseColor default, as
#: renderers draw them
UNBOUND_COLOUR = (0.18, 0.18, 0.18)


def _read_looks(prim: Usd.Prim, path: str, where: str, role: str, scratch: str | None, bake, face_count: int,
                notes: list[str] | None) -> tuple[Look, ...]:
    """What every face of the mesh wears: each ``materialBind`` GeomSubset's bound material on
    its faces (a face in two such subsets takes the first), the mesh's own on the faces no
    subset binds; one look when all are one material. Faces with no material at all take
    UsdPreviewSurface's default colour, as renderers draw them (a note says so); a mesh with no
    material anywhere is refused as before (``find_texture``'s message)."""
    api = UsdShade.MaterialBindingAPI(prim)
    taken = np.zeros(face_count, dtype=bool)
    found = []  # (material key, binding prim, faces)
    for subset in api.GetMaterialBindSubsets():
        sprim = subset.GetPrim()
        material, _ = UsdShade.MaterialBindingAPI(sprim).ComputeBoundMaterial()
        document = mtlx_binding(sprim)
        if not material and document is None:
            continue
        faces = np.unique(np.asarray(subset.GetIndicesAttr().Get(bake[2]) or [], dtype=np.int64))
        faces = faces[(faces >= 0) & (faces < face_count)]  # out of range: refused by _read_subsets
        faces = faces[~taken[faces]]
        taken[faces] = True
        if len(faces):
            key = str(material.GetPath()) if material else f"{document[0]}:{document[1]}"
            found.append((key, sprim, faces))
    own_material = api.ComputeBoundMaterial()[0]
    own = str(own_material.GetPath()) if own_material else (
        ":".join(mtlx_binding(prim)) if mtlx_binding(prim) else None)
    rest = np.nonzero(~taken)[0]
    if not found or (own is not None and {k for k, _p, _f in found} == {own}):
        texture = find_texture(prim, where, role, scratch, bake=bake)
        return (Look(faces=np.arange(face_count, dtype=np.int64), texture=texture,
                     material=read_material_inputs(prim, where, role, scratch, notes), binding=own or ""),)
    groups: dict = {}
    for key, sprim, faces in found:
        groups.setdefault(key, []).append((sprim, faces))
    looks = []
    for key, members in groups.items():
        sprim = members[0][0]
        at = f"{quote_path(path)} <{sprim.GetPath()}>"
        looks.append(Look(faces=np.sort(np.concatenate([f for _p, f in members])),
                          texture=find_texture(prim, at, role, scratch, bake=bake, binding=sprim),
                          material=read_material_inputs(prim, at, role, scratch, notes, binding=sprim),
                          binding=f"{key} (GeomSubset {', '.join(p.GetName() for p, _f in members)})"))
    if len(rest):
        if own is not None:
            looks.append(Look(faces=rest, texture=find_texture(prim, where, role, scratch, bake=bake),
                              material=read_material_inputs(prim, where, role, scratch, notes), binding=own))
        elif scratch:
            from .image_bake import bake_constant

            baked = bake_constant(UNBOUND_COLOUR, os.path.join(scratch, f"baked-{role}"), "unbound.exr")
            looks.append(Look(faces=rest, texture=TextureRef(resolved=baked, authored="", color_space="raw",
                                                             origin=f"no material bound to {len(rest)} faces of mesh {where} "
                                                                    "(UsdPreviewSurface's default colour, baked)",
                                                             identifier=path),
                              binding="(no material)"))
            if notes is not None:
                notes.append(f"mesh {where}: {len(rest)} of its {face_count} faces have no material bound (neither the "
                             "mesh nor a GeomSubset binds one); they take UsdPreviewSurface's default colour 0.18")
    if len(looks) == 1:
        return (dataclasses.replace(looks[0], faces=np.arange(face_count, dtype=np.int64)),)
    return tuple(looks)


def _read_subsets(mesh: UsdGeom.Mesh, tc: Usd.TimeCode, face_count: int, where: str) -> tuple[FaceSubset, ...]:
    """The mesh's face GeomSubsets (names, families, faces), each checked: indices inside
    [0, faces). Subsets of points or edges are not carried (the output is faces)."""
    out = []
    for subset in UsdGeom.Subset.GetAllGeomSubsets(mesh):
        if subset.GetElementTypeAttr().Get() != UsdGeom.Tokens.face:
            continue
        path = subset.GetPrim().GetPath()
        raw = subset.GetIndicesAttr().Get(tc)
        faces = np.asarray(raw if raw is not None else [], dtype=np.int64)
        bad = faces[(faces < 0) | (faces >= face_count)]
        if len(bad):
            raise InputError(f"GeomSubset <{path}> of mesh {where} lists face {int(bad[0])}, outside [0, {face_count}) "
                             f"({len(bad)} such); fix its indices.")
        family = str(subset.GetFamilyNameAttr().Get() or "")
        family_type = str(UsdGeom.Subset.GetFamilyType(mesh, family)) if family else "unrestricted"
        out.append(FaceSubset(name=path.name, family=family, faces=np.unique(faces), family_type=family_type))
    return tuple(out)


def before_job() -> None:
    """In the reader child, before its memory cap (``runtime.isolate``): start USD."""
    start_usd()
