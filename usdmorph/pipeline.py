"""morph(): read -> shared UV map -> rasterise -> warp -> write, as named steps.

The one entry point for scripts; the CLI is a thin layer over it. Each step takes the options
group it needs (``options.py``) and returns a small frozen result; the math below the steps
(``build_shared_map``, ``warp_texture``, the kernels) takes explicit, documented parameters.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from . import channels
from . import report as reporting
from ._version import __version__
from .errors import OutputError, quote_path
from .files import write_json_atomic
from .material.keys import TextureSet, texture_set
from .mesh import triangulate
from .model import Image, MeshData, SharedUV, Triangulation
from .options import AnimationOptions, CorrespondenceOptions, MorphOptions, RunOptions, SharedUVOptions, TextureOptions
from .read import image_read
from .read.inputs import read_meshes
from .read.textures import atlas_side, read_colour
from .runtime import progress
from .runtime.isolate import DEFAULT_TIMEOUT_S, Child
from .runtime.schedule import Schedule
from .udim import tiles_used, udim_layout
from .write import commit, digest, schema
from .write.plan import correspondence_attributes, rel, stage_plan
from .write.usd_write import write_stage
from .write.verify import verify_staged

if TYPE_CHECKING:  # the steps' modules load in a thread while the reader child works (_preload)
    from .correspond.match import Match
    from .material.inputs import Channel
    from .warp.coverage import Coverage
    from .warp.transfer import Straddles

log = logging.getLogger("usdmorph")

#: the steps' modules (scipy, the compiled kernels), imported by ``_preload``
STEP_MODULES = ("usdmorph.correspond.match", "usdmorph.material.inputs", "usdmorph.shape.path",
                "usdmorph.uv.shared_map", "usdmorph.warp.coverage", "usdmorph.warp.gutter", "usdmorph.warp.resample",
                "usdmorph.warp.seams", "usdmorph.warp.transfer", "usdmorph.write.half", "usdmorph.write.textures")


@dataclass
class MorphResult:
    """What a morph produced: the output paths and the report (also written by ``--report``)."""

    output: str
    textures: list[str]
    report: dict = field(default_factory=dict)
    shared_uv: SharedUV | None = None


# --- what each step returns ---------------------------------------------------------------------

@dataclass(frozen=True)
class Inputs:
    """Both meshes (the target in the source's frame) and the source's triangulation. With a
    surface correspondence ``target`` is the target seen through the source's topology (its
    points at the source vertices' places, its UVs at the source's corners) and ``match`` the
    correspondence (the target as read, the seams' straddles, the figures)."""

    source: MeshData
    target: MeshData
    tris: Triangulation
    match: Match | None = None


@dataclass(frozen=True)
class Decoded:
    """Both colour textures decoded into one channel layout and the working space."""

    source: Image
    target: Image
    grids: dict  # role -> (columns, rows) of its UDIM mosaic, float64; (1, 1) for a plain texture
    tiles: tuple  # (source, target) one tile's (w, h)
    layout: str  # Y, YA, RGB or RGBA
    half: bool  # the EXRs are half floats
    opacity: bool  # the surface's opacity is the colour's alpha

    def released(self) -> Decoded:
        """The same, its pixels let go once both are warped (the writing needs only what they
        were: their paths, sizes and formats): shape-only views of one zero, no memory."""
        return replace(self, source=_shape_only(self.source), target=_shape_only(self.target))


def _shape_only(image: Image) -> Image:
    return replace(image, pixels=np.broadcast_to(np.float32(0.0), image.pixels.shape))


@dataclass(frozen=True)
class Shared:
    """The shared map and where its texels are: one atlas, or the UDIM tiles it was packed into."""

    uv: SharedUV
    size: int  # texels a side of the atlas, or of one tile
    used: tuple  # UDIM tiles written; () for one atlas
    grid: tuple  # (columns, rows) of the tiles' mosaic; (1, 1) for one atlas
    coverage: Coverage | None = None
    straddles: Straddles | None = None  # texels the target's map is read at one by one (a surface correspondence)


@dataclass(frozen=True)
class Shape:
    """The points' path: () for the two linear samples, else (time, points) at every kept frame."""

    samples: tuple = ()
    figures: dict = field(default_factory=dict)  # the path's figures for the report


@dataclass(frozen=True)
class RunState:
    """Where the run keeps its scratch files and its step timings, and the schedule that owns
    what it overlaps (``runtime/schedule.py``) with the verifier's process it started (early;
    None when the run is not isolated)."""

    scratch: str
    timer: progress.StepTimer
    schedule: Schedule
    verifier: Child | None = None
    threads: int = 0  # the kernels' threads on any thread of the run (0: all cores)


@dataclass(frozen=True)
class Warped:
    """Both colour textures in the shared map (straight colour) and the material's other inputs."""

    colour: dict  # "source" / "target" -> (h, w, c) float32
    extra: tuple  # material.inputs.Channel


# --- morph() -------------------------------------------------------------------------------------

def morph(source: str, target: str, output: str, options: MorphOptions | None = None, **keywords) -> MorphResult:
    """Morph the mesh in ``source`` into the one in ``target`` and write the stage ``output``.

    ``options`` (a ``MorphOptions``) and/or the CLI's long options as keywords
    (``frames=(1, 48)``, ``uv_blend=0.3``, ``texture_size=2048``; keywords win). Raises a
    ``UsdMorphError`` subclass for every problem with the inputs or the output; nothing is
    written unless every step succeeds.
    """
    o = (options or MorphOptions()).replace(**keywords) if keywords else (options or MorphOptions())
    state = digest.status(output, o) if o.run.skip_unchanged else "missing"
    if state == "stale":  # made by usdmorph from other inputs or options: replace it
        log.info("%s was made from other inputs or options: making it again", output)
        o = o.replace(force=True)
    if state == "current":
        return _skipped(output, o.run)
    named = [source, target, o.read.source_texture or "", o.read.target_texture or ""]
    commit.check_output(output, named, o.run.force)
    commit.check_side_outputs(o.run.report, o.run.debug_images)
    schema.register()
    created = commit.ensure_parent(output)
    done = False
    try:
        # the libraries' settings, the threads and the children of the run: all undone when it ends
        with Schedule() as schedule, commit.OutputLock(output, wait=o.run.wait_lock), \
                tempfile.TemporaryDirectory(prefix="usdmorph-") as scratch:
            schedule.enter(image_read.configured(o.run.threads))
            # under the lock: what another run wrote meanwhile, and what a killed run left
            commit.check_output(output, named, o.run.force)
            for name in commit.remove_stale_staging(output):
                log.info("removed %s, left by an interrupted run", name)
            result = _under_lock(source, target, output, o, scratch, schedule)
            done = True
            return result
    finally:
        if not done:
            commit.remove_if_empty(created)
        packing = sys.modules.get("usdmorph.uv.packing")
        if packing is not None:  # the run's xatlas atlases, kept a moment after their use
            packing.release()


#: the verifier starts seconds before its job: at a lower priority, so that meanwhile it takes
#: only what the steps leave idle (nice 10 gets about a tenth of a contended core)
VERIFIER_NICE = 10

def _preload() -> None:
    """Import the steps' modules (``STEP_MODULES``: scipy, the compiled kernels) while the reader
    child works. Only a head start: whatever fails here fails with its own message where a step
    needs it."""
    import importlib

    try:
        for name in STEP_MODULES:
            importlib.import_module(name)
    except Exception:  # noqa: BLE001 - see the docstring
        log.debug("preloading the steps' modules failed", exc_info=True)


def _skipped(output: str, run: RunOptions) -> MorphResult:
    log.info("%s is up to date (its inputs and options are unchanged): skipped", output)
    skipped = {"usdmorph": __version__, "output": output, "skipped": True, "job_digest": digest.recorded(output)[0]}
    if run.report:
        _write_report(run.report, skipped)
    return MorphResult(output=output, textures=[], report=skipped)


def _under_lock(source: str, target: str, output: str, o: MorphOptions, scratch: str, schedule: Schedule) -> MorphResult:
    """The steps, in order, under the output's lock."""
    timer = progress.StepTimer()
    # the reader is a child process: meanwhile this one loads what the steps after it need
    preload = schedule.start(_preload, name="usdmorph-preload")
    try:
        with timer.step("read_meshes", f"reading {source} and {target}"):
            src, tgt, notes = read_meshes(source, target, o.read, o.run, scratch)
    finally:
        preload.join()
    from . import _kernels

    schedule.enter(_kernels.threads(o.run.threads))  # the cap is per thread: the map's thread sets its own
    for note in notes:
        log.warning("%s", note)
    same = _same_input(src, tgt)
    src = bake_side(src, "source", o.textures, scratch, timer)
    if same and src.baked_from:  # one asset read twice (a self-morph): its bake is the source's
        reporting.log_parts("target", tgt)
        tgt = replace(tgt, uv=src.uv, texture=src.texture, material=src.material, looks=src.looks,
                      baked_from=src.baked_from)
    else:
        tgt = bake_side(tgt, "target", o.textures, scratch, timer)
    commit.check_output(output, [source, target, src.texture.resolved, tgt.texture.resolved], o.run.force)
    # the verifier's interpreter and libraries load while this process builds the shared map,
    # on the core that map leaves idle (not while the EXRs are encoded, which need both)
    verifier = schedule.own(Child("usdmorph.write.verify", nice=VERIFIER_NICE)) if o.run.isolate else None
    return _steps(output, o, RunState(scratch, timer, schedule, verifier, o.run.threads), src, tgt)


def _same_input(src: MeshData, tgt: MeshData) -> bool:
    """Both sides are one input read alike: the same layer, prim and variants, the same points
    and faces (after the target was put in the source's frame) and the same looks."""
    def ref(r):  # a colour the reader baked into the scratch folder: by what it was baked from
        return replace(r, resolved="") if r is not None and not r.authored else r

    def inputs(material):
        return tuple(replace(m, texture=ref(m.texture)) for m in material)

    return (os.path.realpath(src.layer) == os.path.realpath(tgt.layer) and src.prim_path == tgt.prim_path
            and src.variants == tgt.variants and ref(src.texture) == ref(tgt.texture)
            and inputs(src.material) == inputs(tgt.material) and len(src.looks) == len(tgt.looks)
            and all(ref(a.texture) == ref(b.texture) and inputs(a.material) == inputs(b.material)
                    and np.array_equal(a.faces, b.faces) for a, b in zip(src.looks, tgt.looks))
            and np.array_equal(src.points, tgt.points) and np.array_equal(src.face_counts, tgt.face_counts)
            and np.array_equal(src.face_indices, tgt.face_indices)
            and np.array_equal(src.uv.corners(), tgt.uv.corners()))


def bake_side(mesh: MeshData, role: str, o: TextureOptions, scratch: str, timer) -> MeshData:
    """A side whose faces wear several materials (GeomSubsets, several meshes) baked into one
    atlas of one colour texture and one texture per other input (``material/bake.py``)."""
    from .material.bake import bake_looks, needs_bake

    reporting.log_parts(role, mesh)
    if not needs_bake(mesh):
        return mesh
    what = f"{len(mesh.looks)} materials" if mesh.looks else "material (its textures read through a UV transform)"
    with timer.step(f"bake_{role}", f"baking the {role}'s {what} into one atlas"):
        return bake_looks(mesh, role, scratch, filter=o.filter)


def _steps(output: str, o: MorphOptions, run: RunState, src: MeshData, tgt: MeshData) -> MorphResult:
    """The steps after reading."""
    timer = run.timer
    inputs = correspond(src, tgt, o.match, timer)
    decoded, shared = decode_beside_shared_map(inputs, o, timer, run)
    with timer.step("rasterize", f"rasterising the shared map at {shared.grid[0] * shared.size}x"
                    f"{shared.grid[1] * shared.size}"):
        shared = rasterize_shared(inputs, shared, o.shared_uv)
    warped = warp_textures(inputs, decoded, shared, o.textures, timer)
    if not o.run.debug_images:  # the inputs' pictures are the only later use of their pixels
        decoded = decoded.released()  # 100 MB at 2048² RGB, 400 MB at 4096², not held while writing
    shape = shape_path(inputs, o.animation, timer)
    textures, job_digest = write_output(output, inputs, decoded, shared, warped, shape, o, run)
    written = [os.path.join(os.path.dirname(os.path.abspath(output)), textures.folder[2:], n) for n in textures.files()]
    if o.run.debug_images:
        with timer.step("debug_images", f"writing pictures to {o.run.debug_images}"):
            from .preview.debug_images import write_debug_images

            grids = {**decoded.grids, "shared": np.array(shared.grid, dtype=np.float64)}
            write_debug_images(o.run.debug_images, src, tgt, decoded.source, decoded.target, shared.uv, inputs.tris,
                               warped.colour, extra=warped.extra, grids=grids,
                               target_tris=triangulate(tgt.face_counts) if inputs.match else None, match=inputs.match)
    result = reporting.morph_report(output, inputs, decoded, shared, warped, textures, o, written)
    result.update(timings_s=timer.times, job_digest=job_digest, path=shape.figures,
                  correspondence=inputs.match.figures if inputs.match else {"method": "index"})
    if o.run.report:
        _write_report(o.run.report, result)
    return MorphResult(output=output, textures=written, report=result, shared_uv=shared.uv)


# --- the steps ----------------------------------------------------------------------------------

def correspond(src: MeshData, tgt: MeshData, o: CorrespondenceOptions, timer) -> Inputs:
    """Vertex k to vertex k (``index``), or each source vertex's place on the target's surface
    (``surface``: aligned, fitted, projected, landmarks met), the target then seen through the
    source's topology."""
    from .correspond.match import resolve, surface_match
    tris = triangulate(src.face_counts)
    if resolve(o.correspondence, o.landmarks, src, tgt) == "index":
        return Inputs(src, tgt, tris)
    from .correspond.match import pair_parts, surface_match_parts

    poor = "warn" if o.accept_poor_match else "refuse"
    paired = None if o.landmarks else pair_parts(src, tgt, poor)
    pairs, whole = paired if paired else (None, None)
    what = f"with {o.landmarks}" if o.landmarks else (f"mesh by mesh ({len(pairs)} pairs)" if pairs else "automatically")
    with timer.step("correspond", f"fitting the source onto the target's surface {what}"):
        if pairs:
            wrapped, match = surface_match_parts(src, tgt, pairs, progress=lambda k: progress.note(f"fitting: {k}"),
                                                 poor=poor, start=whole, tolerance=o.end_tolerance, regions=o.regions)
        else:
            wrapped, match = surface_match(src, tgt, tris.corners, o.landmarks,
                                           progress=lambda k: progress.note(f"fitting: step {k}"), poor=poor,
                                           tolerance=o.end_tolerance, regions=o.regions)
    reporting.log_correspondence(match.figures)
    return Inputs(src, wrapped, tris, match)


def decode_textures(inputs: Inputs, o: TextureOptions, between=None) -> Decoded:
    """Both colour textures decoded (UDIM tiles as one mosaic), in one channel layout (colour if
    either is, alpha if either has it) and the working space, where all filtering happens.
    ``between()``, when given, is called after the first (it may raise to stop the second)."""
    tris = inputs.tris
    (src_img, src_grid, src_tile), (tgt_img, tgt_grid, tgt_tile) = (
        _then(read_colour(mesh.texture, mesh.uv.corners()[tris.corners]), between if k == 0 else None)
        for k, mesh in enumerate((inputs.source, inputs.target)))
    half = o.half
    if half is None:  # half floats unless an input holds more precision than they keep
        half = image_read.fits_half(src_img) and image_read.fits_half(tgt_img)
    layout = channels.common_layout(src_img.channels, tgt_img.channels)
    src_img, tgt_img = (replace(img, pixels=channels.conform(img.pixels, img.channels, layout), channels=layout)
                        for img in (src_img, tgt_img))
    if o.working_space != "lin_rec709":
        src_img = replace(src_img, pixels=image_read.to_working_space(src_img.pixels, o.working_space, layout))
        tgt_img = replace(tgt_img, pixels=image_read.to_working_space(tgt_img.pixels, o.working_space, layout))
    opacity = channels.has_alpha(layout) and (inputs.source.texture.opacity_from_alpha
                                              or inputs.target.texture.opacity_from_alpha)
    grids = {"source": np.array(src_grid, dtype=np.float64), "target": np.array(tgt_grid, dtype=np.float64)}
    return Decoded(src_img, tgt_img, grids, (src_tile, tgt_tile), layout, half, opacity)


def _then(value, after):
    if after is not None:
        after()
    return value


def decode_beside_shared_map(inputs: Inputs, o: MorphOptions, timer, run: RunState) -> tuple[Decoded, Shared]:
    """The shared map built on a thread of the run's schedule while this thread decodes the
    textures (the map's kernels, OpenImageIO and numpy's large operations release the GIL; the
    map needs only the textures' sizes, read from their headers), so that what a decoder prints
    on fd 2 is caught where the run was called. A map that fails stops the decoding after the
    texture it is on; a decode that fails (or Ctrl-C) ends the run once the map's step ends.
    Where a header cannot be read, decoding goes first, alone, and says why."""
    tiles = _tile_sizes(inputs)
    if tiles is None:
        with timer.step("read_textures", "decoding textures"):
            decoded = decode_textures(inputs, o.textures)
        return decoded, build_shared(inputs, decoded.tiles, o.shared_uv, timer)

    def build():
        from . import _kernels

        with _kernels.threads(run.threads):  # the cap is per thread
            return build_shared(inputs, tiles, o.shared_uv, timer)

    def stop_if_the_map_failed():
        if mapping.done():
            mapping.result()  # raises its error; a map that is done is taken again below

    log.info("decoding textures beside the shared map")
    mapping = run.schedule.start(build, name="usdmorph-shared-map")
    t0 = time.perf_counter()
    with image_read.decoding_aside():  # one core for the decoders, the other for the map
        decoded = decode_textures(inputs, o.textures, between=stop_if_the_map_failed)
    timer.times["read_textures"] = round(time.perf_counter() - t0, 4)
    shared = mapping.result()
    if decoded.tiles != tiles:  # the header and the decoded image disagree (a data window): map again
        shared = build_shared(inputs, decoded.tiles, o.shared_uv, timer)
    return decoded, shared


def _tile_sizes(inputs: Inputs):
    """((w, h), (w, h)): one tile of each colour texture, from its header; None where a header
    cannot be read (decoding then reports it)."""
    out = []
    for mesh in (inputs.source, inputs.target):
        ref = mesh.texture
        path = ref.udim_tiles[0][1] if ref.udim_tiles else ref.resolved
        try:
            out.append(image_read.image_size(path))
        except Exception:  # noqa: BLE001 - any failure here is decode_textures' to report
            return None
    return tuple(out)


def build_shared(inputs: Inputs, tiles, o: SharedUVOptions, timer) -> Shared:
    """The shared UV map at the output's size: one atlas of about the inputs' texels, or as many
    UDIM tiles as the inputs have, each the size of their tiles (``tiles``: one tile's (w, h)
    of each input's colour texture)."""
    from .uv.shared_map import build_shared_map
    src, tgt = inputs.source, inputs.target
    src_tile, tgt_tile = tiles
    if o.udim_out:
        tiles = o.udim_tiles or max(len(src.texture.udim_tiles) or 1, len(tgt.texture.udim_tiles) or 1)
        size = o.texture_size or max(*src_tile, *tgt_tile)
    else:  # a UDIM input's tiles share one atlas: as many texels as they hold, rounded up to a square
        tiles = 0
        size = o.texture_size or max(atlas_side(src_tile, src.texture), atlas_side(tgt_tile, tgt.texture))
    with timer.step("shared_uv", f"building the shared UV map ({o.uv_method}, blend {o.uv_blend:g}"
                    + (f", over {tiles} UDIM tiles)" if tiles else ")")):
        # a surface correspondence: the target's UVs at the source's corners jump across its seams,
        # so the shared map is the source's own, repacked (no fold or overlap it does not have)
        shared = build_shared_map(src.uv, src.uv if inputs.match else tgt.uv, inputs.tris, src.points, tgt.points,
                                  src.face_indices,
                                  method=o.uv_method, blend=o.uv_blend, size=size, padding=o.padding,
                                  input_sizes=(src_tile, tgt_tile), tiles=tiles)
    reporting.log_shared_map(shared, o.uv_method)
    # UDIM output: the tiles the charts were packed into, warped side by side as one mosaic
    used = tiles_used(shared.corners()[inputs.tris.corners]) if tiles else ()
    if tiles and len(used) < tiles:
        log.info("the charts fill %d of %d UDIM tiles: at a larger scale the longest chart would not fit in one tile "
                 "(charts are never shrunk on their own or split)", len(used), tiles)
    return Shared(uv=shared, size=size, used=used, grid=udim_layout(used))


def rasterize_shared(inputs: Inputs, shared: Shared, o: SharedUVOptions) -> Shared:
    """Where every output texel lands in the shared map, with the seam-aware gutter."""
    from .uv.packing import default_padding
    from .warp.coverage import compute_coverage
    from .warp.seams import find_seams
    from .warp.transfer import straddle_texels
    tris, uv = inputs.tris, shared.uv
    shared_tri = uv.corners()[tris.corners] / np.array(shared.grid, dtype=np.float64)
    seams = find_seams(inputs.source.face_indices[tris.corners], uv.corner_index[tris.corners])
    if inputs.source.looks:  # not across the edges where the source's materials meet
        from .material.bake import face_looks

        seams = seams.within(face_looks(inputs.source)[tris.face])
    reach = uv.quality.get("padding_texels") or (default_padding(shared.size) if o.padding is None else o.padding)
    raster = (shared.grid[0] * shared.size, shared.grid[1] * shared.size)
    coverage = compute_coverage(shared_tri, raster, seams=seams, reach=max(float(reach), 2.0))
    straddles = None
    if inputs.match is not None:
        straddles = straddle_texels(coverage, inputs.match, inputs.source.face_indices[tris.corners])
    return replace(shared, coverage=coverage, straddles=straddles)


def warp_textures(inputs: Inputs, decoded: Decoded, shared: Shared, o: TextureOptions, timer) -> Warped:
    """Both colour textures, then the material's other inputs, warped into the shared map."""
    from .warp.gutter import unpremultiply
    from .warp.resample import warp_texture
    colour = {}
    with timer.step("warp", "warping both textures into the shared map"):
        for role, mesh, img in (("source", inputs.source, decoded.source), ("target", inputs.target, decoded.target)):
            # premultiplied in, straight out (usdmorph.channels)
            progress.note(f"warping the {role} texture")
            input_tri = mesh.uv.corners()[inputs.tris.corners] / decoded.grids[role]  # UDIM space -> the mosaic
            at = _at_texels(shared, decoded.grids[role]) if role == "target" else None
            premultiplied = warp_texture(img.pixels, shared.coverage, input_tri, wrap=mesh.texture.wrap, filter=o.filter,
                                         at_texels=at)
            colour[role] = unpremultiply(premultiplied, decoded.layout)
    return Warped(colour=colour, extra=tuple(_warp_inputs(inputs, decoded, shared, o, timer)))


def _at_texels(shared: Shared, grid) -> tuple | None:
    """The straddling texels and the target's st there, in the mosaic's space."""
    if shared.straddles is None:
        return None
    return shared.straddles.texels, shared.straddles.st / grid


def _warp_inputs(inputs: Inputs, decoded: Decoded, shared: Shared, o: TextureOptions, timer) -> list[Channel]:
    from .material.inputs import morph_channels
    from .warp.transfer import normal_turns

    src, tgt = inputs.source, inputs.target
    if not (src.material or tgt.material):
        return []
    named = sorted({m.name for m in (*src.material, *tgt.material)})
    with timer.step("warp_inputs", f"morphing the material's other inputs: {', '.join(named)}"):
        shared_st = shared.uv.corners()[inputs.tris.corners]
        per_texel = None
        if shared.straddles is not None:  # the target's normals at straddling texels: its own frames there
            end_tri = tgt.points[src.face_indices[inputs.tris.corners]]
            per_texel = (shared.straddles, normal_turns(shared.straddles, inputs.match, end_tri, shared_st))
        extra = morph_channels(src, tgt, shared.coverage, inputs.tris.corners, o.filter, o.working_space, shared_st,
                               target_texels=per_texel)
    if decoded.opacity and any(ch.name == "opacity" for ch in extra):
        # one side's opacity is its colour texture's alpha, the other's its own input: one
        # network input cannot take both; the alpha (A = 1 where a side has none) wins
        log.warning("the opacity is the colour texture's alpha on one side and inputs:opacity on the other; "
                    "the morph takes it from the alpha (1 where a texture has none)")
        extra = [ch for ch in extra if ch.name != "opacity"]
    return extra


def shape_path(inputs: Inputs, o: AnimationOptions, timer) -> Shape:
    """The points at every frame on the rotation-aware path (``--interpolation arap``), thinned
    to the samples USD's linear interpolation cannot stand in for; linear: two samples."""
    from .shape.path import ArapPath, is_closed, path_figures, thin_samples
    src, tgt = inputs.source, inputs.target
    if o.interpolation == "linear":
        return Shape(figures={"interpolation": "linear", "samples": 2})
    start, end = o.frames
    with timer.step("shape_path", f"interpolating the shape as rigidly as possible over frames {start:g}-{end:g}"):
        tris = src.face_indices[inputs.tris.corners]
        path = ArapPath(src.points, tgt.points, tris)  # one face deformation: the path and the count below
        samples = path.samples(start, end)
        both = np.concatenate([src.points, tgt.points])
        diagonal = float(np.linalg.norm(both.max(axis=0) - both.min(axis=0))) if len(both) else 0.0
        kept = thin_samples(samples, o.path_tolerance * diagonal)
        figures = path_figures(kept, tris, is_closed(tris))
        inverted = np.nonzero(path.deformation.inverted)[0]
    faces = sorted({int(f) for f in inputs.tris.face[inverted]})
    if faces:
        log.warning("the target turns %d faces of the source inside out (faces %s%s): the path passes through them "
                    "flat", len(faces), ", ".join(map(str, faces[:10])), " ..." if len(faces) > 10 else "")
    figures.update(interpolation="arap", samples=len(kept), frames_in_range=len(samples),
                   tolerance=o.path_tolerance, target_inverted_faces={"count": len(faces), "faces": faces[:100]})
    return Shape(samples=tuple(kept), figures=figures)


def write_output(output: str, inputs: Inputs, decoded: Decoded, shared: Shared, warped: Warped, shape: Shape,
                 o: MorphOptions, run: RunState) -> tuple[TextureSet, str]:
    """Name the textures, stage them and the stage, verify them in a fresh process, commit in
    one rename. Returns the texture set (with its folder) and the job digest on the stage."""
    from .write.textures import write_textures

    src, timer = inputs.source, run.timer
    textures = texture_set(*o.animation.frames, o.animation.fallback_keys,
                           [ch.name for ch in warped.extra if ch.textured], shared.used, decoded.layout, decoded.opacity)
    files = textures.files()
    bytes_per = (2 if decoded.half else 4) * (4 / 3 if o.textures.tiled else 1)  # a MIP pyramid adds a third
    commit.check_free_space(output, int(len(files) * shared.size * shared.size * len(decoded.layout) * bytes_per)
                            + 64 * (len(src.points) + len(src.face_indices)) + (1 << 20))
    exr = replace(o.textures, half=decoded.half)
    verifier = run.verifier
    with commit.Staging(output) as staging:
        with timer.step("write", f"writing {output} and {len(files)} EXRs"):
            sources = {"source": decoded.source.path, "target": decoded.target.path}
            write_textures(staging, textures, warped.colour, sources, warped.extra, shared.grid, shared.size, exr)
            textures = replace(textures, folder=staging.seal_textures())
            plan = stage_plan(output, src, inputs.target, shared.uv, textures, o, warped.extra, shape.samples)
            if inputs.match is not None:
                plan.provenance.update(correspondence_attributes(inputs.match.figures))
            read = digest.files_read(src, inputs.target, run.scratch, o.match.landmarks, o.match.regions)
            job_digest = digest.job_digest(read, o)
            out_dir = os.path.dirname(os.path.abspath(output))
            plan.provenance[digest.DIGEST_ATTR] = job_digest
            plan.provenance[digest.INPUTS_ATTR] = [rel(f, out_dir) for f in read]
            write_stage(staging.stage_path, plan)
        with timer.step("verify", "verifying the written files in a fresh process"):
            staged = [os.path.join(staging.texture_dir, n) for n in files]
            check = dict(stage_path=staging.stage_path, textures=staged, size=(shared.size, shared.size),
                         samples=0 if plan.encoding == "blendshape" else len(plan.samples()),
                         meshes=len(src.parts) or 1)
            if verifier is not None:
                check["threads"] = o.run.threads  # a fresh process: OpenEXR's default is one thread
                verifier.call("verify_staged", check, what="verifying", path=output,
                             timeout=o.run.read_timeout or DEFAULT_TIMEOUT_S)
            else:
                verify_staged(**check)
        staging.commit()
    return textures, job_digest


def _write_report(path: str, data: dict) -> None:
    try:
        write_json_atomic(path, data)
    except OSError as exc:  # checked before the run (commit.check_side_outputs): changed since
        raise OutputError(f"cannot write the report {quote_path(path)}: {exc.strerror}; choose another --report path.") from None
