"""The fault-injection catalogue (shared/faults.md section 3): one generated fixture per case.

Each case builds its inputs under a folder and returns the command line, the exit code it must
give and the strings its one-line message must contain (the file, the prim, the fix)."""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from builders import analytic_image, bind_box_to_document, grid_mesh, write_mesh_layer, write_texture

SAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "sample_stages")


@dataclass
class Case:
    id: str
    make: Callable[[str], tuple[list[str], list[str]]]  # folder -> (argv, needles)
    code: int
    previous_output: bool = False  # a good output exists before the failing run
    extra: list[str] = field(default_factory=list)


def _box(folder: str) -> tuple[str, str]:
    src = os.path.join(folder, "in")
    if not os.path.isdir(src):
        shutil.copytree(os.path.join(SAMPLES, "box_to_sphere"), src)
    return os.path.join(src, "box.usda"), os.path.join(src, "sphere.usda")


def _out(folder: str) -> str:
    return os.path.join(folder, "out", "m.usdc")


def _edit(path: str, old: str, new: str, count: int = 1) -> str:
    text = open(path, encoding="utf-8").read()
    assert old in text, (old, path)
    open(path, "w", encoding="utf-8").write(text.replace(old, new, count))
    return path


def _source_case(edit: Callable[[str], None], needles: list[str]):
    def make(folder):
        s, t = _box(folder)
        edit(s)
        return [s, t, "-o", _out(folder)], ["box.usda", *needles]
    return make


def _bytes_case(name: str, data: bytes | Callable[[str], bytes], needles: list[str], as_target: bool = False):
    def make(folder):
        s, t = _box(folder)
        p = os.path.join(folder, "in", name)
        content = data(s) if callable(data) else data
        with open(p, "wb") as f:
            f.write(content)
        args = [s, p] if as_target else [p, t]
        return [*args, "-o", _out(folder)], [name, *needles]
    return make


def _crate(folder_src: str) -> bytes:
    from pxr import Sdf

    layer = Sdf.Layer.FindOrOpen(folder_src)
    tmp = folder_src + ".tmp.usdc"
    layer.Export(tmp)
    data = open(tmp, "rb").read()
    os.remove(tmp)
    return data


def _texture_case(name: str, data: bytes | Callable[[str], None], needles: list[str], code_needles=()):
    """Replace the target's texture (sphere.exr) with ``data`` (bytes, or a writer)."""
    def make(folder):
        s, t = _box(folder)
        p = os.path.join(folder, "in", name)
        if callable(data):
            data(p)
        else:
            with open(p, "wb") as f:
                f.write(data)
        if name != "sphere.exr":
            _edit(t, "@./sphere.exr@", f"@./{name}@")
        return [s, t, "-o", _out(folder)], [name, "</Sphere/Looks/Paint/Texture.inputs:file>", *needles]
    return make


def _mesh_case(mutate: Callable[[dict], None], needles: list[str], prim: str = "</World/Mesh>", ext: str = ".usda"):
    """A small grid pair written in code, with one field of the source broken."""
    def make(folder):
        os.makedirs(folder, exist_ok=True)
        p, c, i, uv = grid_mesh(3, 3)
        tex = write_texture(os.path.join(folder, "t.exr"), analytic_image(16))
        fields = dict(points=p, counts=c, indices=i, uv_values=uv, uv_indices=None, interpolation="vertex", texture=tex)
        mutate(fields)
        a = write_mesh_layer(os.path.join(folder, "a" + ext), fields.pop("points"), fields.pop("counts"), fields.pop("indices"),
                             fields.pop("uv_values"), fields.pop("uv_indices"), fields.pop("interpolation"), fields.pop("texture"),
                             **fields)
        b = write_mesh_layer(os.path.join(folder, "b.usda"), p, c, i, uv, None, "vertex", tex)
        return [a, b, "-o", _out(folder)], ["a" + ext, prim, *needles]
    return make


def _exr_truncated(fraction: float):
    def write(p):
        img = analytic_image(64)
        write_texture(p + ".full.exr", img)
        data = open(p + ".full.exr", "rb").read()
        os.remove(p + ".full.exr")
        open(p, "wb").write(data[: int(len(data) * fraction)])
    return write


def _png_as(p):
    write_texture(p + ".png", analytic_image(16))
    os.replace(p + ".png", p)


def _custom_channels(p):
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(8, 8, 3, "half")
    spec.channelnames = ("diffuse.X", "diffuse.Y2", "Z")
    out = oiio.ImageOutput.create(p)
    out.open(p, spec)
    out.write_image(np.zeros((8, 8, 3), dtype=np.float32))
    out.close()


def _bomb(p):
    """A tiny EXR whose header claims 40000 x 40000 (faults.md T8)."""
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(40000, 40000, 3, "half")
    spec.tile_width = spec.tile_height = 64
    out = oiio.ImageOutput.create(p)
    out.open(p, spec)
    out.close()  # no tiles written: a header with nothing behind it


def _deep(p):
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(4, 4, 1, "float")
    spec.channelnames = ("Z",)
    spec.deep = True
    out = oiio.ImageOutput.create(p)
    out.open(p, spec)
    d = oiio.DeepData()
    d.init(16, 1, ("float",), ("Z",))
    out.write_deep_image(d)
    out.close()


def _same_uvs(f):
    f["uv_values"] = np.zeros_like(f["uv_values"]) + 0.5


#: the topology refusals are --correspondence index's (auto morphs two topologies by their surfaces)
INDEX = ["--correspondence", "index"]


def cases() -> list[Case]:
    c: list[Case] = []
    add = c.append
    # --- USD layers (U) -------------------------------------------------------------------
    add(Case("U1 missing layer", lambda d: ([os.path.join(d, "nope.usda"), _box(d)[1], "-o", _out(d)], ["nope.usda", "does not exist"]), 66))
    add(Case("U3 layer is a directory", lambda d: ([os.path.dirname(_box(d)[0]), _box(d)[1], "-o", _out(d)], ["not a file"]), 66))
    add(Case("U4 text in .usda", _bytes_case("bad.usda", b"hello world\n", ["cannot be opened"]), 65))
    add(Case("U5 PNG bytes in .usdc", _bytes_case("bad.usdc", b"\x89PNG\r\n\x1a\n" + b"\0" * 64, ["PNG image"]), 65))
    add(Case("U5 crate bytes in .usda", _bytes_case("bad.usda", lambda s: _crate(s), ["usdc crate"]), 65))
    add(Case("U6 empty .usda", _bytes_case("empty.usda", b"", ["empty (0 bytes)"]), 65))
    add(Case("U6 empty .usdc", _bytes_case("empty.usdc", b"", ["empty (0 bytes)"]), 65))
    add(Case("U7 usda syntax error", _bytes_case("syntax.usda", b'#usda 1.0\ndef Mesh "M" {\n  int[] faceVertexCounts = [3, 3\n}\n', ["syntax.usda"]), 65))
    add(Case("U8 non-UTF-8 bytes in usda", _bytes_case("latin.usda", b'#usda 1.0\ndef Mesh "M" {\n  string s = "caf\xe9\n}\n', ["cannot be opened"]), 65))
    add(Case("U11 truncated crate 50%", _bytes_case("half.usdc", lambda s: _crate(s)[: len(_crate(s)) // 2], ["cannot be opened"]), 65))
    add(Case("U11 truncated crate 99%", _bytes_case("most.usdc", lambda s: _crate(s)[: len(_crate(s)) * 99 // 100], ["cannot be opened"]), 65))
    add(Case("U11 truncated usda", _bytes_case("cut.usda", lambda s: open(s, "rb").read()[:1500], ["cannot be opened"]), 65))
    add(Case("U13 prim missing", lambda d: ([*_box(d), "-o", _out(d), "--source-prim", "/World/Nope"], ["box.usda", "</World/Nope>", "</Box/Mesh>"]), 66))
    add(Case("U14 relative prim path", lambda d: ([*_box(d), "-o", _out(d), "--source-prim", "World/A"], ["World/A", "/World/Cat"]), 64))
    add(Case("U14 trailing slash", lambda d: ([*_box(d), "-o", _out(d), "--target-prim", "/A/"], ["/A/", "--target-prim"]), 64))
    add(Case("U14 bad characters", lambda d: ([*_box(d), "-o", _out(d), "--source-prim", "bad path!"], ["bad path!"]), 64))
    add(Case("U15 prim has no mesh below", lambda d: ([*_box(d), "-o", _out(d), "--source-prim", "/Box/Looks/Paint"], ["</Box/Looks/Paint>", "no mesh below", "</Box/Mesh>"]), 65))
    add(Case("U15 prim is a Scope", lambda d: ([*_box(d), "-o", _out(d), "--source-prim", "/Box/Looks"], ["</Box/Looks>", "Scope"]), 65))
    add(Case("U15 no mesh at all", _bytes_case("nomesh.usda", b'#usda 1.0\n(\n defaultPrim = "A"\n)\ndef Xform "A" {}\n', ["no Mesh prim"]), 65))
    add(Case("U15 a second mesh with no faces", _mesh_case(lambda f: f.update(extra_meshes=("Hat",)), ["faceVertexCounts"], prim="</World/Hat>"), 65))
    add(Case("U16 no points", _source_case(lambda s: _edit(s, "point3f[] points", "point3f[] unusedPoints"), ["</Box/Mesh>", "points"]), 65))
    add(Case("U18 NaN point", _mesh_case(lambda f: f["points"].__setitem__((5, 0), np.nan), ["point 5 is not finite"], ext=".usdc"), 65))
    add(Case("U18 nan in usda text", _source_case(lambda s: _edit(s, "point3f[] points = [(", "point3f[] points = [(nan, "), ["cannot be opened"]), 65))
    add(Case("U18 inf point", _mesh_case(lambda f: f["points"].__setitem__((2, 1), np.inf), ["point 2 is not finite"], ext=".usdc"), 65))
    add(Case("U19 index out of range", _mesh_case(lambda f: f["indices"].__setitem__(3, 99), ["outside [0, 16)"]), 65))
    add(Case("U19 negative index", _mesh_case(lambda f: f["indices"].__setitem__(0, -1), ["outside [0, 16)"]), 65))
    add(Case("U20 counts do not sum", _mesh_case(lambda f: f.update(counts=np.concatenate([f["counts"], [4]])), ["sum to 40", "36 faceVertexIndices"]), 65))
    add(Case("U21 face of 2 vertices", _mesh_case(lambda f: f.update(counts=np.array([2, 6] + [4] * 7)), ["face 0 with 2 vertices"]), 65))
    add(Case("U24 empty mesh", _mesh_case(lambda f: f.update(points=np.zeros((0, 3)), counts=np.zeros(0, int), indices=np.zeros(0, int), uv_values=np.zeros((0, 2))), ["empty"]), 65))
    add(Case("U25 float counts", _source_case(lambda s: _edit(s, "int[] faceVertexCounts", "float[] faceVertexCounts"), ["faceVertexCounts", "float[]"]), 65))
    add(Case("U25 string points", _source_case(lambda s: _edit(s, "point3f[] points = [", 'string[] points = ["a"]\n        float3[] unused = ['), ["points", "string[]"]), 65))
    add(Case("U26 time-varying topology", _source_case(
        lambda s: _edit(s, "int[] faceVertexCounts = ", "int[] faceVertexCounts.timeSamples = { 1: [3], 2: [3] }\n        int[] faceVertexCountsDefault = "),
        ["</Box/Mesh>", "faceVertexCounts"]), 65))
    add(Case("U29 mesh in an unselected variant", _bytes_case("variant.usda", (
        b'#usda 1.0\n(\n defaultPrim = "A"\n)\ndef Xform "A" (\n variants = { string geo = "none" }\n prepend variantSets = "geo"\n)\n'
        b'{\n variantSet "geo" = {\n "none" {\n }\n "full" {\n def Mesh "Mesh"\n {\n }\n }\n }\n}\n'), ["variant.usda", "no Mesh prim"]), 65))
    add(Case("U29 prim path in an unselected variant", lambda d: (
        _bytes_case("variant2.usda", (
            b'#usda 1.0\n(\n defaultPrim = "A"\n)\ndef Xform "A" (\n variants = { string geo = "none" }\n prepend variantSets = "geo"\n)\n'
            b'{\n variantSet "geo" = {\n "none" {\n }\n "full" {\n def Mesh "Mesh"\n {\n }\n }\n }\n}\n'), [])(d)[0] + ["--source-prim", "/A/Mesh"],
        ["variant2.usda", "</A/Mesh>", "geo = none of"]), 66))
    add(Case("U30 missing reference", _source_case(lambda s: _edit(s, 'def Xform "Box" (', 'def Xform "Box" (\n    references = @./missing.usda@'), ["composition error", "</Box/Mesh>", "missing.usda"]), 65))
    add(Case("U30 missing sublayer", _source_case(lambda s: _edit(s, 'defaultPrim = "Box"', 'defaultPrim = "Box"\n    subLayers = [@./gone.usda@]'), ["composition error", "gone.usda"]), 65))
    add(Case("U30 reference cycle", _source_case(lambda s: _edit(s, 'def Xform "Box" (', 'def Xform "Box" (\n    references = @./box.usda@</Box>'), ["composition error", "</Box/Mesh>"]), 65))
    add(Case("U31 deep nesting", _bytes_case("deep.usda", b'#usda 1.0\ndef Mesh "M" {\n double3 a = ' + b"(" * 100_000 + b"1" + b")" * 100_000 + b"\n}\n",
                                             ["did not finish within 3 s"]), 65, extra=["--read-timeout", "3"]))
    add(Case("U34 point counts differ", _mesh_case(lambda f: f.update(points=np.vstack([f["points"], [[9, 9, 9]]]), uv_values=np.vstack([f["uv_values"], [[0.1, 0.1]]])),
                                                   ["b.usda", "17 points", "16 points"]), 65, extra=INDEX))
    add(Case("U34 indices differ", _mesh_case(lambda f: f.update(indices=np.roll(f["indices"], 1)), ["b.usda", "face 0 is"]), 65,
             extra=INDEX))
    add(Case("metersPerUnit zero", _source_case(lambda s: _edit(s, "metersPerUnit = 1", "metersPerUnit = 0"), ["metersPerUnit 0"]), 65))
    add(Case("upAxis X", _source_case(lambda s: _edit(s, 'upAxis = "Y"', 'upAxis = "X"'), ["upAxis"]), 65))
    # --- UVs (V) ---------------------------------------------------------------------------
    add(Case("V1 no st", _source_case(_rename_st, ["</Box/Mesh>", "no primvars:st", "UVMap, UVMap2", "--uv-primvar"]), 65))
    add(Case("V1 named primvar missing", lambda d: ([*_box(d), "-o", _out(d), "--uv-primvar", "uv2"], ["box.usda", "</Box/Mesh>", "no primvars:uv2"]), 65))
    add(Case("V3 constant UVs", _source_case(lambda s: _edit(s, 'interpolation = "faceVarying"', 'interpolation = "constant"'), ["</Box/Mesh>", "'constant'"]), 65))
    add(Case("V3 uniform UVs", _source_case(lambda s: _edit(s, 'interpolation = "faceVarying"', 'interpolation = "uniform"'), ["</Box/Mesh>", "'uniform'"]), 65))
    add(Case("V4 wrong vertex UV count", _mesh_case(lambda f: f.update(uv_values=f["uv_values"][:5]), ["primvars:st has 5 values, vertex needs 16"]), 65))
    add(Case("V4 wrong index count", _source_case(lambda s: _edit(s, "int[] primvars:st:indices = [", "int[] primvars:st:indices = [0, "), ["</Box/Mesh>", "indices has 181 entries"]), 65))
    add(Case("V5 index out of range", _source_case(_first_index_999, ["</Box/Mesh>", "indices[0] = 999"]), 65))
    add(Case("V7 NaN UV", _mesh_case(lambda f: f["uv_values"].__setitem__((4, 0), np.nan), ["primvars:st value 4 is not finite"]), 65))
    add(Case("V9 collapsed UV map", _mesh_case(_same_uvs, ["no UV area"]), 65))
    # --- textures (T) --------------------------------------------------------------------
    add(Case("T1 texture missing", lambda d: (_rm(os.path.join(_box_dir(d), "sphere.exr"), [*_box(d), "-o", _out(d)]), ["sphere.exr", "</Sphere/Looks/Paint/Texture.inputs:file>", "--target-texture"]), 66))
    add(Case("T1 override missing", lambda d: ([*_box(d), "-o", _out(d), "--source-texture", os.path.join(d, "nope.png")], ["nope.png", "--source-texture"]), 66))
    add(Case("T2 path relative to the wrong folder", _source_case(lambda s: _edit(s, "@./box.png@", "@./textures/box.png@"), ["textures/box.png", "</Box/Looks/Paint/Texture.inputs:file>", "</Box/Mesh>"]), 66))
    add(Case("T3 unsupported format", _texture_case("tex.xyz", b"\x00\x01garbage" * 10, ["EXR, PNG"]), 65))
    add(Case("T4 PNG named .exr", _texture_case("sphere.exr", _png_as, ["its bytes are a PNG image"]), 65))
    add(Case("T5 text named .exr", _texture_case("sphere.exr", b"not an image at all\n", ["cannot be read"]), 65))
    add(Case("T5 empty .exr", _texture_case("sphere.exr", b"", ["empty (0 bytes)"]), 65))
    add(Case("T5 empty .png", _texture_case("blank.png", b"", ["empty (0 bytes)"]), 65))
    add(Case("T6 EXR truncated to 50%", _texture_case("sphere.exr", _exr_truncated(0.5), []), 65))
    add(Case("T6 EXR truncated to 99%", _texture_case("sphere.exr", _exr_truncated(0.99), []), 65))
    add(Case("T6 PNG truncated", _texture_case("cut.png", lambda p: (write_texture(p + ".png", analytic_image(64)), open(p, "wb").write(open(p + ".png", "rb").read()[:300]), os.remove(p + ".png")), []), 65))
    add(Case("T8 decompression bomb", _texture_case("sphere.exr", _bomb, []), 65))
    add(Case("T16 UDIM pattern", _source_case(lambda s: _edit(s, "@./box.png@", "@./box.<UDIM>.png@"), ["box.<UDIM>.png", "does not exist"]), 66))
    add(Case("T18 custom channels only", _texture_case("sphere.exr", _custom_channels, ["diffuse.X", "no R, G, B"]), 65))
    add(Case("T20 deep EXR", _texture_case("sphere.exr", _deep, ["deep image"]), 65))
    # --- outputs (O) ---------------------------------------------------------------------
    add(Case("O2 output folder is a file", lambda d: (_touch(os.path.join(d, "blocker")), [*_box(d), "-o", os.path.join(d, "blocker", "m.usdc")])[1:] + (["blocker"],), 73))
    add(Case("O6 output exists", lambda d: ([*_box(d), "-o", _out(d)], ["m.usdc", "exists", "--force"]), 73, previous_output=True))
    add(Case("O6 texture folder exists", lambda d: (os.makedirs(os.path.join(d, "out", "m_textures"), exist_ok=True), [*_box(d), "-o", _out(d)])[1:] + (["m_textures", "--force"],), 73))
    add(Case("O7 output is the source", lambda d: ([*_box(d), "-o", _box(d)[0], "--force"], ["is the input", "box.usda"]), 73))
    add(Case("O7 output is a symlink to the source", lambda d: (_link(_box(d)[0], os.path.join(d, "alias.usda")), [*_box(d), "-o", os.path.join(d, "alias.usda"), "--force"])[1:] + (["is the input"],), 73))
    add(Case("O7 output is a hard link to the target", lambda d: (_hardlink(_box(d)[1], os.path.join(d, "hl.usda")), [*_box(d), "-o", os.path.join(d, "hl.usda"), "--force"])[1:] + (["is the input"],), 73))
    add(Case("O7 output texture folder holds an input", lambda d: (_put_texture_in_output(d), [*_box(d), "-o", os.path.join(d, "in", "box_sphere.usdc"), "--source-texture", os.path.join(d, "in", "box_sphere_textures", "t.png")])[1:] + (["texture folder"],), 73))
    add(Case("O output extension", lambda d: ([*_box(d), "-o", os.path.join(d, "out", "m.abc")], ["m.abc", ".usdc"]), 73))
    add(Case("O output is a directory", lambda d: (os.makedirs(os.path.join(d, "out", "dir.usdc"), exist_ok=True), [*_box(d), "-o", os.path.join(d, "out", "dir.usdc")])[1:] + (["is a directory"],), 73))
    # --- options (usage) -----------------------------------------------------------------
    add(Case("usage frames reversed", lambda d: ([*_box(d), "-o", _out(d), "--frames", "48:1"], ["START < END"]), 64))
    add(Case("usage blend out of range", lambda d: ([*_box(d), "-o", _out(d), "--uv-blend", "-0.5"], ["[0, 1]"]), 64))
    add(Case("usage fps zero", lambda d: ([*_box(d), "-o", _out(d), "--fps", "0"], ["--fps"]), 64))
    add(Case("usage read timeout zero", lambda d: ([*_box(d), "-o", _out(d), "--read-timeout", "0"], ["--read-timeout"]), 64))
    add(Case("usage negative wait", lambda d: ([*_box(d), "-o", _out(d), "--wait-lock", "-1"], ["--wait-lock"]), 64))
    add(Case("usage texture size huge", lambda d: ([*_box(d), "-o", _out(d), "--texture-size", "100000"], ["--texture-size"]), 64))
    # --- assets as they ship (A, issue 25): variants, MaterialX documents, GeomSubsets ------------
    add(Case("A1 unknown variant", lambda d: ([*_box(d), "-o", _out(d), "--variant", "modelVariant=Fancy"],
                                              ["box.usda", "no variant set 'modelVariant'", "no variant sets"]), 64))
    add(Case("A2 mtlx does not parse", _source_case(lambda s: bind_box_to_document(s, "M_Box", "<materialx version=\"1.39\"><nodegraph name=\"NG\"></materialx>"),
                                                    ["box_look.mtlx", "does not parse at line 1"]), 65))
    add(Case("A3 mtlx lacks the material", _source_case(lambda s: bind_box_to_document(s, "M_Gone", _DOCUMENT),
                                                        ["box_look.mtlx", "has no material 'M_Gone'", "M_Box"]), 65))
    add(Case("A4 subset out of range", _source_case(_subset_out_of_range, ["GeomSubset </Box/Mesh/Bad>", "outside [0, 60)"]), 65))
    add(Case("A5 missing payload", _source_case(lambda s: _edit(s, 'def Xform "Box" (', 'def Xform "Box" (\n    payload = @./gone_payload.usda@'),
                                               ["composition error", "gone_payload.usda"]), 65))
    add(Case("A6 mtlx document missing", _source_case(_bind_missing_document, ["box_look.mtlx", "does not exist", "--source-texture"]), 66))
    return c


def _box_dir(d):
    _box(d)
    return os.path.join(d, "in")


def _rm(path, value):
    os.remove(path)
    return value


def _touch(path):
    open(path, "w").close()


def _link(src, dst):
    os.symlink(src, dst)


def _hardlink(src, dst):
    os.link(src, dst)


def _put_texture_in_output(d):
    _box(d)
    folder = os.path.join(d, "in", "box_sphere_textures")
    os.makedirs(folder, exist_ok=True)
    shutil.copy(os.path.join(d, "in", "box.png"), os.path.join(folder, "t.png"))


_DOCUMENT = """<?xml version="1.0"?>
<materialx version="1.39">
  <standard_surface name="SS" type="surfaceshader">
    <input name="base_color" type="color3" value="0.2, 0.4, 0.6" />
  </standard_surface>
  <surfacematerial name="M_Box" type="material">
    <input name="surfaceshader" type="surfaceshader" nodename="SS" />
  </surfacematerial>
</materialx>
"""


def _bind_missing_document(s):
    """The box bound into a .mtlx document that is not there."""
    bind_box_to_document(s, "M_Box", _DOCUMENT)
    os.remove(os.path.join(os.path.dirname(s), "box_look.mtlx"))


def _subset_out_of_range(s):
    from pxr import Usd, UsdGeom, Vt

    stage = Usd.Stage.Open(s)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Box/Mesh"))
    UsdGeom.Subset.CreateGeomSubset(mesh, "Bad", UsdGeom.Tokens.face, Vt.IntArray([0, 1, 60]), "materialBind")
    stage.GetRootLayer().Save()


def _rename_st(s):
    """No st and two other UV sets (UVMap, UVMap2): which to read is the user's to say (with a
    single one, it is read: issue 25)."""
    _edit(s, "texCoord2f[] primvars:st =", 'texCoord2f[] primvars:UVMap2 = [(0, 0)] (\n            interpolation = "constant"\n'
          '        )\n        texCoord2f[] primvars:UVMap =')
    _edit(s, "int[] primvars:st:indices", "int[] primvars:UVMap:indices")


def _first_index_999(s):
    text = open(s, encoding="utf-8").read()
    head, tail = text.split("int[] primvars:st:indices = [", 1)
    _first, rest = tail.split(",", 1)
    open(s, "w", encoding="utf-8").write(head + "int[] primvars:st:indices = [999," + rest)
