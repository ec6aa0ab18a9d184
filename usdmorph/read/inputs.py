"""The read step: both inputs read in a child process (``runtime/isolate.py``), so a layer
that crashes or hangs the USD library ends as an error naming it, never as a crash of the run."""

from __future__ import annotations

import logging
import os

from ..errors import UsdMorphError, quote_path
from ..model import MeshData
from ..options import variants_for
from ..runtime.isolate import Child, read_budget, run_isolated

log = logging.getLogger("usdmorph")

#: what the child runs: ``read/usd_mesh.read_inputs``
READER = ("usdmorph.read.usd_mesh", "read_inputs")

#: a reader child started ahead (``start_reader``), waiting for its job
_ahead: list[Child] = []


def start_reader() -> None:
    """Start the reader's child process now, so its interpreter and the USD library load while
    this process imports the pipeline and takes the output's lock (the command line calls it
    once it has parsed the options). The next ``read_meshes`` gives it its job; a child never
    given one ends when this process does (its job's pipe closes)."""
    if not _ahead:
        _ahead.append(Child(READER[0]))


def _take_ahead() -> Child | None:
    return _ahead.pop() if _ahead else None


def drop_reader() -> None:
    """End a reader child that ``start_reader`` started and no read took (the run was refused
    or skipped before reading), so a process that calls the command line again and again
    (a TD's session) keeps no idle child with USD loaded."""
    ahead = _take_ahead()
    if ahead is not None:
        ahead.close()


def read_meshes(source: str, target: str, read, run, scratch: str) -> tuple[MeshData, MeshData, list[str]]:
    """(source mesh, target mesh in the source's frame, USD's notes). ``read``: the run's
    ``ReadOptions``; ``run``: its ``RunOptions`` (isolate, timeout, memory cap)."""
    kwargs = dict(source=source, target=target, source_prim=read.source_prim, target_prim=read.target_prim,
                  time=read.time, uv_primvar=read.uv_primvar, source_texture=read.source_texture,
                  target_texture=read.target_texture, source_colorspace=read.source_colorspace,
                  target_colorspace=read.target_colorspace, scratch=scratch,
                  source_variants=variants_for(read, "source"), target_variants=variants_for(read, "target"))
    ahead = _take_ahead()
    if not run.isolate:
        if ahead is not None:
            ahead.close()
        from .usd_mesh import read_inputs

        return read_inputs(**kwargs)
    seconds, memory_mb = read_budget([source, target])
    timeout = seconds if run.read_timeout is None else run.read_timeout
    memory_mb = memory_mb if run.read_memory_mb is None else run.read_memory_mb
    log.debug("reading with a budget of %g s and %d MiB of address space", timeout, memory_mb)
    return _read_isolated(kwargs, timeout, memory_mb, ahead)


def _read_isolated(kwargs: dict, timeout: float, memory_mb: int | None, ahead: Child | None = None):
    """Read both inputs in a child (``ahead`` when one was started early); when it crashes or
    hangs on two different files, read the source alone once more, so the message names the
    file that did it."""
    source, target = kwargs["source"], kwargs["target"]
    same = os.path.realpath(source) == os.path.realpath(target)
    which = source if same else f"{source}' and '{target}"
    try:
        with ahead or Child(READER[0]) as child:
            return child.call(READER[1], kwargs, what="reading", path=which, timeout=timeout, memory_mb=memory_mb)
    except UsdMorphError as exc:
        if same or not getattr(exc, "child_failure", False):
            raise
        first = exc
    probe = dict(kwargs, target=source, target_prim=kwargs["source_prim"], target_texture=kwargs["source_texture"],
                 target_variants=kwargs.get("source_variants", ()))
    try:
        run_isolated(*READER, probe, what="reading", path=source, timeout=timeout, memory_mb=memory_mb)
    except UsdMorphError as exc:
        if getattr(exc, "child_failure", False):
            raise exc from None
    raise type(first)(first.message.replace(f"'{which}'", quote_path(target))) from None
