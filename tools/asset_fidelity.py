"""Does each end of a morph look like its input asset? Measured the way a renderer sees it.

    python tools/asset_fidelity.py OUTPUT.usdc [--samples 20000] [--json FILE]

Reads the output's record (the source and target layers, prims and variant selections), then,
with its own evaluation of the inputs' materials (pxr, OpenImageIO and MaterialX directly, none
of usdmorph's readers): the material a renderer shows on each face (a ``materialBind``
GeomSubset's, else the mesh's; a MaterialX document referenced into USD read with MaterialX),
its diffuse / base colour there (a texture at the face's UVs through UsdTransform2d, with wrap,
scale and bias; a ``UsdPrimvarReader_float3`` primvar; a constant; the shader's default), in
linear light.

- First frame: at ``--samples`` points spread over the source's surface by area, the output's
  colour (its warped source texture at the output's st there) against the source's own.
- Last frame: at the same points of the output's end surface, the output's colour (its warped
  target texture) against the target's own at the target point closest to each.

Printed: PSNR (dB, peak 1) of each end, with the mean absolute error; exit 0 when the first is
at least 35 dB and the last at least 30 dB (issue 25's goals), 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

FIRST_GOAL, LAST_GOAL = 35.0, 30.0


# --- reading an input as a renderer would --------------------------------------------------------

def _srgb_to_linear(x):
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


class Texture:
    """A decoded image (linear) and its lookup: bilinear, st with (0, 0) at the bottom left."""

    def __init__(self, path: str, colour_space: str = "auto"):
        import OpenImageIO as oiio

        buf = oiio.ImageBuf(path)
        px = buf.get_pixels(oiio.FLOAT)
        if px is None or px.size == 0:
            raise RuntimeError(f"cannot read {path}: {buf.geterror()}")
        px = np.asarray(px, dtype=np.float64)
        if px.ndim == 2:
            px = px[..., None]
        fmt = str(buf.spec().format)
        srgb = colour_space.lower() in ("srgb", "srgb_texture") or (colour_space == "auto" and fmt in ("uint8", "uint16"))
        rgb = px[..., :3] if px.shape[2] >= 3 else np.repeat(px[..., :1], 3, axis=2)
        self.rgb = _srgb_to_linear(rgb) if srgb else rgb

    def at(self, st: np.ndarray, wrap=("repeat", "repeat")) -> np.ndarray:
        h, w = self.rgb.shape[:2]
        x = st[:, 0] * w - 0.5
        y = (1.0 - st[:, 1]) * h - 0.5
        x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
        fx, fy = (x - x0)[:, None], (y - y0)[:, None]

        def idx(i, n, mode):
            return np.mod(i, n) if mode == "repeat" else np.clip(i, 0, n - 1)

        xs = [idx(x0, w, wrap[0]), idx(x0 + 1, w, wrap[0])]
        ys = [idx(y0, h, wrap[1]), idx(y0 + 1, h, wrap[1])]
        top = self.rgb[ys[0], xs[0]] * (1 - fx) + self.rgb[ys[0], xs[1]] * fx
        bot = self.rgb[ys[1], xs[0]] * (1 - fx) + self.rgb[ys[1], xs[1]] * fx
        return top * (1 - fy) + bot * fy


_TEXTURES: dict = {}


def _texture(path: str, space: str) -> Texture:
    key = (os.path.realpath(path), space)
    if key not in _TEXTURES:
        _TEXTURES[key] = Texture(path, space)
    return _TEXTURES[key]


def _source(inp):
    from pxr import UsdShade

    sources = inp.GetConnectedSources()[0] if inp else []
    return (UsdShade.Shader(sources[0].source.GetPrim()), str(sources[0].sourceName)) if sources else (None, "")


def _mtlx_colour(document: str, name: str):
    """('texture', path, space) or ('constant', rgb) of a MaterialX document's material."""
    import MaterialX as mx

    doc = mx.createDocument()
    mx.readFromXmlFile(doc, document)
    material = doc.getChild(name)
    shader = material.getInput("surfaceshader").getConnectedNode()
    colour_name, weight_name = {"standard_surface": ("base_color", "base"),
                                "open_pbr_surface": ("base_color", "base_weight")}.get(shader.getCategory(), ("diffuseColor", ""))
    weight = shader.getInput(weight_name).getValue() if weight_name and shader.getInput(weight_name) is not None else 1.0
    inp = shader.getInput(colour_name)
    node = inp.getConnectedNode() if inp is not None else None
    if node is None and inp is not None and inp.getNodeGraphString():
        graph = doc.getNodeGraph(inp.getNodeGraphString())
        node = graph.getOutput(inp.getOutputString()).getConnectedNode()
    if node is None:
        value = inp.getValue() if inp is not None else (0.8, 0.8, 0.8)
        return ("constant", np.asarray(tuple(value), dtype=np.float64) * weight)
    f = node.getInput("file")
    path = os.path.normpath(os.path.join(os.path.dirname(document), f.getActiveFilePrefix() + f.getValueString()))
    return ("texture", path, f.getActiveColorSpace() or "lin_rec709", float(weight))


def _mtlx_document_of(binding_prim):
    """(document, material name) when the prim's binding points into a referenced .mtlx."""
    from pxr import UsdShade

    rel = UsdShade.MaterialBindingAPI(binding_prim).GetDirectBindingRel()
    targets = rel.GetTargets() if rel else []
    if not targets:
        return None
    stage = binding_prim.GetStage()
    for ancestor in targets[0].GetAncestorsRange():
        holder = stage.GetPrimAtPath(ancestor)
        if not holder or ancestor == targets[0]:
            continue
        for spec in holder.GetPrimStack():
            refs = spec.referenceList
            for ref in (*refs.explicitItems, *refs.prependedItems, *refs.appendedItems):
                if ref.assetPath.lower().endswith(".mtlx"):
                    return spec.layer.ComputeAbsolutePath(ref.assetPath), targets[0].MakeRelativePath(ancestor).pathString.split("/")[0]
    return None


class Side:
    """One input asset: its renderable meshes in world space, per face a colour function."""

    def __init__(self, layer: str, prim: str, variants: list[str]):
        from pxr import Usd, UsdGeom, UsdUtils

        quiet = UsdUtils.CoalescingDiagnosticDelegate()  # usd-core cannot compose a .mtlx reference: said
        self.stage = Usd.Stage.Open(layer)  # by the morph's own log; MaterialX reads the document here
        for v in variants:  # in the stage's own session layer: one file may be both inputs
            name, choice = v.split("=", 1)
            for p in Usd.PrimRange(self.stage.GetPseudoRoot()):
                vs = p.GetVariantSets()
                if vs.HasVariantSet(name):
                    with Usd.EditContext(self.stage, self.stage.GetSessionLayer()):
                        vs.GetVariantSet(name).SetVariantSelection(choice)
                    break
        root = self.stage.GetPrimAtPath(prim) if prim and prim != "/" else self.stage.GetPseudoRoot()
        self.root = root
        meshes = [root] if root.IsA(UsdGeom.Mesh) else [
            p for p in Usd.PrimRange(root, Usd.TraverseInstanceProxies()) if p.IsA(UsdGeom.Mesh)
            and UsdGeom.Imageable(p).ComputePurpose() in ("default", "render")
            and UsdGeom.Imageable(p).ComputeVisibility() != "invisible"]
        self.meshes = [self._mesh(p) for p in meshes]
        quiet.TakeUncoalescedDiagnostics()

    def _mesh(self, prim) -> dict:
        from pxr import Usd, UsdGeom, UsdShade

        mesh = UsdGeom.Mesh(prim)
        pts = np.asarray(mesh.GetPointsAttr().Get(), dtype=np.float64)
        xf = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default()))
        counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get(), dtype=np.int64)
        indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get(), dtype=np.int64)
        face_binding = [prim] * len(counts)
        for subset in UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets():
            faces = [int(f) for f in subset.GetIndicesAttr().Get() or []]
            for f in faces:
                if face_binding[f] is prim:
                    face_binding[f] = subset.GetPrim()
        return {"prim": prim, "path": str(prim.GetPath()), "points": pts @ xf[:3, :3] + xf[3, :3], "counts": counts,
                "indices": indices, "starts": np.concatenate([[0], np.cumsum(counts)[:-1]]), "binding": face_binding}

    def colour(self, k: int, faces: np.ndarray, corner: np.ndarray, bary: np.ndarray) -> np.ndarray:
        """(m, 3) linear colour on mesh k at faces ``faces``, in their triangles whose face-vertex
        corners are ``corner`` (m, 3), at ``bary`` (m, 3)."""
        m = self.meshes[k]
        out = np.zeros((len(faces), 3))
        groups: dict = {}
        for i, f in enumerate(faces):
            groups.setdefault(m["binding"][int(f)], []).append(i)
        for binding, rows in groups.items():
            rows = np.asarray(rows)
            out[rows] = self._material_colour(m, binding, corner[rows], bary[rows])
        return out

    def _primvar_at(self, m: dict, name: str, corner: np.ndarray, bary: np.ndarray) -> np.ndarray:
        from pxr import UsdGeom

        pv = UsdGeom.PrimvarsAPI(m["prim"]).GetPrimvar(name)
        values = np.asarray(pv.ComputeFlattened(), dtype=np.float64)
        interp = pv.GetInterpolation()
        if interp == "constant":
            return np.tile(values.reshape(-1, values.shape[-1] if values.ndim > 1 else 3)[0], (len(corner), 1))
        if interp == "uniform":
            face = np.searchsorted(m["starts"], corner[:, 0], side="right") - 1
            return values[face]
        per_corner = values[m["indices"]] if interp in ("vertex", "varying") else values
        return np.einsum("kj,kjc->kc", bary, per_corner[corner])

    def _uv_name(self, m: dict, reader) -> str:
        from pxr import UsdGeom

        if reader is not None and reader.GetInput("varname") and reader.GetInput("varname").Get():
            name = str(reader.GetInput("varname").Get())
            if UsdGeom.PrimvarsAPI(m["prim"]).GetPrimvar(name).HasValue():
                return name
        if UsdGeom.PrimvarsAPI(m["prim"]).GetPrimvar("st").HasValue():
            return "st"
        two = [p.GetPrimvarName() for p in UsdGeom.PrimvarsAPI(m["prim"]).GetPrimvarsWithValues()
               if str(p.GetTypeName()) in ("texCoord2f[]", "float2[]", "texCoord2d[]", "double2[]")]
        return two[0]

    def _material_colour(self, m: dict, binding, corner, bary) -> np.ndarray:
        from pxr import UsdShade

        material = UsdShade.MaterialBindingAPI(binding).ComputeBoundMaterial()[0]
        if not material:
            document = _mtlx_document_of(binding)
            if document is None:
                return np.full((len(corner), 3), 0.18)
            got = _mtlx_colour(*document)
            if got[0] == "constant":
                return np.tile(got[1], (len(corner), 1))
            st = self._primvar_at(m, self._uv_name(m, None), corner, bary)
            space = "srgb" if "srgb" in got[2] else "raw"
            return _texture(got[1], space).at(st) * got[3]
        surface = material.ComputeSurfaceSource()[0]
        if not surface:
            surface = material.ComputeSurfaceSource("mtlx")[0]
        names = ("diffuseColor",) if surface.GetIdAttr().Get() in ("UsdPreviewSurface", "ND_UsdPreviewSurface_surfaceshader") \
            else ("base_color",)
        inp = surface.GetInput(names[0])
        node, _output = _source(inp)
        if node is None:
            value = inp.Get() if inp and inp.GetAttr().HasAuthoredValue() else (0.18, 0.18, 0.18)
            return np.tile(np.asarray(tuple(value), dtype=np.float64), (len(corner), 1))
        kind = node.GetIdAttr().Get()
        if kind in ("UsdPrimvarReader_float3",):
            return self._primvar_at(m, str(node.GetInput("varname").Get()), corner, bary)
        # a texture: its st through the reader and any UsdTransform2d
        st_in = node.GetInput("st") or node.GetInput("texcoord")
        chain, reader = [], None
        src, _ = _source(st_in)
        while src is not None:
            if src.GetIdAttr().Get() == "UsdTransform2d":
                chain.append(src)
                src, _ = _source(src.GetInput("in"))
            else:
                reader = src
                break
        st = self._primvar_at(m, self._uv_name(m, reader), corner, bary)
        for xf in reversed(chain):  # the innermost first
            s = np.asarray(xf.GetInput("scale").Get() if xf.GetInput("scale") else (1, 1), dtype=np.float64)
            r = np.radians(float(xf.GetInput("rotation").Get() if xf.GetInput("rotation") else 0.0))
            t = np.asarray(xf.GetInput("translation").Get() if xf.GetInput("translation") else (0, 0), dtype=np.float64)
            rot = np.array([[np.cos(r), -np.sin(r)], [np.sin(r), np.cos(r)]])
            st = (st * s) @ rot.T + t
        f = node.GetInput("file").Get()
        space = str(node.GetInput("sourceColorSpace").Get()) if node.GetInput("sourceColorSpace") else "auto"
        wrap = tuple(str(node.GetInput(n).Get()) if node.GetInput(n) and node.GetInput(n).Get() else "repeat"
                     for n in ("wrapS", "wrapT"))
        wrap = tuple("clamp" if w == "clamp" else "repeat" for w in wrap)
        rgb = _texture(f.resolvedPath, space).at(st, wrap)
        scale = np.asarray(node.GetInput("scale").Get(), dtype=np.float64)[:3] if node.GetInput("scale") else 1.0
        bias = np.asarray(node.GetInput("bias").Get(), dtype=np.float64)[:3] if node.GetInput("bias") else 0.0
        return rgb * scale + bias


# --- the output ----------------------------------------------------------------------------------

def _output(path: str):
    from pxr import Usd, UsdGeom, UsdShade

    stage = Usd.Stage.Open(path)
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    first = meshes[0]
    record = {n: first.GetAttribute(f"usdmorph:{n}").Get() for n in
              ("source:layer", "source:primPath", "target:layer", "target:primPath", "source:variants", "target:variants")}
    record = {n: getattr(v, "path", v) for n, v in record.items()}  # asset paths as their text
    here = os.path.dirname(os.path.abspath(path))
    material = UsdShade.MaterialBindingAPI(first).ComputeBoundMaterial()[0]

    def image(name):
        shader = UsdShade.Shader(stage.GetPrimAtPath(material.GetPath().AppendChild(name)))
        return os.path.normpath(os.path.join(here, shader.GetInput("file").Get().path))

    return stage, meshes, record, image("mtlx_source_image"), image("mtlx_target_image")


def _below(path: str, root: str) -> str:
    return path[len(root):].lstrip("/") if root not in ("", "/") and path.startswith(root + "/") else path.lstrip("/")


def measure(output: str, samples: int = 20000, seed: int = 0) -> dict:
    from pxr import UsdGeom

    from usdmorph.correspond.surface import Surface  # closest points only: geometry, not materials

    stage, out_meshes, record, src_img, tgt_img = _output(output)
    here = os.path.dirname(os.path.abspath(output))
    src = Side(os.path.join(here, record["source:layer"]), record["source:primPath"], list(record["source:variants"] or []))
    tgt = Side(os.path.join(here, record["target:layer"]), record["target:primPath"], list(record["target:variants"] or []))
    warped = {"source": Texture(src_img, "raw"), "target": Texture(tgt_img, "raw")}
    end = stage.GetEndTimeCode()
    rng = np.random.default_rng(seed)
    # the source's triangles (fan), area-weighted, each with its output mesh
    tri_mesh, tri_face, tri_corner, areas = [], [], [], []
    for k, m in enumerate(src.meshes):
        for f, (s, c) in enumerate(zip(m["starts"], m["counts"])):
            for j in range(1, c - 1):
                tri_mesh.append(k)
                tri_face.append(f)
                tri_corner.append((s, s + j, s + j + 1))
        p = m["points"][m["indices"][np.asarray(tri_corner[len(areas):])]]
        areas += list(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1))
    tri_mesh, tri_face, tri_corner, areas = map(np.asarray, (tri_mesh, tri_face, tri_corner, areas))
    pick = rng.choice(len(areas), size=samples, p=areas / areas.sum())
    bary = rng.dirichlet((1.0, 1.0, 1.0), samples)
    first_got, first_want, last_got, last_want = [], [], [], []
    t_tris, t_mesh, t_face, t_corner = [], [], [], []
    base = 0
    for k, m in enumerate(tgt.meshes):
        for f, (s, c) in enumerate(zip(m["starts"], m["counts"])):
            for j in range(1, c - 1):
                t_tris.append(m["indices"][[s, s + j, s + j + 1]] + base)
                t_mesh.append(k)
                t_face.append(f)
                t_corner.append((s, s + j, s + j + 1))
        base += len(m["points"])
    t_mesh, t_face, t_corner = map(np.asarray, (t_mesh, t_face, t_corner))
    t_surface = Surface(np.concatenate([m["points"] for m in tgt.meshes]), np.asarray(t_tris))
    out_by_name = {_below(str(p.GetPath()), str(stage.GetDefaultPrim().GetPath())): p for p in out_meshes}
    for k, m in enumerate(src.meshes):
        name = _below(m["path"], str(src.root.GetPath())) or m["prim"].GetName()
        out_prim = out_by_name.get(name) or (out_meshes[0] if len(out_meshes) == 1 else None)
        if out_prim is None:
            raise SystemExit(f"no output mesh for the source's {m['path']} (output meshes: {', '.join(out_by_name)})")
        rows = np.nonzero(tri_mesh[pick] == k)[0]
        if not len(rows):
            continue
        tris = pick[rows]
        corner, b = tri_corner[tris], bary[rows]
        first_want.append(src.colour(k, tri_face[tris], corner, b))
        pv = UsdGeom.PrimvarsAPI(out_prim).GetPrimvar("st")
        st_corner = np.asarray(pv.ComputeFlattened(), dtype=np.float64)
        if pv.GetInterpolation() != "faceVarying":
            st_corner = st_corner[np.asarray(UsdGeom.Mesh(out_prim).GetFaceVertexIndicesAttr().Get())]
        st = np.einsum("kj,kjc->kc", b, st_corner[corner])
        first_got.append(warped["source"].at(st, ("clamp", "clamp")))
        last_got.append(warped["target"].at(st, ("clamp", "clamp")))
        end_pts = np.asarray(UsdGeom.Mesh(out_prim).GetPointsAttr().Get(end), dtype=np.float64)
        xf = np.array(UsdGeom.Xformable(out_prim).ComputeLocalToWorldTransform(end))
        end_pts = end_pts @ xf[:3, :3] + xf[3, :3]
        idx = np.asarray(UsdGeom.Mesh(out_prim).GetFaceVertexIndicesAttr().Get())
        hit = t_surface.closest(np.einsum("kj,kjc->kc", b, end_pts[idx[corner]]))
        colours = np.zeros((len(b), 3))
        for tk in np.unique(t_mesh[hit.tri]):
            mine = t_mesh[hit.tri] == tk
            tri = hit.tri[mine]
            colours[mine] = tgt.colour(int(tk), t_face[tri], t_corner[tri], np.asarray(hit.bary)[mine])
        last_want.append(colours)

    def figures(got, want):
        got, want = np.concatenate(got), np.concatenate(want)
        mse = float(np.mean((got - want) ** 2))
        worst = np.abs(got - want).max(axis=1)
        return {"psnr_db": round(float("inf") if mse == 0 else 10 * np.log10(1.0 / mse), 2),
                "mean_abs": round(float(np.abs(got - want).mean()), 5),
                "share_off_by_0.05": round(float((worst > 0.05).mean()), 5), "p99_abs": round(float(np.quantile(worst, 0.99)), 4)}

    return {"output": output, "samples": samples, "first_frame": figures(first_got, first_want),
            "last_frame": figures(last_got, last_want), "goals_db": [FIRST_GOAL, LAST_GOAL]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output")
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    result = measure(args.output, args.samples)
    result["ok"] = bool(result["first_frame"]["psnr_db"] >= FIRST_GOAL and result["last_frame"]["psnr_db"] >= LAST_GOAL)
    print(json.dumps(result, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
