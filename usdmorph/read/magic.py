"""What a file's first bytes say it is, for messages about files whose name says otherwise."""

from __future__ import annotations

# (leading bytes, format name as OpenImageIO / USD call it, words for a message)
MAGIC = (
    (b"PXR-USDC", "usdc", "a usdc crate"),
    (b"#usda", "usda", "usda text"),
    (b"PK\x03\x04", "usdz", "a zip/usdz archive"),
    (b"\x89PNG", "png", "a PNG image"),
    (b"v/1\x01", "openexr", "an OpenEXR image"),
    (b"\xff\xd8\xff", "jpeg", "a JPEG image"),
    (b"II*\x00", "tiff", "a TIFF image"),
    (b"MM\x00*", "tiff", "a TIFF image"),
)


def file_kind(path: str) -> tuple[str, str] | None:
    """(format, words) of the file at ``path`` from its first bytes, or None if unknown."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError:
        return None
    for magic, fmt, words in MAGIC:
        if head.startswith(magic):
            return fmt, words
    return None


def mismatch(path: str, expected: str | None, unknown: str = "") -> str:
    """' (its bytes are a PNG image)' when the content is not the ``expected`` format;
    ``unknown`` when the bytes match no known format."""
    kind = file_kind(path)
    if kind is None:
        return unknown
    return f" (its bytes are {kind[1]})" if expected and kind[0] != expected else ""
