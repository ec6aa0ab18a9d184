"""OpenEXR and OpenImageIO out: the warped textures as EXRs (scanlines, or tiled and
MIP-mapped through maketx), PNG pictures for people, and the read-back check of a written
EXR. Paths given here are staging paths: committing them is ``write/commit.py``'s job.
"""

from __future__ import annotations

import numpy as np
import OpenEXR
import OpenImageIO as oiio

from .. import channels
from ..channels import linear_to_srgb
from ..errors import WriteError, quote_path, safe_text
from ..read.image_read import STRAIGHT_ALPHA_KEY, _oiio_error

TILE = 64


def write_exr(path: str, pixels: np.ndarray, metadata: dict[str, str] | None = None, half: bool = True,
              compression: str = "zip", tiled: bool = False, layout: str = "RGB") -> None:
    """Write (h, w, len(layout)) float32 scene-linear as an EXR with the layout's channels (Y,
    Y A, R G B or R G B A; colour straight, see ``channels``): scanlines, or 64x64 tiles with a
    full MIP pyramid (2x2 box-filtered levels down to 1x1) when ``tiled``, what farm renderers
    read fastest. Half floats beyond half's range are clamped to +-65504, never infinity.

    No DateTime or host data is stamped, so equal pixels give equal bytes (faults.md R11).
    """
    data = np.asarray(pixels, dtype=np.float32)
    names, metadata = _checked(data.shape, layout, metadata)
    if tiled:
        if half and data.size and (data.max() > 65504.0 or data.min() < -65504.0):
            data = np.clip(data, -65504.0, 65504.0)  # maketx converts to half itself
        _write_tiled_exr(path, data, metadata, half, compression, names)
        return
    if half:  # one compiled pass over the pixels (twice numpy's speed on two cores), clamping as it goes
        from .half import to_half_planes  # compiled kernels: not for the verifier, which only reads

        planes = list(to_half_planes(data, clamp=True))
    else:
        planes = [np.ascontiguousarray(data[..., i]) for i in range(len(names))]
    _write_scanlines(path, planes, names, metadata, compression)


def write_exr_blend(path: str, a: np.ndarray, b: np.ndarray, weight: float, metadata: dict[str, str] | None = None,
                    half: bool = True, compression: str = "zip", tiled: bool = False, layout: str = "RGB") -> None:
    """``write_exr`` of ``warp.blend.cross_fade(a, b, weight)``, the same bytes; for half
    scanlines the blend goes straight to half floats in one pass, with no float32 image between."""
    if tiled or not half:
        from ..warp.blend import cross_fade

        write_exr(path, cross_fade(a, b, weight), metadata, half, compression, tiled, layout)
        return
    from .half import blend_to_half_planes

    names, metadata = _checked(np.shape(a), layout, metadata)
    if np.shape(b) != np.shape(a):
        raise ValueError(f"cannot blend pixels of shapes {np.shape(a)} and {np.shape(b)}")
    _write_scanlines(path, list(blend_to_half_planes(a, b, weight)), names, metadata, compression)


def _checked(shape: tuple, layout: str, metadata: dict | None) -> tuple[list[str], dict]:
    names = [*layout]
    if len(shape) != 3 or shape[2] != len(names):
        raise ValueError(f"pixels of shape {shape} do not hold the channels {layout}")
    metadata = dict(metadata or {})
    if channels.has_alpha(layout):
        metadata[STRAIGHT_ALPHA_KEY] = "straight: colour is not premultiplied, as UsdPreviewSurface's diffuseColor"
    return names, metadata


def _write_scanlines(path: str, planes: list, names: list[str], metadata: dict, compression: str) -> None:
    header = {"compression": _EXR_CODES[compression], "type": OpenEXR.scanlineimage}
    for key, value in sorted(metadata.items()):
        header[key] = str(value)
    try:
        OpenEXR.File(header, dict(zip(names, planes))).write(path)
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises RuntimeError/OSError alike
        raise WriteError(f"cannot write {quote_path(path)}: {safe_text(exc)}; check free space and permissions.") from exc


_EXR_CODES = {
    "zip": OpenEXR.ZIP_COMPRESSION, "zips": OpenEXR.ZIPS_COMPRESSION, "piz": OpenEXR.PIZ_COMPRESSION,
    "dwaa": OpenEXR.DWAA_COMPRESSION, "dwab": OpenEXR.DWAB_COMPRESSION, "zstd": OpenEXR.ZSTD_COMPRESSION,
    "rle": OpenEXR.RLE_COMPRESSION, "none": OpenEXR.NO_COMPRESSION,
}


def _write_tiled_exr(path: str, data: np.ndarray, metadata: dict, half: bool, compression: str,
                     names: list[str]) -> None:
    """OpenImageIO's maketx: 64x64 tiles, a box-filtered MIP pyramid down to 1x1. The path is
    a staging file (faults.md D2: OpenImageIO truncates what it writes to)."""
    buf = oiio.ImageBuf(np.ascontiguousarray(data))
    spec = buf.specmod()
    spec.channelnames = tuple(names)
    spec.alpha_channel = names.index("A") if "A" in names else -1
    for key, value in sorted(metadata.items()):
        spec.attribute(key, str(value))
    spec.attribute("DateTime", "2000:01:01 00:00:00")  # fixed: equal pixels, equal bytes (D13)
    config = oiio.ImageSpec()
    config.set_format(oiio.HALF if half else oiio.FLOAT)
    config.attribute("maketx:filtername", "box")
    config.attribute("maketx:fileformatname", "openexr")
    config.attribute("compression", compression)
    config.attribute("tile_width", TILE)
    config.attribute("tile_height", TILE)
    config.attribute("DateTime", "2000:01:01 00:00:00")
    if not oiio.ImageBufAlgo.make_texture(oiio.MakeTxTexture, buf, path, config):
        raise WriteError(f"cannot write {quote_path(path)}: {safe_text(oiio.geterror()) or 'maketx failed'}; "
                         "check free space and permissions.")


def write_png(path: str, pixels: np.ndarray, linear: bool = True) -> None:
    """Write a picture for people: (h, w, 1-4) float (Y, Y A, R G B, R G B A), straight
    colour, encoded as 8-bit sRGB PNG (alpha stays linear)."""
    data = np.asarray(pixels, dtype=np.float32)
    n_colour = 1 if data.shape[2] <= 2 else 3
    rgb = linear_to_srgb(data[..., :n_colour]) if linear else np.clip(data[..., :n_colour], 0, 1)
    if data.shape[2] in (2, 4):
        rgb = np.concatenate([rgb, np.clip(data[..., -1:], 0, 1)], axis=2)
    out8 = np.round(rgb * 255.0).astype(np.uint8)
    spec = oiio.ImageSpec(out8.shape[1], out8.shape[0], out8.shape[2], "uint8")
    spec.attribute("oiio:UnassociatedAlpha", 1)  # the colour is straight: store it as it is
    out = oiio.ImageOutput.create(path)
    if out is None or not out.open(path, spec):
        raise WriteError(f"cannot write {quote_path(path)}: {_oiio_error(out)}; check the folder exists and is writable.")
    ok = out.write_image(out8)
    out.close()
    if not ok:
        raise WriteError(f"cannot write {quote_path(path)}: {_oiio_error(out)}; check free space.")


def text_strip(width: int, height: int, text: str, size: int = 14) -> np.ndarray:
    """(height, width, 3) float32: ``text`` in black on white, in OpenImageIO's own font."""
    buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, "float"))
    oiio.ImageBufAlgo.fill(buf, (1.0, 1.0, 1.0))
    oiio.ImageBufAlgo.render_text(buf, 4, (height + size) // 2 - 2, text, size, "", (0.0, 0.0, 0.0))
    return np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(height, width, 3)


def verify_exr(path: str, size: tuple[int, int]) -> None:
    """Re-open a written EXR and decode it whole, every MIP level: the file on disk is complete
    and of ``size``. A scanline file (what the morph writes by default) is decoded by OpenEXR
    itself, in a third of OpenImageIO's CPU time (0.034 s against 0.07 s and two threads for a
    2048² half-float ZIP file); its size is checked from the header before any pixel is
    allocated. A tiled, MIP-mapped file is read level by level with OpenImageIO."""
    try:
        with OpenEXR.File(path, header_only=True) as exr:
            header = exr.header()
            lo, hi = header["dataWindow"]
            scanline = len(exr.parts) == 1 and header.get("type") == OpenEXR.scanlineimage
        ok = (int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1)) == tuple(size)
        if ok and scanline:
            with OpenEXR.File(path) as exr:  # decodes every chunk: a missing or corrupt one raises
                ok = all(c.pixels is not None and c.pixels.shape[:2] == (size[1], size[0])
                         for c in exr.channels().values())
    except Exception:  # noqa: BLE001 - any failure to decode is the same verdict
        ok, scanline = False, True
    if ok and not scanline:
        ok = _decodes_every_level(path, size)
    if not ok:
        raise WriteError(f"written texture {quote_path(path)} does not read back complete; check the disk.")


def _decodes_every_level(path: str, size: tuple[int, int]) -> bool:
    inp = oiio.ImageInput.open(path)
    ok = inp is not None and (inp.spec().width, inp.spec().height) == tuple(size)
    level = 0
    while ok:
        ok = inp.read_image(0, level, 0, inp.spec().nchannels, "half") is not None
        level += 1
        if not inp.seek_subimage(0, level):
            break
    if inp is not None:
        inp.close()
    return ok
