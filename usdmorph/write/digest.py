"""What a morph was made from, as one digest: the bytes of every file it read and the options
that shape its result. Recorded on the output (``usdmorph:job:digest``, ``usdmorph:job:inputs``)
so a batch can skip a row whose output is already what it would make again.

Files are hashed by content (SHA-256), in the order they are listed, so moving or touching an
input changes nothing, editing it changes the digest. The options hashed are the option table's
``digest=True`` ones (``usdmorph/options.py``): those that shape the result, not ``force``,
``report``, ``debug_images``, ``threads``, timeouts, locks or the texture overrides' paths (their
content is hashed with the other files); the usdmorph version is in.
"""

from __future__ import annotations

import hashlib
import json
import os

from .._version import __version__
from ..files import file_digest
from ..model import MeshData
from ..options import MorphOptions

DIGEST_ATTR = "usdmorph:job:digest"
INPUTS_ATTR = "usdmorph:job:inputs"


def job_digest(files: list[str], options: MorphOptions) -> str:
    """SHA-256 over the version, the options that shape the result (``MorphOptions.digest_fields``:
    the table's ``digest=True`` options) and each file's content digest."""
    h = hashlib.sha256()
    h.update(f"usdmorph {__version__}\0".encode())
    h.update(json.dumps(options.digest_fields(), sort_keys=True, default=str).encode() + b"\0")
    for path in files:
        h.update(file_digest(path).encode() + b"\0")
    return h.hexdigest()


def files_read(src: MeshData, tgt: MeshData, scratch: str, landmarks: str | None = None,
               regions: str | None = None) -> list[str]:
    """Every file the morph read, once each, in a fixed order: the two layers, then each
    texture (every UDIM tile) of the colour and the other inputs (of every material a baked side
    wears), then the landmarks and a regions file (``regions`` other than auto or off). A
    texture inside a .usdz is covered by its package (the layer)."""
    files = []
    for mesh in (src, tgt):
        refs = [mesh.texture] + [m.texture for m in mesh.material if m.texture is not None] + list(mesh.baked_from)
        files.append(mesh.layer)
        for ref in refs:
            files += [p for _t, p in ref.udim_tiles] if ref.udim_tiles else [ref.resolved]
    if landmarks:
        files.append(landmarks)
    if regions and regions not in ("auto", "off"):
        files.append(regions)
    scratch = os.path.abspath(scratch) + os.sep
    out, seen = [], set()
    for f in map(os.path.abspath, files):
        if f not in seen and not f.startswith(scratch) and os.path.isfile(f):
            seen.add(f)
            out.append(f)
    return out


def recorded(output: str) -> tuple[str, list[str]] | None:
    """(digest, input files as absolute paths) recorded on an existing output, or None when it
    has none or cannot be read."""
    from ..read.usd_stage import job_record

    return job_record(output, DIGEST_ATTR, INPUTS_ATTR)


def status(output: str, options: MorphOptions) -> str:
    """What an existing ``output`` is to a run with ``options``: "missing"; "current" (it
    records the digest its inputs and options give now); "stale" (made by usdmorph from other
    inputs or options, or an input is gone); "foreign" (no digest: not made by usdmorph, or by
    a version before digests)."""
    if not os.path.lexists(output):
        return "missing"
    rec = recorded(output) if os.path.isfile(output) else None
    if rec is None:
        return "foreign"
    digest, files = rec
    try:
        return "current" if job_digest(files, options) == digest else "stale"
    except OSError:  # an input is gone
        return "stale"


def up_to_date(output: str, options: MorphOptions) -> bool:
    return status(output, options) == "current"
