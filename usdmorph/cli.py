"""The ``usdmorph`` command: argparse, logging, exit codes. The only module that prints.

Verbs: ``usdmorph morph SOURCE TARGET -o OUT`` (also the bare ``usdmorph SOURCE TARGET -o OUT``),
``usdmorph batch MANIFEST`` (``batch.py``) and ``usdmorph preview STAGE -o SHEET.png``
(``preview.py``)."""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import traceback

from . import __version__
from .errors import ExitCode, UsdMorphError, safe_text

EPILOG = """exit codes: 0 ok, 1 some batch rows failed, 33 input needs more memory than allowed, 64 usage,
65 bad input data, 66 missing input, 70 internal error, 73 output cannot be created, 74 write failed,
75 output locked by another run, 130 interrupted, 143 terminated.
other verbs: usdmorph batch MANIFEST (many pairs), usdmorph preview STAGE -o SHEET.png (pictures)."""

VERBS = ("morph", "batch", "preview")
#: what an interrupted verb leaves
_UNDONE = {"morph": "nothing was written.", "preview": "nothing was written.",
           "batch": "the rows that had finished are kept; the running ones were stopped and left nothing."}
LOG_LEVELS = ("debug", "info", "warning", "error")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="usdmorph [morph]",
        description="Morph the mesh in SOURCE into the mesh in TARGET (same topology, own UVs and textures) "
        "and write a USD stage with time-sampled points, one shared UV map and cross-faded warped textures.",
        epilog=EPILOG,
    )
    p.add_argument("source", help="source USD layer (.usda/.usdc/.usd/.usdz)")
    p.add_argument("target", help="target USD layer (may be the same file as SOURCE)")
    p.add_argument("-o", "--output", required=True, help="output stage (.usdc/.usda/.usd); textures go in <stem>_textures/<set>/ beside it")
    p.add_argument("--force", action="store_true", help="replace an existing output")
    p.add_argument("--skip-unchanged", action="store_true",
                   help="when OUTPUT was made by usdmorph: do nothing if its inputs and options are unchanged (the digest "
                   "of the files' content, the options and the version it records), make it again if they changed")
    p.add_argument("--wait-lock", type=float, default=0.0, metavar="S",
                   help="wait up to S seconds for another run writing the same output (default: fail at once, exit 75)")
    g = p.add_argument_group("reading")
    g.add_argument("--source-prim", metavar="PATH", help="source mesh prim (default: the single Mesh under the defaultPrim)")
    g.add_argument("--target-prim", metavar="PATH", help="target mesh prim")
    g.add_argument("--time", type=float, help="time code to read points at (default: the default value, else the first sample)")
    g.add_argument("--uv-primvar", default="st", metavar="NAME", help="UV primvar name (default: st)")
    g.add_argument("--source-texture", metavar="FILE", help="source colour texture (default: from the bound material)")
    g.add_argument("--target-texture", metavar="FILE", help="target colour texture")
    g.add_argument("--source-colorspace", choices=["auto", "sRGB", "raw"], help="decode the source texture as this (default: auto)")
    g.add_argument("--target-colorspace", choices=["auto", "sRGB", "raw"], help="decode the target texture as this")
    g = p.add_argument_group("shared UV map and textures")
    g.add_argument("--uv-method", default="arap", choices=["arap", "rotate"],
                   help="arap: charts from both maps' seams, as-rigid-as-possible interpolation, no more folds than the better input map, packed; "
                   "rotate: the thesis's one global rotation and linear blend (default: arap)")
    g.add_argument("--uv-blend", type=float, default=0.5, metavar="T", help="0 = like the source map, 1 = like the target map (default 0.5)")
    g.add_argument("--texture-size", type=int, metavar="N", help="warped texture size NxN (default: the larger input)")
    g.add_argument("--padding", type=int, metavar="TEXELS",
                   help="gap between charts in the warped textures (default: max(4, size/256)); the two sides of a seam "
                   "agree at MIP level k when it is at least 3 x 2^k")
    g.add_argument("--udim-out", action="store_true",
                   help="write UDIM tiles (<stem>.1001.exr ...) instead of one atlas: charts packed whole into as many tiles "
                   "as the inputs have, each the inputs' tile size (--texture-size sets it); needs --uv-method arap")
    g.add_argument("--udim-tiles", type=int, metavar="N", help="with --udim-out: pack into at most N tiles (1-100)")
    g.add_argument("--filter", default="bicubic", choices=["bicubic", "lanczos3", "bilinear", "nearest"],
                   help="texture lookup: bicubic (Catmull-Rom, default), lanczos3, bilinear, or nearest (the thesis's copy); "
                   "all but nearest are supersampled where the shared map shrinks the texture")
    g.add_argument("--float", dest="half", action="store_const", const=False, default=None,
                   help="write 32-bit float EXRs (default: half, or float when an input is 16-bit or 32-bit float)")
    g.add_argument("--half", dest="half", action="store_const", const=True, help="write half-float EXRs whatever the inputs")
    g.add_argument("--compression", default="zip", choices=["zip", "zips", "piz", "dwaa", "dwab", "zstd", "rle", "none"],
                   help="EXR compression (default: zip, lossless; dwaa/dwab are lossy)")
    g.add_argument("--working-space", default="lin_rec709", choices=["lin_rec709", "acescg", "lin_displayp3"],
                   help="colour space of the warped EXRs, recorded in the stage (default: lin_rec709)")
    g.add_argument("--tiled", action="store_true",
                   help="write tiled (64x64), MIP-mapped EXRs, what farm renderers read fastest")
    g = p.add_argument_group("animation and shading")
    g.add_argument("--frames", default="1:48", metavar="START:END", help="frame range of the morph (default 1:48)")
    g.add_argument("--fps", type=float, default=24.0, help="frames per second (default 24)")
    g.add_argument("--fallback-keys", type=int, default=5, metavar="K", help="pre-blended keys for the UsdPreviewSurface fallback (default 5)")
    g.add_argument("--material-interface", action="store_true", help="put the time-sampled mix weight on a Material input")
    g = p.add_argument_group("reporting")
    g.add_argument("--report", metavar="FILE.json", help="write what was read, the shared map's quality (charts, folds, overlap, distortion, density), sizes and timings")
    g.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    g.add_argument("--debug-images", metavar="DIR", help="write PNG pictures of the UV maps and warped textures")
    g.add_argument("--read-timeout", type=float, default=120.0, metavar="S",
                   help="seconds the child process that reads the USD inputs may take (default 120)")
    g.add_argument("--read-memory-mb", type=int, metavar="MB",
                   help="address-space cap of that child process (default: half the machine's memory, 2-16 GiB)")
    g.add_argument("--threads", type=int, default=0, help="cap the threads of OpenImageIO, OpenEXR and the compiled kernels (default: all cores)")
    add_logging(p)
    return p


def add_logging(p: argparse.ArgumentParser) -> None:
    """The options every verb shares: log level and file, quiet and verbose, the traceback."""
    g = p.add_argument_group("logging")
    g.add_argument("--log-level", choices=LOG_LEVELS, help="messages on stderr from this level up (default: info)")
    g.add_argument("--log-file", metavar="FILE", help="also append every message, with time and level, to FILE")
    g.add_argument("-q", "--quiet", action="store_true", help="only errors on stderr (--log-level error)")
    g.add_argument("-v", "--verbose", action="store_true", help="debug messages on stderr (--log-level debug)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar, even on a terminal")
    g.add_argument("--traceback", action="store_true", help="show the Python traceback of an error (for developers)")
    p.add_argument("--version", action="version", version=f"usdmorph {__version__}")


def morph_kwargs(args: argparse.Namespace) -> dict:
    """morph()'s keyword arguments from a parsed morph command line (the batch uses it too)."""
    return dict(
        source_prim=args.source_prim, target_prim=args.target_prim, time=args.time,
        uv_primvar=args.uv_primvar, source_texture=args.source_texture, target_texture=args.target_texture,
        source_colorspace=args.source_colorspace, target_colorspace=args.target_colorspace,
        uv_method=args.uv_method, uv_blend=args.uv_blend, texture_size=args.texture_size, padding=args.padding,
        udim_out=args.udim_out, udim_tiles=args.udim_tiles,
        frames=args.frames, fps=args.fps, fallback_keys=args.fallback_keys,
        material_interface=args.material_interface, filter=args.filter, half=args.half,
        compression=args.compression, tiled=args.tiled, working_space=args.working_space,
        force=args.force, skip_unchanged=args.skip_unchanged, debug_images=args.debug_images, report=args.report,
        threads=args.threads, read_timeout=args.read_timeout, read_memory_mb=args.read_memory_mb,
        wait_lock=args.wait_lock,
    )


def setup_logging(args: argparse.Namespace) -> logging.Logger:
    """stderr at the chosen level ("usdmorph: message", no colour), and ``--log-file`` with
    times and levels at debug."""
    name = args.log_level or ("error" if args.quiet else "debug" if args.verbose else "info")
    level = getattr(logging, name.upper())
    logger = logging.getLogger("usdmorph")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("usdmorph: %(message)s"))
    handler.setLevel(level)
    logger.handlers[:] = [handler]
    logger.setLevel(level)
    if args.log_file:
        try:
            file_handler = logging.FileHandler(args.log_file, encoding="utf-8")
        except OSError as exc:
            raise SystemExit(f"usdmorph: error: usage: cannot open --log-file {args.log_file!r}: {exc.strerror}")
        file_handler.setFormatter(logging.Formatter("%(asctime)s %(process)d %(levelname)s %(message)s"))
        file_handler.setLevel(logging.DEBUG)
        logger.addHandler(file_handler)
        logger.setLevel(logging.DEBUG)
    logger.propagate = False
    return logger


class _Terminated(BaseException):
    """SIGTERM, raised like KeyboardInterrupt: a BaseException, so that no ``except Exception``
    on the way (logging's own handler among them) swallows it before the cleanup runs."""


def _on_sigterm(signum, frame):  # noqa: ARG001
    raise _Terminated()


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    verb = argv.pop(0) if argv and argv[0] in VERBS else "morph"
    if verb == "batch":
        from .batch_cli import build_batch_parser as build
    elif verb == "preview":
        from .preview_cli import build_preview_parser as build
    else:
        build = build_parser
    parser = build()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse printed its message
        return int(ExitCode.OK if exc.code in (0, None) else ExitCode.USAGE)
    try:
        logger = setup_logging(args)
    except SystemExit as exc:
        print(exc, file=sys.stderr)
        return int(ExitCode.USAGE)
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if _main_thread() else None
    if not _die_with_parent():
        print(f"usdmorph: error: terminated; {_UNDONE[verb]}", file=sys.stderr)
        return int(ExitCode.TERMINATED)
    try:
        if verb == "batch":
            from .batch_cli import run_batch_command as command
        elif verb == "preview":
            from .preview_cli import run_preview_command as command
        else:
            command = _run_morph
        code, payload = command(args, logger)
        if payload is not None and getattr(args, "json", False):
            print(json.dumps(payload, indent=2, sort_keys=True, default=str))
        return int(code)
    except UsdMorphError as exc:
        if args.traceback:
            traceback.print_exc()
        logger.debug("error: %s: %s", exc.category, exc.message)
        print(f"usdmorph: error: {exc.category}: {safe_text(exc.message)}", file=sys.stderr)
        return int(exc.exit_code)
    except KeyboardInterrupt:
        print(f"usdmorph: error: interrupted; {_UNDONE[verb]}", file=sys.stderr)
        return int(ExitCode.INTERRUPTED)
    except _Terminated:
        print(f"usdmorph: error: terminated; {_UNDONE[verb]}", file=sys.stderr)
        return int(ExitCode.TERMINATED)
    except Exception as exc:  # noqa: BLE001 - a bug: say so, keep the traceback optional
        if args.traceback:
            traceback.print_exc()
        logger.debug("internal error", exc_info=True)
        print(f"usdmorph: error: internal error ({type(exc).__name__}: {safe_text(exc)}); "
              "please report it with the output of --traceback.", file=sys.stderr)
        return int(ExitCode.SOFTWARE)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        for h in logging.getLogger("usdmorph").handlers:
            h.flush()


def _run_morph(args: argparse.Namespace, logger: logging.Logger) -> tuple[int, dict]:
    """A verb: (exit code, what --json prints)."""
    from . import progress
    from .pipeline import morph  # heavy imports after argument parsing

    with progress.steps(enabled=not args.no_progress):
        result = morph(args.source, args.target, args.output, **morph_kwargs(args))
    if result.report.get("skipped"):
        logger.info("%s is up to date: nothing to do", result.output)
    else:
        uv = result.report["shared_uv"]
        logger.info("wrote %s (%s shared map: charts %d, flipped triangles %d, overlap %.4f%%)", result.output,
                    uv["method"], uv["quality"]["charts"], uv["flipped_triangles"], 100 * uv["quality"]["overlap"])
    return int(ExitCode.OK), result.report


#: set by ``usdmorph batch`` for its rows: the pid of the process that started the row
PARENT_ENV = "USDMORPH_BATCH_PARENT"


def _die_with_parent() -> bool:
    """A batch row asks Linux to send it SIGTERM when the batch that started it dies, even by
    SIGKILL, so a killed batch leaves no row running on (the SIGTERM handler then cleans up).
    False when that parent is already gone."""
    parent = os.environ.get(PARENT_ENV)
    if not parent or not sys.platform.startswith("linux"):
        return True
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return True
    return str(os.getppid()) == parent  # it may have died before the prctl


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def entry() -> None:
    sys.exit(main())
