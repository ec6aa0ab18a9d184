"""The read step: both inputs read in a child process (``runtime/isolate.py``), so a layer
that crashes or hangs the USD library ends as an error naming it, never as a crash of the run."""

from __future__ import annotations

import logging
import os

from ..errors import UsdMorphError, quote_path
from ..model import MeshData
from ..runtime.isolate import read_budget, run_isolated

log = logging.getLogger("usdmorph")

#: what the child runs: ``read/usd_mesh.read_inputs``
READER = ("usdmorph.read.usd_mesh", "read_inputs")


def read_meshes(source: str, target: str, read, run, scratch: str) -> tuple[MeshData, MeshData, list[str]]:
    """(source mesh, target mesh in the source's frame, USD's notes). ``read``: the run's
    ``ReadOptions``; ``run``: its ``RunOptions`` (isolate, timeout, memory cap)."""
    kwargs = dict(source=source, target=target, source_prim=read.source_prim, target_prim=read.target_prim,
                  time=read.time, uv_primvar=read.uv_primvar, source_texture=read.source_texture,
                  target_texture=read.target_texture, source_colorspace=read.source_colorspace,
                  target_colorspace=read.target_colorspace, scratch=scratch)
    if not run.isolate:
        from .usd_mesh import read_inputs

        return read_inputs(**kwargs)
    seconds, memory_mb = read_budget([source, target])
    timeout = seconds if run.read_timeout is None else run.read_timeout
    memory_mb = memory_mb if run.read_memory_mb is None else run.read_memory_mb
    log.debug("reading with a budget of %g s and %d MiB of address space", timeout, memory_mb)
    return _read_isolated(kwargs, timeout, memory_mb)


def _read_isolated(kwargs: dict, timeout: float, memory_mb: int | None):
    """Read both inputs in a child; when it crashes or hangs on two different files, read the
    source alone once more, so the message names the file that did it."""
    source, target = kwargs["source"], kwargs["target"]
    same = os.path.realpath(source) == os.path.realpath(target)
    which = source if same else f"{source}' and '{target}"
    try:
        return run_isolated(*READER, kwargs, what="reading", path=which, timeout=timeout, memory_mb=memory_mb)
    except UsdMorphError as exc:
        if same or not getattr(exc, "child_failure", False):
            raise
        first = exc
    probe = dict(kwargs, target=source, target_prim=kwargs["source_prim"], target_texture=kwargs["source_texture"])
    try:
        run_isolated(*READER, probe, what="reading", path=source, timeout=timeout, memory_mb=memory_mb)
    except UsdMorphError as exc:
        if getattr(exc, "child_failure", False):
            raise exc from None
    raise type(first)(first.message.replace(f"'{which}'", quote_path(target))) from None
