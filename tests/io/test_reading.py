"""Reading inputs: prim choice, time, frames and units, polygons, UV layouts, textures."""

import os
import zipfile

import numpy as np
import pytest
from builders import analytic, analytic_image, disc_mesh_pair, grid_mesh, similarity, write_mesh_layer, write_texture
from conftest import SAMPLES
from fidelity import bilinear, interior_points, psnr
from pxr import Sdf, Usd, UsdGeom, UsdUtils

import usdmorph
from usdmorph import channels
from usdmorph.read import image_read, usd_mesh, usd_stage
from usdmorph.warp.gutter import unpremultiply


class _Mesh:
    """A mesh schema object that keeps its stage alive (faults.md R9)."""

    def __init__(self, path):
        self.stage = Usd.Stage.Open(path)
        self.mesh = UsdGeom.Mesh(next(p for p in self.stage.Traverse() if p.IsA(UsdGeom.Mesh)))

    def __getattr__(self, name):
        return getattr(self.mesh, name)


def _mesh_points(path):
    return _Mesh(path)


def _points(path, time=None):
    holder = _Mesh(path)
    attr = holder.mesh.GetPointsAttr()
    return np.asarray(attr.Get() if time is None else attr.Get(time))


@pytest.mark.parametrize("up,mpu", [("Z", 1.0), ("Y", 0.01), ("Z", 0.01)])
def test_target_points_are_converted_into_the_source_frame(tmp_path, up, mpu):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 0, 90, tgt_up=up, tgt_mpu=mpu)
    _s2, t_same, *_ = disc_mesh_pair(str(tmp_path / "ref"), 0, 90)
    result = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    expected = _points(t_same)
    got = _points(str(tmp_path / "m.usdc"), 48)
    assert np.allclose(got, expected, atol=1e-5)
    assert result.report["target"]["frame_conversion"] != "none"


def test_y_up_target_into_z_up_source(tmp_path):
    p, c, i, uv = grid_mesh(2, 2)
    p = p + np.array([0.0, 0.0, 0.25]) * p[:, :1]
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    zsrc = np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)
    a = write_mesh_layer(str(tmp_path / "a.usda"), zsrc, c, i, uv, None, "vertex", tex, up_axis="Z")
    b = write_mesh_layer(str(tmp_path / "b.usda"), p, c, i, uv, None, "vertex", tex, up_axis="Y")
    usdmorph.morph(a, b, str(tmp_path / "m.usda"))
    got = _points(str(tmp_path / "m.usda"), 48)
    assert np.allclose(got, zsrc, atol=1e-6)  # the same shape: nothing tips over


def test_points_at_time(tmp_path):
    p, c, i, uv = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    samples = {5.0: p, 10.0: p * 2.0}
    a = write_mesh_layer(str(tmp_path / "a.usda"), None, c, i, uv, None, "vertex", tex, time_samples=samples)
    b = write_mesh_layer(str(tmp_path / "b.usda"), p * 3.0, c, i, uv, None, "vertex", tex)
    r = usdmorph.morph(a, b, str(tmp_path / "first.usda"))
    assert r.report["source"]["time"].startswith("5")  # no default value: the first sample
    assert np.allclose(_points(str(tmp_path / "first.usda"), 1), p)
    r = usdmorph.morph(a, b, str(tmp_path / "at10.usda"), time=10.0)
    assert np.allclose(_points(str(tmp_path / "at10.usda"), 1), p * 2.0)


def test_quads_and_ngons_keep_their_authored_topology(tmp_path):
    # a pentagon and a triangle sharing the edge 0-4
    p = np.array([[0, 0, 0], [1, 0, 0], [1.5, 0.5, 0], [1, 1, 0], [0, 1, 0], [-0.5, 0.5, 0]], float)
    c = np.array([5, 3])
    i = np.array([0, 1, 2, 3, 4, 0, 4, 5])
    uv = (p[:, :2] + 0.5) / 2.0
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(32))
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", tex)
    b = write_mesh_layer(str(tmp_path / "b.usda"), p * 2, c, i, similarity(uv, 90), None, "vertex", tex)
    r = usdmorph.morph(a, b, str(tmp_path / "m.usda"))
    mesh = _mesh_points(str(tmp_path / "m.usda"))
    assert list(mesh.GetFaceVertexCountsAttr().Get()) == [5, 3]
    assert list(mesh.GetFaceVertexIndicesAttr().Get()) == i.tolist()
    assert r.report["triangles"] == 4
    assert r.shared_uv.rotation_degrees == pytest.approx(90.0, abs=1e-4)


@pytest.mark.parametrize("interp", ["vertex", "faceVarying"])
def test_vertex_and_face_varying_uvs(tmp_path, interp):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 10, 100, uv_interp=interp)
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    holder = _mesh_points(str(tmp_path / "m.usdc"))
    pv = UsdGeom.PrimvarsAPI(holder.mesh).GetPrimvar("st")
    assert pv.GetInterpolation() == interp
    assert r.report["source"]["uv_interpolation"] == interp
    assert r.shared_uv.rotation_degrees == pytest.approx(90.0, abs=1e-4)


def test_indexed_vertex_uvs(tmp_path):
    p, c, i, uv = grid_mesh(3, 3)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(32))
    order = np.random.default_rng(0).permutation(len(uv))
    vals = uv[order]
    idx = np.argsort(order)  # vals[idx[k]] == uv[k]
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, vals, idx, "vertex", tex)
    stage = Usd.Stage.Open(a)
    m = usd_mesh.read_mesh(stage, a, usd_stage.find_mesh(stage, a, None, "source"), "source")
    assert np.allclose(m.uv.corners(), uv[i])


def test_one_file_may_hold_both_meshes(tmp_path):
    p, c, i, uv = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", tex, extra_meshes=("Other",))
    stage = Usd.Stage.Open(a)
    other = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Other"))
    other.CreateFaceVertexCountsAttr([int(x) for x in c])
    other.CreateFaceVertexIndicesAttr([int(x) for x in i])
    UsdGeom.PrimvarsAPI(other).CreatePrimvar("st", usdmorph_type(), "vertex").Set([tuple(x) for x in similarity(uv, 45)])
    stage.GetRootLayer().Save()
    r = usdmorph.morph(a, a, str(tmp_path / "m.usda"), source_prim="/World/Mesh", target_prim="/World/Other",
                       target_texture=tex)
    assert r.shared_uv.rotation_degrees == pytest.approx(45.0, abs=1e-4)


def usdmorph_type():
    from pxr import Sdf

    return Sdf.ValueTypeNames.TexCoord2fArray


def test_usdz_input(tmp_path, samples):
    src = os.path.join(samples, "box_to_sphere", "box.usda")
    usdz = str(tmp_path / "box.usdz")
    assert UsdUtils.CreateNewUsdzPackage(src, usdz)
    r = usdmorph.morph(usdz, os.path.join(samples, "box_to_sphere", "sphere.usda"), str(tmp_path / "m.usdc"))
    assert r.report["source"]["texture"]["file"].endswith("box.usdz[box.png]")
    stage = Usd.Stage.Open(str(tmp_path / "m.usdc"))
    mesh = next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    assert mesh.GetAttribute("usdmorph:source:texture").Get().path.endswith("box.usdz[box.png]")
    assert zipfile.is_zipfile(usdz)


def test_non_ascii_and_spaces_in_paths(tmp_path):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "ünï cødé"), 0, 30)
    out = tmp_path / "tëxtüre out" / "m.usdc"
    usdmorph.morph(s, t, str(out))
    assert out.is_file()


def test_8bit_textures_are_linearised_and_float_ones_are_not(tmp_path):
    img = analytic_image(32)
    png = write_texture(str(tmp_path / "t.png"), img)  # write_png encodes linear -> sRGB
    exr = write_texture(str(tmp_path / "t.exr"), img)
    a = image_read.read_texture(png)
    b = image_read.read_texture(exr)
    assert a.source_color_space == "sRGB" and b.source_color_space == "linear"
    assert np.abs(a.pixels - img).max() < 0.01  # 8-bit sRGB quantisation, decoded back to linear
    assert np.abs(b.pixels - img).max() < 1e-6
    raw = image_read.read_texture(png, color_space="raw")
    assert np.abs(raw.pixels - channels.linear_to_srgb(img)).max() < 0.003


def _write(path, pixels, fmt="uint8", names=None, straight=True):
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], fmt)
    if names:
        spec.channelnames = tuple(names)
    if "A" in (names or "RGBA"[: pixels.shape[2]]) and pixels.shape[2] in (2, 4):
        spec.alpha_channel = pixels.shape[2] - 1
        spec.attribute("oiio:UnassociatedAlpha", 1 if straight else 0)
    out = oiio.ImageOutput.create(path)
    out.open(path, spec)
    out.write_image(pixels)
    out.close()
    return path


def test_greyscale_texture_stays_one_channel(tmp_path):
    grey = (np.linspace(0, 255, 64).reshape(8, 8, 1)).astype(np.uint8)
    img = image_read.read_texture(_write(str(tmp_path / "g.png"), grey))
    assert img.channels == "Y" and img.pixels.shape == (8, 8, 1)
    np.testing.assert_allclose(img.pixels[..., 0], channels.srgb_to_linear(grey[..., 0] / 255.0), atol=1e-6)


def test_straight_alpha_png_is_linearised_then_premultiplied(tmp_path):
    """PNG alpha is straight: the colour is decoded from sRGB first, then multiplied by alpha."""
    rng = np.random.default_rng(3)
    rgba = rng.integers(0, 256, (8, 8, 4)).astype(np.uint8)
    img = image_read.read_texture(_write(str(tmp_path / "a.png"), rgba))
    assert img.channels == "RGBA"
    alpha = rgba[..., 3:] / 255.0
    np.testing.assert_allclose(img.pixels[..., 3:], alpha, atol=1e-6)
    np.testing.assert_allclose(img.pixels[..., :3], channels.srgb_to_linear(rgba[..., :3] / 255.0) * alpha, atol=1e-5)


def test_exr_alpha_is_taken_as_premultiplied_and_grey_alpha_by_name(tmp_path):
    rng = np.random.default_rng(4)
    a = rng.random((8, 8, 1)).astype(np.float32)
    y = (rng.random((8, 8, 1)) * a).astype(np.float32)
    img = image_read.read_texture(_write(str(tmp_path / "ya.exr"), np.concatenate([y, a], 2), "float", ["Y", "A"],
                                       straight=False))
    assert img.channels == "YA"
    np.testing.assert_allclose(img.pixels, np.concatenate([y, a], 2), atol=1e-7)  # as stored
    # channel order in the file does not matter; names do
    rgba = rng.random((8, 8, 4)).astype(np.float32)
    img = image_read.read_texture(_write(str(tmp_path / "abgr.exr"), rgba, "float", ["A", "B", "G", "R"], straight=False))
    assert img.channels == "RGBA"
    np.testing.assert_allclose(img.pixels, rgba[..., [3, 2, 1, 0]], atol=1e-7)


def test_premultiplied_filtering_keeps_transparent_colour_out():
    """A red, fully transparent half beside a green, opaque half: filtering premultiplied
    colour and making it straight again leaves no red fringe; filtering straight colour would."""
    from usdmorph import channels
    from usdmorph.warp.coverage import compute_coverage
    from usdmorph.warp.resample import warp_texture

    colour = np.zeros((16, 16, 3), np.float32)
    colour[:, :8] = (1, 0, 0)
    colour[:, 8:] = (0, 1, 0)
    alpha = np.zeros((16, 16, 1), np.float32)
    alpha[:, 8:] = 1.0
    tex = channels.premultiply(colour, alpha)
    tri = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]], float)
    shifted = tri * 0.5 + 0.25  # the output magnifies the middle of the texture 2x
    cov = compute_coverage(shifted, (32, 32))
    out = unpremultiply(warp_texture(tex, cov, tri, filter="bicubic"), "RGBA")
    seen = out[..., 3] > 0.01
    assert seen.any() and (~seen).any()
    assert out[..., 0][seen].max() < 1e-4  # where any of it shows, the colour is green only
    np.testing.assert_allclose(out[..., 1][seen], 1.0, atol=1e-4)
    assert out[..., 3].max() <= 1.0 and out[..., 3].min() >= 0.0
    straight = warp_texture(np.concatenate([colour, alpha], 2), cov, tri, filter="bicubic")
    assert straight[..., 0][seen].max() > 0.1  # what straight filtering would have shown


def test_end_to_end_fidelity_through_the_written_exrs(tmp_path):
    """Through the whole pipeline (EXR written as half and read back): the warped source
    sampled at the shared st of interior points equals the analytic source at its st."""
    size = 256
    s, t, base, su, tu = disc_mesh_pair(str(tmp_path / "pair"), 20, 160, size=size, n=12)
    r = usdmorph.morph(s, t, str(tmp_path / "m.usdc"))
    tris = r.shared_uv.corners()  # per corner
    from usdmorph.mesh import triangulate

    _p, counts, indices, _b = grid_mesh(12, 12)
    tri = triangulate(counts)
    u_tri = tris[tri.corners]
    for uv, path, phase in ((su, r.textures[0], 0.0), (tu, r.textures[1], 0.37)):
        warped = image_read.read_texture(path).pixels
        at_shared, at_input = interior_points(u_tri, uv[indices][tri.corners], 20000, seed=3)
        db = psnr(bilinear(warped, at_shared), analytic(at_input, phase))
        print(f"end-to-end PSNR (phase {phase}): {db:.1f} dB")
        assert db > 80.0, db  # the default bicubic filter (bilinear: 76-78 dB)


def _place(layer: str, root: str, ops) -> None:
    """Give the layer's root Xform the xformOps ``ops``: (kind, value, time or None) each."""
    from pxr import Gf, Sdf, UsdGeom

    stage = Usd.Stage.Open(layer)
    xf = UsdGeom.Xformable(stage.GetPrimAtPath(f"/{root}"))
    made = {}
    for kind, value, time in ops:
        if kind not in made:
            made[kind] = {"translate": xf.AddTranslateOp, "rotateY": xf.AddRotateYOp, "scale": xf.AddScaleOp}[kind]()
        v = Gf.Vec3d(*value) if kind != "rotateY" else float(value)
        made[kind].Set(v) if time is None else made[kind].Set(v, time)
    stage.GetRootLayer().Save()
    assert Sdf.Layer.FindOrOpen(layer)


def _world(points, translate=(0, 0, 0), rotate_y=0.0, scale=(1, 1, 1)):
    """USD's order for translate, rotateY, scale ops: p' = T R S p."""
    a = np.radians(rotate_y)
    r = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (np.asarray(points) * scale) @ r.T + np.asarray(translate, dtype=np.float64)


def test_meshes_are_morphed_in_world_space_with_their_transforms(tmp_path):
    """Issue 14 (world space): each mesh is read with its local-to-world transform at the read
    time, animated parents included; the output starts where the source sits and ends where the
    target sits (the transforms are baked into the points)."""
    from builders import grid_mesh, write_mesh_layer, write_texture

    points, counts, indices, base = grid_mesh(3, 3)
    tex = write_texture(str(tmp_path / "t.png"), np.full((8, 8, 3), 0.5, np.float32))
    s = write_mesh_layer(str(tmp_path / "s.usda"), points, counts, indices, base, interpolation="vertex", texture=tex, root="S")
    t = write_mesh_layer(str(tmp_path / "t.usda"), points, counts, indices, base, interpolation="vertex", texture=tex, root="T")
    _place(s, "S", [("translate", (1, 2, 3), None), ("rotateY", 30.0, None), ("scale", (2, 2, 2), None)])
    _place(t, "T", [("translate", (0, 0, 0), 1.0), ("translate", (5, 0, 0), 10.0)])
    r = usdmorph.morph(s, t, str(tmp_path / "m.usda"), time=10.0, frames="1:10", texture_size=16)
    stage = Usd.Stage.Open(str(tmp_path / "m.usda"))
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    assert np.allclose(mesh.GetPointsAttr().Get(1), _world(points, (1, 2, 3), 30.0, (2, 2, 2)), atol=1e-5)
    assert np.allclose(mesh.GetPointsAttr().Get(10), _world(points, (5, 0, 0)), atol=1e-5)
    assert r.report["source"]["transform_time"] == "10" and r.report["target"]["transform"][3][:3] == [5.0, 0.0, 0.0]
    assert np.allclose(UsdGeom.Xformable(mesh).ComputeLocalToWorldTransform(Usd.TimeCode(1)), np.eye(4))  # baked

    # at the default time an animated parent has no value: its first time sample is used
    r = usdmorph.morph(s, t, str(tmp_path / "d.usda"), texture_size=16)
    assert r.report["target"]["transform_time"] == "1 (first time sample)"
    stage = Usd.Stage.Open(str(tmp_path / "d.usda"))
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    assert np.allclose(mesh.GetPointsAttr().Get(48), points, atol=1e-6)


def test_a_mirroring_transform_keeps_the_faces_facing_out(tmp_path, caplog):
    from builders import grid_mesh, write_mesh_layer, write_texture

    points, counts, indices, base = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.png"), np.full((8, 8, 3), 0.5, np.float32))
    s = write_mesh_layer(str(tmp_path / "s.usda"), points, counts, indices, base, interpolation="vertex", texture=tex, root="S")
    _place(s, "S", [("scale", (-1, 1, 1), None)])
    with caplog.at_level("WARNING", logger="usdmorph"):
        usdmorph.morph(s, s, str(tmp_path / "m.usda"), texture_size=16)
    stage = Usd.Stage.Open(str(tmp_path / "m.usda"))
    mesh = UsdGeom.Mesh(next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    assert mesh.GetOrientationAttr().Get() == "leftHanded"
    assert np.allclose(np.asarray(mesh.GetPointsAttr().Get(1))[:, 0], -points[:, 0])
    assert any("mirrored by its transform" in m for m in caplog.messages)


def test_decoding_aside_uses_one_thread_and_gives_the_rest_back():
    import OpenEXR
    import OpenImageIO as oiio

    found = (oiio.get_int_attribute("threads"), oiio.get_int_attribute("exr_threads"), OpenEXR.global_thread_count(),
             oiio.get_int_attribute("limits:imagesize_MB"))
    with image_read.configured(3):
        assert oiio.get_int_attribute("limits:imagesize_MB") == image_read.MAX_IMAGE_MB
        with image_read.decoding_aside():
            assert (oiio.get_int_attribute("threads"), oiio.get_int_attribute("exr_threads"),
                    OpenEXR.global_thread_count()) == (1, 1, 1)
        assert (oiio.get_int_attribute("threads"), OpenEXR.global_thread_count()) == (3, 3)
    # and the process's own settings once the run is over
    assert (oiio.get_int_attribute("threads"), oiio.get_int_attribute("exr_threads"), OpenEXR.global_thread_count(),
            oiio.get_int_attribute("limits:imagesize_MB")) == found


def _fd2(capfd):
    return capfd.readouterr().err


def test_a_line_logged_while_another_thread_catches_stderr_is_held_not_swallowed(capfd, monkeypatch):
    # fd 2 is the whole process's: a decode beside the shared map that caught it swallowed what
    # the main thread logged meanwhile (the shared map's summary line, at 4096²)
    import logging
    import threading

    from usdmorph.runtime import console

    class ToFd2(logging.Handler):
        def emit(self, record):
            os.write(2, (record.getMessage() + "\n").encode())

    logger = logging.getLogger("usdmorph.test.console")
    logger.handlers[:] = [ToFd2()]
    logger.propagate = False
    console.guard(logger)
    caught, said = threading.Event(), threading.Event()

    def decode():
        with image_read._library_stderr() as printed:
            os.write(2, b"libpng error: a library's own line\n")
            caught.set()
            said.wait(10)
        decode.printed = printed

    worker = threading.Thread(target=decode)
    worker.start()
    caught.wait(10)
    logger.warning("said while the decoder held stderr")
    said.set()
    worker.join()
    err = _fd2(capfd)
    assert "said while the decoder held stderr" in err  # held, then written
    assert "libpng" not in err and decode.printed == ["libpng error: a library's own line"]


def test_without_the_guard_fd2_is_left_alone_on_every_thread(monkeypatch):
    # a library caller's fd 2 is not usdmorph's to point away (issue 23): only while the command
    # line owns it (console.guard) does a decode catch what libpng prints there
    import threading

    from usdmorph.runtime import console

    monkeypatch.setitem(console._state, "guarded", False)
    before = os.fstat(2)
    seen = []

    def decode():
        with image_read._library_stderr():
            seen.append(os.fstat(2))

    worker = threading.Thread(target=decode)
    worker.start()
    worker.join()
    decode()  # and on the main thread
    assert [(f.st_dev, f.st_ino) for f in seen] == [(before.st_dev, before.st_ino)] * 2
    monkeypatch.setitem(console._state, "guarded", True)
    with image_read._library_stderr():  # the command line's run catches it
        assert (os.fstat(2).st_dev, os.fstat(2).st_ino) != (before.st_dev, before.st_ino)


def test_decoded_textures_let_go_of_their_pixels_and_keep_what_the_report_says():
    from usdmorph.model import Image
    from usdmorph.pipeline import Decoded

    img = Image(path="t.png", pixels=np.ones((64, 32, 3), np.float32), source_format="png uint8",
                source_color_space="sRGB", channels="RGB", metadata={"bits": 8})
    released = Decoded(img, img, {}, ((32, 64), (32, 64)), "RGB", True, False).released()
    for kept in (released.source, released.target):
        assert (kept.width, kept.height, kept.path, kept.source_format) == (32, 64, "t.png", "png uint8")
        assert kept.pixels.strides == (0, 0, 0) and kept.pixels.base.nbytes <= 4  # one zero, not an image


LINES = 20_000


def test_lines_logged_while_decoders_catch_and_let_go_keep_their_order_and_never_deadlock(tmp_path):
    # the held lines are written outside the console's mutex: a StreamHandler takes its own
    # lock to flush, and a thread logging holds that lock while it asks for the mutex
    import logging
    import threading
    import time

    from usdmorph.runtime import console

    log_path = tmp_path / "log.txt"
    stream = open(log_path, "w")
    logger = logging.getLogger("usdmorph.test.order")
    logger.handlers[:] = [logging.StreamHandler(stream)]
    logger.propagate = False
    logger.setLevel(logging.INFO)
    console.guard(logger)
    done = threading.Event()

    def decoder():
        while not done.is_set():
            with image_read._library_stderr():
                time.sleep(0.0002)  # long enough that lines are held, and let go while others log

    def talker():
        for k in range(LINES):
            logger.info("line %d", k)
        done.set()

    # all daemons, joined with a deadline: a deadlock fails the test instead of hanging it
    workers = [threading.Thread(target=decoder, daemon=True) for _ in range(2)]
    speaker = threading.Thread(target=talker, daemon=True)
    for w in [*workers, speaker]:
        w.start()
    for w in [speaker, *workers]:
        w.join(30)
        assert not w.is_alive(), "deadlocked"
    logger.info("last")
    stream.close()
    lines = log_path.read_text().split()
    assert [ln for ln in lines if ln.isdigit()] == [str(k) for k in range(LINES)] and lines[-1] == "last"


def test_a_mesh_whose_only_uv_set_is_not_st_is_read_through_it(tmp_path, caplog):
    """Issue 25: no primvars:st and one 2D texcoord primvar (Maya's map1, the car kit's): that
    one is read, said in the log, and the morph is the one st would give."""
    import shutil

    folder = tmp_path / "in"
    shutil.copytree(os.path.join(SAMPLES, "box_to_sphere"), folder)
    box = folder / "box.usda"
    text = box.read_text()
    box.write_text(text.replace("primvars:st", "primvars:map1"))  # the material still names st
    plain = usdmorph.morph(os.path.join(SAMPLES, "box_to_sphere", "box.usda"), str(folder / "sphere.usda"),
                           str(tmp_path / "plain" / "m.usdc"))
    with caplog.at_level("WARNING", logger="usdmorph"):
        renamed = usdmorph.morph(str(box), str(folder / "sphere.usda"), str(tmp_path / "map1" / "m.usdc"))
    assert any("no primvars:st; its only UV set, primvars:map1, is read instead" in m for m in caplog.messages)
    assert renamed.report["source"]["uv_primvar"] == "map1"
    np.testing.assert_array_equal(renamed.shared_uv.values, plain.shared_uv.values)
    np.testing.assert_array_equal(image_read.read_texture(renamed.textures[0]).pixels,
                                  image_read.read_texture(plain.textures[0]).pixels)


def test_the_uv_set_the_material_reads_is_the_one_read(tmp_path, caplog):
    """Issue 25: without --uv-primvar, the UV set the colour texture's reader names (its
    varname) is read, before st: here st is a decoy (every UV at one corner) and uvA the real map."""
    import shutil

    folder = tmp_path / "in"
    shutil.copytree(os.path.join(SAMPLES, "box_to_sphere"), folder)
    box = folder / "box.usda"
    text = box.read_text()
    text = text.replace("primvars:st", "primvars:uvA").replace('string inputs:varname = "st"', 'string inputs:varname = "uvA"')
    box.write_text(text)
    layer = Usd.Stage.Open(str(box))
    mesh = UsdGeom.Mesh(next(p for p in layer.Traverse() if p.IsA(UsdGeom.Mesh)))
    decoy = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, "vertex")
    decoy.Set([(0.0, 0.0)] * len(mesh.GetPointsAttr().Get()))
    layer.GetRootLayer().Save()
    plain = usdmorph.morph(os.path.join(SAMPLES, "box_to_sphere", "box.usda"), str(folder / "sphere.usda"),
                           str(tmp_path / "plain" / "m.usdc"))
    with caplog.at_level("WARNING", logger="usdmorph"):
        named = usdmorph.morph(str(box), str(folder / "sphere.usda"), str(tmp_path / "named" / "m.usdc"))
    assert named.report["source"]["uv_primvar"] == "uvA"
    assert any("reads primvars:uvA" in m for m in caplog.messages)
    np.testing.assert_array_equal(named.shared_uv.values, plain.shared_uv.values)
