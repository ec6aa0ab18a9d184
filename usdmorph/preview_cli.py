"""``usdmorph preview STAGE -o SHEET.png``: its options (the rendering is ``preview.py``)."""

from __future__ import annotations

import argparse
import logging

from .errors import ExitCode, UsageError


def build_preview_parser() -> argparse.ArgumentParser:
    from .cli import add_logging

    p = argparse.ArgumentParser(
        prog="usdmorph preview",
        description="Render a morph stage at several times, from a camera framing the whole morph, into one contact "
        "sheet (Mitsuba 3, on the CPU, no display or GPU). Shading follows the stage: the warped textures, mixed by "
        "the time-sampled weight, on a diffuse surface under a uniform white sky.",
    )
    p.add_argument("stage", help="a stage written by usdmorph morph")
    p.add_argument("-o", "--output", required=True, help="the contact sheet (.png)")
    p.add_argument("--times", default="0,0.25,0.5,0.75,1", metavar="T,T,...",
                   help="where to render, as fractions of the frame range (default 0,0.25,0.5,0.75,1)")
    p.add_argument("--size", type=int, default=320, metavar="PX", help="side of each picture in pixels (default 320)")
    p.add_argument("--samples", type=int, default=16, metavar="N", help="samples per pixel (default 16)")
    p.add_argument("--view", default="three-quarter", choices=["front", "side", "top", "three-quarter"],
                   help="where the camera looks from (default: three-quarter)")
    p.add_argument("--lighting", default="sky", choices=["sky", "studio"],
                   help="sky: a uniform white sky, every surface shows exactly its colour (default); "
                   "studio: a dimmer sky and a sun, which shows the shape")
    p.add_argument("--frames-dir", metavar="DIR", help="also write each picture on its own: DIR/NN_frame<F>.png")
    p.add_argument("--threads", type=int, default=0, metavar="N", help="cap the renderer's threads (default: all cores)")
    p.add_argument("--force", action="store_true", help="replace an existing sheet")
    add_logging(p)
    return p


def run_preview_command(args: argparse.Namespace, logger: logging.Logger) -> tuple[int, None]:
    from .preview import contact_sheet

    try:
        times = [float(t) for t in args.times.split(",") if t.strip()]
    except ValueError:
        raise UsageError(f"--times {args.times!r} is not a list of numbers; write it like 0,0.5,1.") from None
    if not times or any(not 0.0 <= t <= 1.0 for t in times):
        raise UsageError(f"--times {args.times!r} must list fractions in [0, 1].")
    if not 16 <= args.size <= 4096:
        raise UsageError(f"--size {args.size} must lie in [16, 4096] pixels.")
    if args.threads < 0:
        raise UsageError(f"--threads {args.threads} must be 0 (all cores) or more.")
    if not 1 <= args.samples <= 4096:
        raise UsageError(f"--samples {args.samples} must lie in [1, 4096].")
    sheet = contact_sheet(args.stage, args.output, times=times, size=args.size, samples=args.samples, view=args.view,
                          force=args.force, lighting=args.lighting, threads=args.threads, frames_dir=args.frames_dir)
    logger.info("wrote %s (%d pictures)", sheet, len(times))
    return int(ExitCode.OK), None
