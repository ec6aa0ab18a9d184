"""Read back what was written, in a fresh process (no cached layers, no shared state)."""

from __future__ import annotations

import contextlib
import os

from ..read import image_read
from . import image_write
from .usd_write import verify_stage


def verify_staged(stage_path: str, textures: list[str], size: tuple[int, int], samples: int = 2,
                  threads: int | None = None, meshes: int = 1) -> None:
    """The staged stage opens, holds its ``meshes`` morph meshes with ``samples`` points samples, resolves
    every asset it names, and every EXR decodes whole at ``size``; raises ``WriteError``
    otherwise. ``threads``: the decoders' threads (0: all cores), set in a fresh process."""
    with image_read.configured(threads or 0) if threads is not None else contextlib.nullcontext():
        verify_stage(stage_path, samples, os.path.dirname(textures[0]) if textures else None, expect_meshes=meshes)
        for path in textures:
            image_write.verify_exr(path, size)


def before_job() -> None:
    """In the verifier child, before its job: USD's registries, with usdmorph's schema."""
    from .schema import register

    register()
