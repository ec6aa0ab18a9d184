"""OpenImageIO in: decode a texture whole, with explicit limits, into linear float32.

Reading goes through OpenImageIO (shared/faults.md R5) with explicit limits (R6) and decodes
the whole image before it is trusted (T6). With ``write/image_write.py`` the only modules
that touch OpenImageIO and OpenEXR.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading

import numpy as np
import OpenEXR
import OpenImageIO as oiio

from .. import channels
from ..channels import WORKING_SPACES, srgb_to_linear
from ..errors import (
    InputError,
    InputNotFoundError,
    ResourceError,
    UsdMorphError,
    library_text,
    quote_path,
    safe_text,
)
from ..model import Image
from ..runtime import console
from .magic import mismatch

#: decoded-image budget per texture; 16k x 16k RGBA float is 4 GiB
MAX_IMAGE_MB = 4096


MAX_RESOLUTION = 32768


MAX_CHANNELS = 64


_FORMAT_BY_EXTENSION = {
    ".exr": "openexr", ".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg", ".tif": "tiff",
    ".tiff": "tiff", ".tx": "tiff", ".tga": "targa", ".bmp": "bmp", ".hdr": "hdr",
}


#: OpenImageIO's global attributes a run sets (``configured``), with their types
_OIIO_LIMITS = {"try_all_readers": 0, "limits:imagesize_MB": MAX_IMAGE_MB, "limits:resolution": MAX_RESOLUTION,
                "limits:channels": MAX_CHANNELS}

_settings_lock = threading.Lock()
_scopes: list = []  # the open scopes' settings, innermost last (``_scope``)
_found: dict = {}  # the libraries' settings before the outermost scope


def _library_settings() -> dict:
    out = {name: oiio.get_int_attribute(name) for name in (*_OIIO_LIMITS, "threads", "exr_threads")}
    out["openexr_threads"] = OpenEXR.global_thread_count()
    return out


def _apply(settings: dict) -> None:
    for name, value in settings.items():
        if name == "openexr_threads":
            OpenEXR.set_global_thread_count(int(value))  # its default is 0: compression on the calling thread
        else:
            oiio.attribute(name, int(value))


@contextlib.contextmanager
def _scope(settings: dict):
    """OpenImageIO's and OpenEXR's process-wide ``settings`` meanwhile, then what they were.
    Scopes nest and may be open in several threads at once (two morphs): the innermost open
    scope's settings hold, and when the last one closes, the libraries' own settings as found."""
    token = dict(settings)
    with _settings_lock:
        if not _scopes:
            _found.clear()
            _found.update(_library_settings())
        _scopes.append(token)
        _apply(token)
    try:
        yield
    finally:
        with _settings_lock:
            _scopes.remove(token)
            _apply(_scopes[-1] if _scopes else _found)


def configured(threads: int = 0):
    """A run's settings meanwhile (then the process's own again): OpenImageIO's global limits set
    explicitly instead of trusting host-dependent defaults, and its, its EXR reader's and
    OpenEXR's thread counts ``threads`` (0: the core count)."""
    n = int(threads) if threads else (os.cpu_count() or 1)
    return _scope({**_OIIO_LIMITS, "threads": n, "exr_threads": n, "openexr_threads": n})


def decoding_aside(threads: int = 1):
    """Decoders on at most ``threads`` threads meanwhile (a decode beside work that needs a core
    of its own), then back to the enclosing ``configured`` run's count."""
    with _settings_lock:
        current = dict(_scopes[-1]) if _scopes else {}
    n = min(threads, int(current.get("threads") or (os.cpu_count() or 1)))
    return _scope({**current, "threads": n, "exr_threads": n, "openexr_threads": n})


def _oiio_error(inp=None) -> str:
    text = ""
    try:
        text = inp.geterror() if inp is not None else oiio.geterror()
    except Exception:  # noqa: BLE001 - faults.md D3: the error text itself may not decode
        text = ""
    return library_text(text) or "(no detail from OpenImageIO)"


SUPPORTED = "EXR, PNG, JPEG, TIFF, TGA, BMP or HDR"


def _sniff(path: str) -> str:
    """' (its bytes are a PNG image)' when the content is not what the extension says."""
    return mismatch(path, _FORMAT_BY_EXTENSION.get(os.path.splitext(path)[1].lower()))


#: the EXR header attribute that marks usdmorph's straight (unassociated) colour
STRAIGHT_ALPHA_KEY = "usdmorph:alpha"


_GREY_NAMES = ("Y", "R", "L", "GRAY", "GREY", "I")


def _select_channels(names: tuple[str, ...], where: str, data: bool = False) -> tuple[list[int], str]:
    """Which channels to read, by name, and the layout they make (``channels.LAYOUTS``):
    R, G, B (+ A), or one grey channel (+ A). A colour texture's grey channel must be named
    as one (Y, R, L, GRAY, GREY, I): a depth (Z) or other data channel is not a colour. A data
    texture (roughness, displacement ...) may hold any one channel (+ A)."""
    upper = [n.upper() for n in names]
    alpha = [upper.index("A")] if "A" in upper else []
    if all(c in upper for c in "RGB"):
        return [upper.index("R"), upper.index("G"), upper.index("B"), *alpha], "RGB" + ("A" if alpha else "")
    grey = [i for i, n in enumerate(upper) if n != "A"]
    if len(grey) == 1 and (upper[grey[0]] in _GREY_NAMES or (data and len(names) <= 2)):
        return [grey[0], *alpha], "Y" + ("A" if alpha else "")
    if not data:
        raise InputError(f"texture {where} has channels {', '.join(names)} and no R, G, B or Y, so it is not a "
                         "colour; feed a colour input an R, G, B or Y image, or rename its channels (oiiotool --ch).")
    raise InputError(f"texture {where} has channels {', '.join(names)} and no R, G, B or Y; "
                     "write the colour as R, G, B (e.g. oiiotool --ch).")


@contextlib.contextmanager
def _library_stderr():
    """Catch what C libraries print on fd 2 while decoding (libpng writes 'libpng error: ...'
    there itself); yields a list that receives the lines. fd 2 is the whole process's: it is
    caught only while the command line owns it, and usdmorph's own lines wait meanwhile
    (``runtime/console``); a library caller's fd 2 is left alone."""
    lines: list[str] = []
    if not console.may_catch():
        yield lines
        return
    try:
        saved = os.dup(2)
    except OSError:
        yield lines
        return
    with tempfile.TemporaryFile() as tmp, console.catching():
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(ln for ln in tmp.read(65536).decode("utf-8", "replace").splitlines() if ln.strip())


def read_texture(path: str, origin: str = "", color_space: str = "auto", data: bool = False) -> Image:
    """See ``_read_texture``; ``data``: values as stored (no colour decoding, alpha not
    multiplied in), for roughness, metallic and the other data inputs."""
    with _library_stderr() as printed:
        try:
            return _read_texture(path, origin, "raw" if data else color_space, data)
        except UsdMorphError as exc:
            if printed and "libpng" not in exc.message:
                exc.args = (exc.message.rstrip(".") + f" ({library_text(printed[-1], 120)}).",)
            raise


def _read_texture(path: str, origin: str = "", color_space: str = "auto", data: bool = False) -> Image:
    """Decode a whole texture to (h, w, 3) float32 scene-linear.

    ``color_space``: "auto" (8- and 16-bit integer images are sRGB, float images linear),
    "sRGB" or "raw"/"linear" (no conversion). ``origin`` names the USD attribute the file came
    from, for messages.
    """
    where = quote_path(path) + (f" (from {origin})" if origin else "")
    if not os.path.isfile(path):
        raise InputNotFoundError(f"texture {where} does not exist; fix the asset path or pass --source-texture/--target-texture.")
    if os.path.getsize(path) == 0:
        raise InputError(f"texture {where} is empty (0 bytes); the copy is incomplete or the export failed.")
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)  # PNG/TIFF alpha as stored: colour not premultiplied
    inp = oiio.ImageInput.open(path, config)
    if inp is None:
        raise InputError(f"texture {where} cannot be read{_sniff(path)}: {_oiio_error()}; convert it to one of {SUPPORTED}.")
    try:
        spec = inp.spec()
        needed_mb = spec.width * spec.height * spec.nchannels * 4 / 2**20
        if needed_mb > MAX_IMAGE_MB:
            raise ResourceError(f"texture {where} is {spec.width}x{spec.height} with {spec.nchannels} channels, "
                                f"{needed_mb:.0f} MiB decoded, over the {MAX_IMAGE_MB} MiB limit; downsize it first.")
        fmt = inp.format_name()
        expected = _FORMAT_BY_EXTENSION.get(os.path.splitext(path)[1].lower())
        if expected and fmt != expected:
            raise InputError(f"texture {where} is a {fmt} file but its name says {expected}; rename it or convert it.")
        if spec.deep:
            raise InputError(f"texture {where} is a deep image, which cannot be warped; flatten it first.")
        pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
        if pixels is None:
            raise InputError(f"texture {where} is damaged: {_oiio_error(inp)}; re-export it.")
    finally:
        inp.close()
    pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    # map st to the display window: place the data window inside it
    if (spec.x, spec.y, spec.width, spec.height) != (spec.full_x, spec.full_y, spec.full_width, spec.full_height):
        full = np.zeros((spec.full_height, spec.full_width, spec.nchannels), dtype=np.float32)
        y0, x0 = spec.y - spec.full_y, spec.x - spec.full_x
        ys, xs = slice(max(y0, 0), min(y0 + spec.height, spec.full_height)), slice(max(x0, 0), min(x0 + spec.width, spec.full_width))
        full[ys, xs] = pixels[ys.start - y0 : ys.stop - y0, xs.start - x0 : xs.stop - x0]
        pixels = full
    if not np.all(np.isfinite(pixels)):
        pixels = np.nan_to_num(pixels, nan=0.0, posinf=65504.0, neginf=-65504.0)
    picked, layout = _select_channels(tuple(spec.channelnames), where, data)
    # the channels in file order from the first (R, G, B, A as most files hold them): a view, no copy
    pixels = pixels[..., : len(picked)] if picked == list(range(len(picked))) else pixels[..., picked]
    is_integer = spec.format.basetype in (oiio.UINT8, oiio.UINT16, oiio.INT8, oiio.INT16)
    mode = color_space.lower()
    if mode == "auto":
        mode = "srgb" if is_integer else "raw"
    if mode not in ("srgb", "raw", "linear", "lin_rec709"):
        raise InputError(f"texture {where} has colour space {color_space!r}; usdmorph reads 'auto', 'sRGB' or 'raw'.")
    alpha = channels.has_alpha(layout)
    # straight colour is what the sRGB curve applies to; EXRs hold premultiplied colour
    # (usdmorph's own EXRs say they are straight, so its outputs read back as they were written)
    premultiplied = (alpha and spec.get_int_attribute("oiio:UnassociatedAlpha", 0) == 0
                     and not spec.get_string_attribute(STRAIGHT_ALPHA_KEY).startswith("straight"))
    colour = pixels[..., : channels.colour_count(layout)]
    a = pixels[..., -1:] if alpha else None
    divided = premultiplied and mode == "srgb"
    if divided:
        colour = np.where(a > channels.TRANSPARENT, colour / np.maximum(a, channels.TRANSPARENT), 0.0)
        premultiplied = False
    if mode == "srgb":
        # an integer image not divided by its alpha holds only its levels: the table's speed
        levels = {oiio.UINT8: 255, oiio.UINT16: 65535}.get(spec.format.basetype, 0) if not divided else 0
        colour = srgb_to_linear(colour, levels)
    if data:  # as stored
        values = pixels
    elif alpha:
        values = np.concatenate([colour, a], axis=2) if premultiplied else channels.premultiply(colour, a)
    else:
        values = colour
    return Image(path=path, pixels=np.ascontiguousarray(values, dtype=np.float32), source_format=f"{fmt} {spec.format}",
                 source_color_space="sRGB" if mode == "srgb" else "linear", channels=layout,
                 metadata={"bits": int(spec.format.size()) * 8})


def fits_half(image: Image) -> bool:
    """Whether half floats keep what the file holds: 8-bit images and half EXRs do; 16-bit
    integers and 32-bit floats carry more precision than half's 11 bits."""
    return int(image.metadata.get("bits", 32)) <= 8 or image.source_format.endswith(" half")


def to_working_space(pixels: np.ndarray, space: str, layout: str = "RGB") -> np.ndarray:
    """(h, w, c) scene-linear Rec.709 -> the same light in ``space`` (OpenImageIO's built-in
    OCIO configuration; a 3x3 matrix between linear spaces, which commutes with premultiplied
    alpha). Grey stays grey: the white points are adapted, so neutral maps to neutral."""
    if space == "lin_rec709" or channels.colour_count(layout) == 1:
        return pixels
    colour = np.ascontiguousarray(pixels[..., :3], dtype=np.float32)
    buf = oiio.ImageBufAlgo.colorconvert(oiio.ImageBuf(colour), "lin_rec709", WORKING_SPACES[space][0])
    if buf.has_error:
        raise InputError(f"cannot convert the textures to {space}: {safe_text(buf.geterror())}")
    out = np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(colour.shape)
    if channels.has_alpha(layout):
        out = np.concatenate([out, pixels[..., 3:4]], axis=2)
    return np.ascontiguousarray(out)


def read_display_rgba(path: str, color_space: str = "") -> np.ndarray:
    """An image as stored, for pictures: (h, w, 4) float32 straight RGBA in linear Rec.709 (grey
    repeated into RGB, A = 1 where there is none), rows from the top. ``color_space``: the
    file's colorSpace in the stage, converted from when it is not linear Rec.709."""
    buf = oiio.ImageBuf(path)
    if buf.has_error:
        raise InputError(f"cannot read {quote_path(path)}: {buf.geterror()}; the stage names a texture that is not there.")
    if color_space and color_space not in ("lin_rec709", "lin_rec709_scene", "raw"):
        converted = oiio.ImageBufAlgo.colorconvert(buf, color_space, "lin_rec709")
        if not converted.has_error:
            buf = converted
    px = np.asarray(buf.get_pixels(oiio.FLOAT), dtype=np.float32)
    n = px.shape[2]
    rgb = np.repeat(px[..., :1], 3, axis=2) if n <= 2 else px[..., :3]
    a = px[..., -1:] if n in (2, 4) else np.ones_like(px[..., :1])
    return np.concatenate([rgb, a], axis=2)


def image_size(path: str) -> tuple[int, int]:
    """(width, height) of an image without decoding it."""
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise InputError(f"cannot read {quote_path(path)}: {_oiio_error()}")
    spec = inp.spec()
    inp.close()
    return spec.full_width, spec.full_height

