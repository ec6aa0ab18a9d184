"""morph(): read -> shared UV map -> warp textures -> write the stage.

The one entry point for scripts; the CLI is a thin layer over it.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
import time
from dataclasses import dataclass, field, replace

import numpy as np

from . import __version__, channels, commit, digest, image_io, progress, schema, usd_read
from .errors import InputError, UsageError, UsdMorphError, quote_path
from .mesh import triangulate
from .isolate import DEFAULT_TIMEOUT_S, run_isolated
from .model import Image, MeshData, SharedUV
from .pictures import draw_uv_layout, side_by_side
from .material import morph_channels
from .udim import TILE_TOKEN, read_mosaic, tile_files, tiles_used, udim_layout
from .usd_shade import InputShading, ShadingPlan, fallback_key_times
from .usd_write import StagePlan, write_stage
from .verify import verify_staged
from .shared_map import DEFAULT_UV_METHOD, UV_METHODS, build_shared_map
from .packing import default_padding
from .seams import find_seams
from .warp import FILTERS, compute_coverage, cross_fade, normalise, set_threads, warp_texture

log = logging.getLogger("usdmorph")

MAX_TEXTURE_SIZE = 16384


@dataclass
class MorphResult:
    """What a morph produced: the output paths and the report (also written by ``--report``)."""

    output: str
    textures: list[str]
    report: dict = field(default_factory=dict)
    shared_uv: SharedUV | None = None


def parse_frames(text: str) -> tuple[float, float]:
    """'START:END' -> (start, end); START < END."""
    try:
        a, b = text.split(":")
        start, end = float(a), float(b)
    except ValueError:
        raise UsageError(f"--frames {text!r} is not START:END; write it like 1:48.") from None
    if not (np.isfinite(start) and np.isfinite(end)) or end <= start:
        raise UsageError(f"--frames {text!r} must have START < END; write it like 1:48.")
    return start, end


class _Timer:
    def __init__(self):
        self.times: dict[str, float] = {}

    def step(self, name: str, message: str):
        log.info(message)
        progress.advance(message)
        return _Step(self, name)


class _Step:
    def __init__(self, timer: _Timer, name: str):
        self.timer, self.name = timer, name

    def __enter__(self):
        self.t0 = time.perf_counter()

    def __exit__(self, *exc):
        self.timer.times[self.name] = round(time.perf_counter() - self.t0, 4)


def _rel(path: str, start_dir: str) -> str:
    try:
        return os.path.relpath(os.path.abspath(path), start_dir).replace(os.sep, "/")
    except ValueError:  # another drive
        return os.path.abspath(path)


def _rel_name(texture, start_dir: str) -> str:
    """A texture's name for the record: relative to the output when it is a plain file."""
    if texture.identifier and texture.identifier != texture.resolved:
        return texture.identifier  # inside a package: 'scene.usdz[tex.png]'
    return _rel(texture.resolved, start_dir)


def morph_options(**kwargs) -> dict:
    """morph()'s keyword arguments with its defaults filled in (what a run with ``kwargs``
    uses, and what its job digest is computed from); unknown names raise ``UsageError``."""
    import inspect

    params = inspect.signature(morph).parameters
    unknown = sorted(set(kwargs) - set(params))
    if unknown:
        raise UsageError(f"unknown morph option{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}; "
                         "see usdmorph morph --help for the names (dashes become underscores).")
    out = {k: p.default for k, p in params.items() if p.default is not inspect.Parameter.empty}
    out.update(kwargs)
    return out


def _read_isolated(kwargs: dict, timeout: float, memory_mb: int | None):
    """Read both inputs in a child; when it crashes or hangs on two different files, read the
    source alone once more, so the message names the file that did it."""
    source, target = kwargs["source"], kwargs["target"]
    same = os.path.realpath(source) == os.path.realpath(target)
    which = source if same else f"{source}' and '{target}"
    try:
        return run_isolated("usdmorph.usd_read", "read_inputs", kwargs, what="reading", path=which,
                            timeout=timeout, memory_mb=memory_mb)
    except UsdMorphError as exc:
        if same or not getattr(exc, "child_failure", False):
            raise
        first = exc
    probe = dict(kwargs, target=source, target_prim=kwargs["source_prim"], target_texture=kwargs["source_texture"])
    try:
        run_isolated("usdmorph.usd_read", "read_inputs", probe, what="reading", path=source, timeout=timeout, memory_mb=memory_mb)
    except UsdMorphError as exc:
        if getattr(exc, "child_failure", False):
            raise exc from None
    raise type(first)(first.message.replace(f"'{which}'", quote_path(target))) from None


def _read_colour(ref, tri_st: np.ndarray) -> tuple[Image, tuple[int, int], tuple[int, int]]:
    """The colour texture: (image, UDIM grid (columns, rows), one tile's (w, h)); a plain
    texture is one tile. ``tri_st``: the mesh's triangles in its UV map (which tiles it uses)."""
    if ref.udim_tiles:
        mosaic = read_mosaic(ref, ref.color_space, used=tiles_used(tri_st))
        if mosaic.missing:
            log.warning("UDIM tiles %s of %s do not exist: they read as the texture's fallback %s",
                        ", ".join(map(str, mosaic.missing)), ref.origin, tuple(round(v, 4) for v in ref.fallback))
        img, grid, tile = mosaic.image, (mosaic.columns, mosaic.rows), mosaic.tile_size
    else:
        img = image_io.read_texture(ref.resolved, ref.origin, ref.color_space)
        grid, tile = (1, 1), (img.width, img.height)
    if ref.weight != 1.0:  # standard_surface's base, open_pbr_surface's base_weight: colour, not alpha
        colour = 1 if img.channels.startswith("Y") else 3
        img.pixels[..., :colour] *= np.float32(ref.weight)
    return img, grid, tile


def _atlas_side(tile: tuple[int, int], ref) -> int:
    """The shared atlas's side for one input: its texture's, or for UDIM one tile's side times
    ceil(sqrt(tiles)), so the atlas holds about as many texels as the tiles."""
    if not ref.udim_tiles:
        return max(tile)
    return int(min(MAX_TEXTURE_SIZE, max(tile) * int(np.ceil(np.sqrt(len(ref.udim_tiles))))))


def _files_read(src: MeshData, tgt: MeshData, scratch: str) -> list[str]:
    """Every file the morph read, once each, in a fixed order: the two layers, then each
    texture (every UDIM tile) of the colour and the other inputs. A texture inside a .usdz is
    covered by its package (the layer)."""
    files = []
    for mesh in (src, tgt):
        refs = [mesh.texture] + [m.texture for m in mesh.material if m.texture is not None]
        files.append(mesh.layer)
        for ref in refs:
            files += [p for _t, p in ref.udim_tiles] if ref.udim_tiles else [ref.resolved]
    scratch = os.path.abspath(scratch) + os.sep
    out, seen = [], set()
    for f in map(os.path.abspath, files):
        if f not in seen and not f.startswith(scratch) and os.path.isfile(f):
            seen.add(f)
            out.append(f)
    return out


def _tiles_of(name: str, pixels: np.ndarray, used: tuple[int, ...], grid: tuple[int, int], size: int):
    """(tile, file name, pixels) to write: the one image, or each UDIM tile of a mosaic
    (``grid`` columns x rows of ``size``², tile row 0 at the bottom)."""
    if not used:
        yield 0, name, pixels
        return
    rows = grid[1]
    for tile in used:
        u, v = (tile - 1001) % 10, (tile - 1001) // 10
        top = (rows - 1 - v) * size
        yield tile, name.replace(TILE_TOKEN, str(tile)), pixels[top : top + size, u * size : (u + 1) * size]


def _describe(mesh: MeshData, image: Image) -> dict:
    return {
        "layer": mesh.layer,
        "prim": mesh.prim_path,
        "time": mesh.time,
        "points": int(len(mesh.points)),
        "faces": int(len(mesh.face_counts)),
        "uv_primvar": mesh.uv.name,
        "uv_interpolation": mesh.uv.interpolation,
        "up_axis": mesh.up_axis,
        "meters_per_unit": mesh.meters_per_unit,
        "frame_conversion": mesh.conversion or "none",
        "texture": {
            "file": mesh.texture.name if mesh.texture else image.path,
            "found_on": mesh.texture.origin if mesh.texture else "",
            "size": [image.width, image.height],
            "format": image.source_format,
            "decoded_as": image.source_color_space,
            "wrap": list(mesh.texture.wrap) if mesh.texture else [],
            "udim_tiles": [t for t, _ in mesh.texture.udim_tiles] if mesh.texture else [],
        },
    }


def morph(
    source: str,
    target: str,
    output: str,
    *,
    source_prim: str | None = None,
    target_prim: str | None = None,
    time: float | None = None,
    uv_primvar: str = "st",
    source_texture: str | None = None,
    target_texture: str | None = None,
    source_colorspace: str | None = None,
    target_colorspace: str | None = None,
    uv_method: str = DEFAULT_UV_METHOD,
    uv_blend: float = 0.5,
    texture_size: int | None = None,
    padding: int | None = None,
    udim_out: bool = False,
    udim_tiles: int | None = None,
    frames: tuple[float, float] | str = (1.0, 48.0),
    fps: float = 24.0,
    fallback_keys: int = 5,
    material_interface: bool = False,
    filter: str = "bicubic",
    half: bool | None = None,
    compression: str = "zip",
    tiled: bool = False,
    working_space: str = "lin_rec709",
    force: bool = False,
    skip_unchanged: bool = False,
    debug_images: str | None = None,
    report: str | None = None,
    threads: int = 0,
    read_timeout: float = DEFAULT_TIMEOUT_S,
    read_memory_mb: int | None = None,
    wait_lock: float = 0.0,
    isolate: bool = True,
) -> MorphResult:
    """Morph the mesh in ``source`` into the one in ``target`` and write the stage ``output``.

    Raises a ``UsdMorphError`` subclass for every problem with the inputs or the output;
    nothing is written unless every step succeeds.
    """
    options = dict(locals())  # the arguments, passed on unchanged to _morph
    start, end = parse_frames(frames) if isinstance(frames, str) else (float(frames[0]), float(frames[1]))
    if end <= start:
        raise UsageError(f"--frames {start:g}:{end:g} must have START < END.")
    if not 0.0 <= uv_blend <= 1.0:
        raise UsageError(f"--uv-blend {uv_blend} must lie in [0, 1].")
    if uv_method not in UV_METHODS:
        raise UsageError(f"--uv-method {uv_method!r} is unknown; choose from {', '.join(UV_METHODS)}.")
    if filter not in FILTERS:
        raise UsageError(f"--filter {filter!r} is unknown; choose from {', '.join(FILTERS)}.")
    if working_space not in image_io.WORKING_SPACES:
        raise UsageError(f"--working-space {working_space!r} is unknown; choose from {', '.join(image_io.WORKING_SPACES)}.")
    if compression not in image_io.EXR_COMPRESSIONS:
        raise UsageError(f"--compression {compression!r} is unknown; choose from {', '.join(image_io.EXR_COMPRESSIONS)}.")
    if not (fps > 0 and np.isfinite(fps)):
        raise UsageError(f"--fps {fps} must be positive.")
    if fallback_keys < 2:
        raise UsageError(f"--fallback-keys {fallback_keys} must be at least 2.")
    if padding is not None and not 0 <= padding <= 1024:
        raise UsageError(f"--padding {padding} must lie in [0, 1024] texels.")
    if udim_tiles is not None and not 1 <= udim_tiles <= 100:
        raise UsageError(f"--udim-tiles {udim_tiles} must lie in [1, 100] (tiles 1001-1100).")
    if udim_tiles is not None and not udim_out:
        raise UsageError("--udim-tiles needs --udim-out.")
    if udim_out and uv_method != "arap":
        raise UsageError("--udim-out lays charts out over UDIM tiles, which only --uv-method arap does; "
                         "drop --uv-method rotate or --udim-out.")
    if texture_size is not None and not 1 <= texture_size <= MAX_TEXTURE_SIZE:
        raise UsageError(f"--texture-size {texture_size} must lie in [1, {MAX_TEXTURE_SIZE}].")
    if not (read_timeout > 0 and np.isfinite(read_timeout)):
        raise UsageError(f"--read-timeout {read_timeout} must be a positive number of seconds.")
    if read_memory_mb is not None and read_memory_mb < 256:
        raise UsageError(f"--read-memory-mb {read_memory_mb} is too small; the USD library alone needs about 1,200 MiB.")
    if not wait_lock >= 0:
        raise UsageError(f"--wait-lock {wait_lock} must be 0 or more seconds.")
    state = digest.status(output, options) if skip_unchanged else "missing"
    if state == "stale":  # made by usdmorph from other inputs or options: replace it
        log.info("%s was made from other inputs or options: making it again", output)
        force = options["force"] = True
    if state == "current":
        log.info("%s is up to date (its inputs and options are unchanged): skipped", output)
        skipped = {"usdmorph": __version__, "output": output, "skipped": True, "job_digest": digest.recorded(output)[0]}
        if report:
            _write_json(report, skipped)
        return MorphResult(output=output, textures=[], report=skipped)
    commit.check_output(output, [source, target, source_texture or "", target_texture or ""], force)

    schema.register()
    image_io.configure(threads)
    set_threads(threads)
    created = commit.ensure_parent(output)
    done = False
    try:
        with commit.OutputLock(output, wait=wait_lock), tempfile.TemporaryDirectory(prefix="usdmorph-") as scratch:
            # under the lock: what another run wrote meanwhile, and what a killed run left
            commit.check_output(output, [source, target, source_texture or "", target_texture or ""], force)
            for name in commit.remove_stale_staging(output):
                log.info("removed %s, left by an interrupted run", name)
            result = _morph(**options, start=start, end=end, scratch=scratch, job_options=options)
            done = True
            return result
    finally:
        if not done:
            commit.remove_if_empty(created)


def _morph(*, source, target, output, source_prim, target_prim, time, uv_primvar, source_texture, target_texture,
           source_colorspace, target_colorspace, uv_method, uv_blend, texture_size, padding, udim_out, udim_tiles, frames, fps, fallback_keys,
           material_interface, filter, half, compression, tiled, working_space, force, skip_unchanged, debug_images, report, threads, read_timeout, read_memory_mb,
           wait_lock, isolate, start, end, scratch, job_options) -> MorphResult:
    timer = _Timer()
    with timer.step("read_meshes", f"reading {source} and {target}"):
        kwargs = dict(source=source, target=target, source_prim=source_prim, target_prim=target_prim, time=time,
                      uv_primvar=uv_primvar, source_texture=source_texture, target_texture=target_texture,
                      source_colorspace=source_colorspace, target_colorspace=target_colorspace, scratch=scratch)
        if isolate:
            src, tgt, notes = _read_isolated(kwargs, read_timeout, read_memory_mb)
        else:
            src, tgt, notes = usd_read.read_inputs(**kwargs)
    for note in notes:
        log.warning("%s", note)
    commit.check_output(output, [source, target, src.texture.resolved, tgt.texture.resolved], force)

    with timer.step("read_textures", "decoding textures"):
        tris = triangulate(src.face_counts)  # also which UDIM tiles the UVs use
        (src_img, src_grid, src_tile), (tgt_img, tgt_grid, tgt_tile) = (
            _read_colour(mesh.texture, mesh.uv.corners()[tris.corners]) for mesh in (src, tgt))
        grids = {"source": np.array(src_grid, dtype=np.float64), "target": np.array(tgt_grid, dtype=np.float64)}
        if half is None:  # half floats unless an input holds more precision than they keep
            half = image_io.fits_half(src_img) and image_io.fits_half(tgt_img)
        # one channel layout for both ends: colour if either is, alpha if either has it
        layout = channels.common_layout(src_img.channels, tgt_img.channels)
        src_img, tgt_img = (replace(img, pixels=channels.conform(img.pixels, img.channels, layout), channels=layout)
                            for img in (src_img, tgt_img))
        if working_space != "lin_rec709":  # all filtering happens in the working space
            src_img = replace(src_img, pixels=image_io.to_working_space(src_img.pixels, working_space, layout))
            tgt_img = replace(tgt_img, pixels=image_io.to_working_space(tgt_img.pixels, working_space, layout))
    opacity = channels.has_alpha(layout) and (src.texture.opacity_from_alpha or tgt.texture.opacity_from_alpha)

    if udim_out:  # UDIM tiles out: as many as the inputs have, each the size of their tiles
        tiles = udim_tiles or max(len(src.texture.udim_tiles) or 1, len(tgt.texture.udim_tiles) or 1)
        size = texture_size or max(*src_tile, *tgt_tile)
    else:  # a UDIM input's tiles share one atlas: as many texels as they hold, rounded up to a square
        tiles = 0
        size = texture_size or max(_atlas_side(src_tile, src.texture), _atlas_side(tgt_tile, tgt.texture))
    with timer.step("shared_uv", f"building the shared UV map ({uv_method}, blend {uv_blend:g}"
                    + (f", over {tiles} UDIM tiles)" if tiles else ")")):
        shared = build_shared_map(src.uv, tgt.uv, tris, src.points, tgt.points, src.face_indices, method=uv_method,
                                  blend=uv_blend, size=size, padding=padding,
                                  input_sizes=(src_tile, tgt_tile), tiles=tiles)
    q = shared.quality
    inputs = q["inputs"]
    log.info("shared map: charts %d (mirrored %d, repaired %d); flipped %d, degenerate %d triangles, overlap %.4f%% "
             "(source map: %d flipped, %d degenerate; target map: %d, %d)", q["charts"], shared.mirrored_charts,
             shared.repaired_charts, shared.flipped, shared.degenerate, 100 * q["overlap"],
             inputs["source"]["flipped_triangles"], inputs["source"]["degenerate_triangles"],
             inputs["target"]["flipped_triangles"], inputs["target"]["degenerate_triangles"])
    best = min(inputs["source"]["flipped_triangles"], inputs["target"]["flipped_triangles"])
    if shared.flipped > best:
        log.warning("the shared UV map has %d flipped triangles, more than the better input map (%d): the texture "
                    "there will look smeared%s", shared.flipped, best,
                    "; --uv-method arap removes them" if uv_method == "rotate" else "")

    shared_tri = shared.corners()[tris.corners]
    # UDIM output: the tiles the charts were packed into, warped side by side as one mosaic
    used = tiles_used(shared_tri) if tiles else ()
    grid = udim_layout(used)
    if tiles and len(used) < tiles:
        log.info("the charts fill %d of %d UDIM tiles: at a larger scale the longest chart would not fit in one tile "
                 "(charts are never shrunk on their own or split)", len(used), tiles)
    shared_tri = shared_tri / np.array(grid, dtype=np.float64)
    raster = (grid[0] * size, grid[1] * size)
    with timer.step("rasterize", f"rasterising the shared map at {raster[0]}x{raster[1]}"):
        seams = find_seams(src.face_indices[tris.corners], shared.corner_index[tris.corners])
        reach = shared.quality.get("padding_texels") or (default_padding(size) if padding is None else padding)
        coverage = compute_coverage(shared_tri, raster, seams=seams, reach=max(float(reach), 2.0))
    warped = {}
    with timer.step("warp", "warping both textures into the shared map"):
        for role, mesh, img in (("source", src, src_img), ("target", tgt, tgt_img)):
            # premultiplied in, straight out (usdmorph.channels)
            progress.note(f"warping the {role} texture")
            input_tri = mesh.uv.corners()[tris.corners] / grids[role]  # UDIM space -> the mosaic
            premultiplied = warp_texture(img.pixels, coverage, input_tri, wrap=mesh.texture.wrap, filter=filter)
            warped[role] = channels.unpremultiply(premultiplied, layout)
    extra = []  # the material's other inputs
    if src.material or tgt.material:
        named = sorted({m.name for m in (*src.material, *tgt.material)})
        with timer.step("warp_inputs", f"morphing the material's other inputs: {', '.join(named)}"):
            extra = morph_channels(src, tgt, coverage, tris.corners, filter, working_space)
        if opacity and any(ch.name == "opacity" for ch in extra):
            # one side's opacity is its colour texture's alpha, the other's its own input: one
            # network input cannot take both; the alpha (A = 1 where a side has none) wins
            log.warning("the opacity is the colour texture's alpha on one side and inputs:opacity on the other; "
                        "the morph takes it from the alpha (1 where a texture has none)")
            extra = [ch for ch in extra if ch.name != "opacity"]

    out_abs = os.path.abspath(output)
    out_dir = os.path.dirname(out_abs)
    keys = fallback_key_times(start, end, fallback_keys)
    ext = f".{TILE_TOKEN}.exr" if tiles else ".exr"  # a UDIM set: one file per tile
    names = {"source": f"source_warped{ext}", "target": f"target_warped{ext}"}
    # the first and last keys are the warped textures themselves: only the inner ones are blended
    key_names = [names["source"]] + [f"blend_{k:02d}{ext}" for k in range(1, len(keys) - 1)] + [names["target"]]
    texture_names = [*names.values(), *key_names[1:-1]]
    # every textured input: both ends (a constant end as an image, for the fallback) and the keys
    input_files = {ch.name: [f"{ch.name}_{k:02d}{ext}" for k in range(len(keys))] for ch in extra if ch.textured}
    texture_names += [n for files in input_files.values() for n in files]
    texture_files = [f for n in texture_names for f in tile_files(n, used)]  # what is on disk
    bytes_per = (2 if half else 4) * (4 / 3 if tiled else 1)  # a MIP pyramid adds a third
    commit.check_free_space(output, int(len(texture_files) * size * size * len(layout) * bytes_per)
                            + 64 * (len(src.points) + len(src.face_indices)) + (1 << 20))
    with commit.Staging(output) as staging:
        with timer.step("write", f"writing {output} and {len(texture_files)} EXRs"):
            tool = f"usdmorph {__version__}"

            def emit(name: str, pixels: np.ndarray, layout: str, metadata: dict) -> None:
                """One EXR, or one per UDIM tile cut from the mosaic."""
                for tile, file, cut in _tiles_of(name, pixels, used, grid, size):
                    progress.note(f"writing {file}")
                    image_io.write_exr(staging.texture_path(file), cut, half=half, compression=compression, tiled=tiled,
                                       layout=layout, metadata={**metadata, **({"usdmorph:udimTile": str(tile)} if tile else {})})

            for role, img in (("source", src_img), ("target", tgt_img)):
                emit(names[role], warped[role], layout, {"software": tool, "usdmorph:inputTexture": os.path.basename(img.path),
                                                         "oiio:ColorSpace": working_space})
            blend = None
            for (_t, w), name in list(zip(keys, key_names))[1:-1]:
                blend = cross_fade(warped["source"], warped["target"], w, out=blend)  # thesis eq. 3.13
                emit(name, blend, layout, {"software": tool, "usdmorph:blendWeight": f"{w:.6g}",
                                           "oiio:ColorSpace": working_space})
            for ch in extra:
                if not ch.textured:
                    continue
                ends = [ch.end_image(i, coverage.shape) for i in (0, 1)]
                input_layout = "Y" if ch.mx_type == "float" else "RGB"  # a normal's x, y, z as R, G, B
                space = working_space if ch.kind == "colour" else "raw"
                buf = None
                for k, ((_t, w), name) in enumerate(zip(keys, input_files[ch.name])):
                    img = ends[0] if k == 0 else ends[1] if k == len(keys) - 1 else cross_fade(ends[0], ends[1], w, out=buf)
                    if 0 < k < len(keys) - 1:
                        buf = img
                        if ch.kind == "normal":  # a blend of unit vectors is shorter: renormalise
                            normalise(img)
                    emit(name, img, input_layout, {"software": tool, "usdmorph:input": ch.name,
                                                   "usdmorph:blendWeight": f"{w:.6g}", "oiio:ColorSpace": space})
            folder = staging.seal_textures()
            plan = _stage_plan(output, src, tgt, shared, folder, names, keys, key_names, start, end, fps,
                               uv_method, uv_blend, uv_primvar, material_interface, working_space, layout, opacity,
                               extra, input_files, used)
            read = _files_read(src, tgt, scratch)
            plan.provenance[digest.DIGEST_ATTR] = digest.job_digest(read, job_options)
            plan.provenance[digest.INPUTS_ATTR] = [_rel(f, out_dir) for f in read]
            write_stage(staging.stage_path, plan)
        with timer.step("verify", "verifying the written files in a fresh process"):
            staged = [os.path.join(staging.texture_dir, n) for n in texture_files]
            check = dict(stage_path=staging.stage_path, textures=staged, size=(size, size))
            if isolate:
                run_isolated("usdmorph.verify", "verify_staged", check, what="verifying", path=output, timeout=read_timeout)
            else:
                verify_staged(**check)
        staging.commit()
    written = [os.path.join(out_dir, folder[2:], n) for n in texture_files]
    if debug_images:
        with timer.step("debug_images", f"writing pictures to {debug_images}"):
            grids["shared"] = np.array(grid, dtype=np.float64)
            write_debug_images(debug_images, src, tgt, src_img, tgt_img, shared, tris, warped, extra=extra, grids=grids)

    result_report = {
        "usdmorph": __version__,
        "output": output,
        "textures": written,
        "source": _describe(src, src_img),
        "target": _describe(tgt, tgt_img),
        "shared_uv": {
            "method": uv_method,
            "blend": uv_blend,
            "rotation_degrees": shared.rotation_degrees,
            "flipped_triangles": shared.flipped,
            "degenerate_triangles": shared.degenerate,
            "source_map_flipped_triangles": inputs["source"]["flipped_triangles"],
            "source_map_degenerate_triangles": inputs["source"]["degenerate_triangles"],
            "target_map_flipped_triangles": inputs["target"]["flipped_triangles"],
            "target_map_degenerate_triangles": inputs["target"]["degenerate_triangles"],
            "quality": shared.quality,
            "interpolation": shared.interpolation,
            "values": int(len(shared.values)),
            "fit_scale": shared.fit_scale,
            "fit_offset": list(shared.fit_offset),
        },
        "texture_size": [size, size],
        "udim_tiles": list(used),
        "texel_coverage": round(coverage.covered_fraction, 6),
        "filter": filter,
        "exr": {"half": half, "compression": compression, "tiled_mipmapped": tiled, "color_space": working_space,
                "channels": layout, "opacity_from_alpha": opacity},
        "material_inputs": {ch.name: {"source": ch.sources[0], "target": ch.sources[1],
                                      "files": [os.path.join(out_dir, folder[2:], f) for n in input_files.get(ch.name, [])
                                                for f in tile_files(n, used)]}
                            for ch in extra},
        "frames": [start, end],
        "fps": fps,
        "triangles": int(len(tris.corners)),
        "timings_s": timer.times,
        "job_digest": plan.provenance[digest.DIGEST_ATTR],
    }
    if report:
        _write_json(report, result_report)
    return MorphResult(output=output, textures=written, report=result_report, shared_uv=shared)


def _stage_plan(output, src, tgt, shared, folder, names, keys, key_names, start, end, fps,
                uv_method, uv_blend, uv_primvar, material_interface, working_space="lin_rec709", layout="RGB",
                opacity=False, inputs=(), input_files=None, udim_tiles=()) -> StagePlan:
    """Everything the output stage holds; texture paths are relative to the output layer."""
    out_dir = os.path.dirname(os.path.abspath(output))

    def asset(name: str) -> str:
        return f"{folder}/{name}"

    provenance = {
        "usdmorph:source:layer": _rel(src.layer, out_dir),
        "usdmorph:source:primPath": src.prim_path,
        "usdmorph:source:texture": _rel_name(src.texture, out_dir),
        "usdmorph:target:layer": _rel(tgt.layer, out_dir),
        "usdmorph:target:primPath": tgt.prim_path,
        "usdmorph:target:texture": _rel_name(tgt.texture, out_dir),
        "usdmorph:warped:sourceTexture": asset(names["source"]),
        "usdmorph:warped:targetTexture": asset(names["target"]),
        "usdmorph:uv:method": uv_method,
        "usdmorph:uv:blend": float(uv_blend),
        "usdmorph:uv:rotationDegrees": float(round(shared.rotation_degrees, 6)),
        "usdmorph:uv:flippedTriangles": int(shared.flipped),
        **_quality_attributes(shared.quality),
        "usdmorph:version": __version__,
    }
    shading = ShadingPlan(
        source_texture=asset(names["source"]),
        target_texture=asset(names["target"]),
        fallback_keys=tuple((t, w, asset(n)) for (t, w), n in zip(keys, key_names)),
        start=start, end=end, material_interface=material_interface, uv_primvar=uv_primvar,
        color_space=image_io.WORKING_SPACES[working_space][1], usd_color_space=image_io.WORKING_SPACES[working_space][2],
        channels=layout, opacity=opacity, udim_tiles=tuple(udim_tiles),
        inputs=tuple(InputShading(name=ch.name, mx_type=ch.mx_type, colour=ch.kind == "colour",
                                  source_texture=asset(input_files[ch.name][0]) if ch.pixels[0] is not None else "",
                                  target_texture=asset(input_files[ch.name][-1]) if ch.pixels[1] is not None else "",
                                  values=ch.values,
                                  fallback_keys=tuple((t, w, asset(n)) for (t, w), n in zip(keys, input_files[ch.name]))
                                  if ch.textured else ())
                     for ch in inputs),
    )
    indexed = shared.interpolation == "faceVarying"
    return StagePlan(
        root_name=_prim_name(os.path.splitext(os.path.basename(output))[0]),
        mesh_name=src.prim_path.rsplit("/", 1)[-1],
        source_points=src.points, target_points=tgt.points,
        face_counts=src.face_counts, face_indices=src.face_indices,
        orientation=src.orientation, subdivision_scheme=src.subdivision_scheme,
        st_values=shared.values, st_indices=shared.corner_index if indexed else None,
        st_interpolation=shared.interpolation, start=start, end=end, fps=fps,
        up_axis=src.up_axis, meters_per_unit=src.meters_per_unit, shading=shading, provenance=provenance,
    )


def _quality_attributes(q: dict) -> dict:
    """The shared map's quality report as TextureMorphAPI attributes (None: not measured)."""
    def p95(role, kind):
        return q["inputs"][role]["distortion"][kind]["p95"]

    values = {
        "usdmorph:uv:charts": int(q["charts"]),
        "usdmorph:uv:degenerateTriangles": int(q["degenerate_triangles"]),
        "usdmorph:uv:overlap": float(q["overlap"]),
        "usdmorph:uv:spaceUsed": float(q["space_used"]),
        "usdmorph:uv:repairedCharts": int(q.get("repaired_charts", {}).get("count", 0)),
        "usdmorph:uv:mirroredCharts": int(q.get("mirrored_charts", 0)),
        "usdmorph:uv:source:angleDistortionP95": p95("source", "angle"),
        "usdmorph:uv:source:areaDistortionP95": p95("source", "area"),
        "usdmorph:uv:source:densityRetained": q["inputs"]["source"]["texel_density_retained"]["mean"],
        "usdmorph:uv:target:angleDistortionP95": p95("target", "angle"),
        "usdmorph:uv:target:areaDistortionP95": p95("target", "area"),
        "usdmorph:uv:target:densityRetained": q["inputs"]["target"]["texel_density_retained"]["mean"],
    }
    return {k: (float(v) if isinstance(v, float) else v) for k, v in values.items() if v is not None}


def _prim_name(stem: str) -> str:
    name = "".join(c if (c.isalnum() and c.isascii()) or c == "_" else "_" for c in stem) or "Morph"
    return "_" + name if name[0].isdigit() else name


def _write_json(path: str, data: dict) -> None:
    tmp = path + ".tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, sort_keys=True, default=str)
            f.write("\n")
        os.replace(tmp, path)
    except OSError as exc:
        raise InputError(f"cannot write the report {quote_path(path)}: {exc.strerror}; choose another --report path.") from None


def write_debug_images(folder: str, src: MeshData, tgt: MeshData, src_img: Image, tgt_img: Image,
                       shared: SharedUV, tris, warped: dict, size: int = 512, extra=(), grids=None) -> list[str]:
    """The pictures a person checks first: the three UV layouts over their textures, the
    warped textures (with the shared map over them, and as written: ``<role>_warped.png``), and
    each other textured input of the material warped (``<input>_source.png``,
    ``<input>_target.png``; data inputs shown as stored, 0 black and 1 white)."""
    os.makedirs(folder, exist_ok=True)
    grids = grids or {"source": 1.0, "target": 1.0}
    s_tri = src.uv.corners()[tris.corners] / grids["source"]  # a UDIM map drawn over its mosaic
    t_tri = tgt.uv.corners()[tris.corners] / grids["target"]
    u_tri = shared.corners()[tris.corners] / grids.get("shared", 1.0)  # UDIM tiles drawn side by side
    aspect = warped["source"].shape[1] / warped["source"].shape[0]
    s_val, t_val, u_val = (x[tris.corners] for x in (src.uv.corner_index, tgt.uv.corner_index, shared.corner_index))
    pics = {
        "source_uv.png": draw_uv_layout(channels.display_rgb(src_img.pixels, src_img.channels), s_tri, size, s_val,
                                        src_img.width / src_img.height),
        "target_uv.png": draw_uv_layout(channels.display_rgb(tgt_img.pixels, tgt_img.channels), t_tri, size, t_val,
                                        tgt_img.width / tgt_img.height),
        "shared_uv_source.png": draw_uv_layout(channels.display_rgb(warped["source"], src_img.channels, premultiplied=False), u_tri, size, u_val, aspect),
        "shared_uv_target.png": draw_uv_layout(channels.display_rgb(warped["target"], tgt_img.channels, premultiplied=False), u_tri, size, u_val, aspect),
    }
    pics["uv_maps.png"] = side_by_side([pics["source_uv.png"], pics["target_uv.png"], pics["shared_uv_source.png"], pics["shared_uv_target.png"]])
    written = []
    for name, img in pics.items():
        path = os.path.join(folder, name)
        image_io.write_png(path, img)
        written.append(path)
    for role in ("source", "target"):  # the warped textures themselves, as written (UDIM tiles side by side)
        path = os.path.join(folder, f"{role}_warped.png")
        image_io.write_png(path, channels.display_rgb(warped[role], src_img.channels, premultiplied=False))
        written.append(path)
    for ch in extra:
        for role, img in zip(("source", "target"), ch.pixels):
            if img is not None:
                path = os.path.join(folder, f"{ch.name}_{role}.png")
                image_io.write_png(path, img, linear=ch.kind == "colour")
                written.append(path)
    return written
