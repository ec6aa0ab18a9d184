"""What a morph was made from, as one digest: the bytes of every file it read and the options
that shape its result. Recorded on the output (``usdmorph:job:digest``, ``usdmorph:job:inputs``)
so a batch can skip a row whose output is already what it would make again.

Files are hashed by content (SHA-256), in the order they are listed, so moving or touching an
input changes nothing, editing it changes the digest. Options that do not change the result
(``force``, ``report``, ``debug_images``, ``threads``, timeouts, locks) are left out; the
usdmorph version is in.
"""

from __future__ import annotations

import hashlib
import json
import os

from . import __version__

#: morph() arguments that change nothing in what is written
#: (the texture overrides are files: their content is in the digest, not their paths)
NOT_IN_RESULT = frozenset({"source", "target", "output", "force", "skip_unchanged", "debug_images", "report", "threads", "read_timeout",
                           "read_memory_mb", "wait_lock", "isolate", "source_texture", "target_texture"})

DIGEST_ATTR = "usdmorph:job:digest"
INPUTS_ATTR = "usdmorph:job:inputs"


def file_digest(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def result_options(options: dict) -> dict:
    """The options that shape the result, in one canonical form (frames as two floats)."""
    out = {k: v for k, v in options.items() if k not in NOT_IN_RESULT}
    frames = out.get("frames")
    if isinstance(frames, str):
        a, _, b = frames.partition(":")
        try:
            out["frames"] = [float(a), float(b)]
        except ValueError:
            pass
    elif frames is not None:
        out["frames"] = [float(frames[0]), float(frames[1])]
    return out


def job_digest(files: list[str], options: dict) -> str:
    """SHA-256 over the version, the result options and each file's content digest."""
    h = hashlib.sha256()
    h.update(f"usdmorph {__version__}\0".encode())
    h.update(json.dumps(result_options(options), sort_keys=True, default=str).encode() + b"\0")
    for path in files:
        h.update(file_digest(path).encode() + b"\0")
    return h.hexdigest()


def recorded(output: str) -> tuple[str, list[str]] | None:
    """(digest, input files as absolute paths) recorded on an existing output, or None when it
    has none or cannot be read."""
    from .usd_read import job_record

    return job_record(output, DIGEST_ATTR, INPUTS_ATTR)


def status(output: str, options: dict) -> str:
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


def up_to_date(output: str, options: dict) -> bool:
    return status(output, options) == "current"
