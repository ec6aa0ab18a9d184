"""``usdmorph preview STAGE -o SHEET.png``: its options from the table (the rendering is
``preview/render.py``)."""

from __future__ import annotations

import argparse
import logging

from ..errors import ExitCode
from ..options import PreviewOptions, from_namespace, preview_parser


def parser() -> argparse.ArgumentParser:
    return preview_parser()


def run(args: argparse.Namespace, logger: logging.Logger) -> tuple[int, None]:
    o = from_namespace(PreviewOptions, args)
    from ..preview.render import contact_sheet

    sheet = contact_sheet(o.stage, o.output, times=o.times, size=o.size, samples=o.samples, view=o.view,
                          force=o.force, lighting=o.lighting, threads=o.threads, frames_dir=o.frames_dir)
    logger.info("wrote %s (%d pictures)", sheet, len(o.times))
    return int(ExitCode.OK), None
