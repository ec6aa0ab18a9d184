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


def unpremultiply(pixels: np.ndarray, layout: str) -> np.ndarray:
    """(h, w, c) premultiplied -> straight, alpha clamped to [0, 1] (sharp filters overshoot).
    Fully transparent texels have no colour of their own: they take the straight colour of the
    nearest texel that has some alpha, so a renderer's own filtering at a cut-out's edge does
    not pull in black."""
    if not has_alpha(layout):
        return pixels
    from .warp import dilate_gutter

    alpha = np.clip(pixels[..., -1:], 0.0, 1.0)
    seen = alpha[..., 0] > TRANSPARENT
    colour = np.where(seen[..., None], pixels[..., :-1] / np.maximum(alpha, TRANSPARENT), 0.0).astype(np.float32)
    if seen.any() and not seen.all():
        dilate_gutter(colour, seen)
    return np.ascontiguousarray(np.concatenate([colour, alpha], axis=2), dtype=np.float32)


def display_rgb(pixels: np.ndarray, layout: str, premultiplied: bool = True) -> np.ndarray:
    """(h, w, 3) straight colour for a picture (alpha dropped, grey repeated)."""
    if has_alpha(layout):
        pixels = (unpremultiply(pixels, layout) if premultiplied else pixels)[..., :-1]
    return np.repeat(pixels, 3, axis=2) if pixels.shape[2] == 1 else pixels[..., :3]
