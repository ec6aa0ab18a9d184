"""Files, once: content hashes, and writes that land whole or not at all (a temporary name
beside the destination, then one rename), for the small files usdmorph writes outside its
staged output (reports, summaries, pictures). The output stage and its textures have their
own staging and commit (``write/commit.py``)."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os


def hash_file(path: str, h=None):
    """Feed the bytes of ``path`` to ``h`` (a new SHA-256 when None) in 1 MiB blocks; returns it."""
    h = hashlib.sha256() if h is None else h
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h


def file_digest(path: str) -> str:
    """SHA-256 of the file's content, as hex."""
    return hash_file(path).hexdigest()


@contextlib.contextmanager
def atomic_path(path: str):
    """Yield a hidden temporary path beside ``path`` (same extension, so image writers pick the
    format from it); when the block succeeds it replaces ``path`` in one rename, and in every
    case nothing of it is left behind."""
    folder, base = os.path.split(os.path.abspath(path))
    stem, ext = os.path.splitext(base)
    tmp = os.path.join(folder, f".{stem}.{os.getpid()}.tmp{ext}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_json_atomic(path: str, data, sort_keys: bool = True) -> None:
    """``data`` as indented JSON (values it cannot encode as their ``str``), whole or not at all."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, sort_keys=sort_keys, default=str)
            f.write("\n")
