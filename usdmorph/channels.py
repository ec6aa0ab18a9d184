"""Channel layouts of textures in memory: greyscale or colour, with or without alpha.

A layout is one of ``Y``, ``YA``, ``RGB``, ``RGBA`` (the channel names the warped EXR gets).
In memory a texture with alpha is *premultiplied* (colour x alpha), so every filter averages
light, not the colour of transparent texels; on disk (the warped EXRs, the pictures) colour is
*straight*, the way UsdPreviewSurface takes ``diffuseColor`` and ``opacity`` apart (and the way
Storm expects a texture it premultiplies itself). A single-channel texture stays one channel:
UsdUVTexture and MaterialX's image nodes repeat it into r, g and b.
"""

from __future__ import annotations

import numpy as np

LAYOUTS = ("Y", "YA", "RGB", "RGBA")
#: alpha this small or less counts as fully transparent when colour is made straight again
TRANSPARENT = 1.0 / 65536.0


def has_alpha(layout: str) -> bool:
    return layout.endswith("A")


def colour_count(layout: str) -> int:
    return 1 if layout.startswith("Y") else 3


def common_layout(a: str, b: str) -> str:
    """The layout both ends of a morph can share: colour if either is colour, alpha if either
    has alpha."""
    colour = "RGB" if "RGB" in (a[:3], b[:3]) else "Y"
    return colour + ("A" if has_alpha(a) or has_alpha(b) else "")


def conform(pixels: np.ndarray, layout: str, to: str) -> np.ndarray:
    """(h, w, len(layout)) premultiplied -> (h, w, len(to)): grey repeated into colour, opaque
    alpha added. Narrowing (colour to grey, dropping alpha) is not done."""
    if layout == to:
        return pixels
    if colour_count(to) < colour_count(layout) or (has_alpha(layout) and not has_alpha(to)):
        raise ValueError(f"cannot conform a {layout} texture to {to}")
    colour = pixels[..., : colour_count(layout)]
    if colour_count(to) == 3 and colour.shape[2] == 1:
        colour = np.repeat(colour, 3, axis=2)
    if has_alpha(to):
        alpha = pixels[..., -1:] if has_alpha(layout) else np.ones(pixels.shape[:2] + (1,), np.float32)
        return np.ascontiguousarray(np.concatenate([colour, alpha], axis=2), dtype=np.float32)
    return np.ascontiguousarray(colour, dtype=np.float32)


def premultiply(colour: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """(h, w, c) straight colour and (h, w, 1) alpha -> (h, w, c + 1) premultiplied."""
    return np.ascontiguousarray(np.concatenate([colour * alpha, alpha], axis=2), dtype=np.float32)


def srgb_to_linear(c: np.ndarray, levels: int = 0) -> np.ndarray:
    """The sRGB EOTF (IEC 61966-2-1), elementwise on float32 values in [0, 1].

    ``levels``: 255 or 65535 when every value is k / levels up to float rounding (an 8- or
    16-bit image decoded to float): the curve tabulated at those levels and looked up, the
    formula's values within float rounding, three times faster. Checked, not assumed: values
    off the levels take the formula."""
    c = np.asarray(c, dtype=np.float32)
    if levels in (255, 65535) and c.size and c.ndim:
        table, kind = _srgb_table(levels), np.uint16 if levels == 65535 else np.uint8
        out = np.empty(c.shape, dtype=np.float32)
        step = max(1, SRGB_CHUNK // max(1, c[:1].size))  # rows at a time: a few MB of temporaries, not 4 images' worth
        for start in range(0, len(c), step):
            part = c[start:start + step]
            scaled = part * np.float32(levels)
            index = np.rint(scaled)
            np.subtract(scaled, index, out=scaled)
            if float(np.abs(scaled, out=scaled).max()) > 1e-3 or index.min() < 0 or index.max() > levels:
                return _srgb_formula(c)
            np.take(table, index.astype(kind), out=out[start:start + step])
        return out
    return _srgb_formula(c)


#: values converted at a time by the sRGB table (``srgb_to_linear``)
SRGB_CHUNK = 1 << 20


def _srgb_formula(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.04045, c / 12.92, ((np.maximum(c, 0.0) + 0.055) / 1.055) ** 2.4).astype(np.float32)


_SRGB_TABLES: dict = {}


def _srgb_table(levels: int) -> np.ndarray:
    if levels not in _SRGB_TABLES:
        _SRGB_TABLES[levels] = _srgb_formula(np.arange(levels + 1, dtype=np.float32) / np.float32(levels))
    return _SRGB_TABLES[levels]


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(np.asarray(c, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1.0 / 2.4) - 0.055).astype(np.float32)


#: working spaces the warped EXRs can be written in: name -> (OpenImageIO / OCIO name,
#: MaterialX colorspace, USD ColorSpaceAPI name). Input textures decode to lin_rec709 first.
WORKING_SPACES = {
    "lin_rec709": ("lin_rec709", "lin_rec709", "lin_rec709_scene"),
    "acescg": ("acescg", "acescg", "lin_ap1_scene"),
    "lin_displayp3": ("lin_displayp3", "lin_displayp3", "lin_p3d65_scene"),
}

