"""``usdmorph morph SOURCE TARGET -o OUT``: one morph, its options from the table."""

from __future__ import annotations

import argparse
import logging

from ..errors import ExitCode
from ..options import MorphOptions, from_namespace, morph_parser

#: imported before the SIGTERM handler is set (``cli.main``): the pipeline and, through it, the
#: USD, OpenImageIO and OpenEXR extension modules the run's main thread uses
IMPORTS_FIRST = ("usdmorph.pipeline",)


def early(args: argparse.Namespace):
    """Before the imports (``cli.main``): start the reader's child, so its interpreter and USD
    load while this process imports the pipeline and takes the output's lock. Not for
    --skip-unchanged, which may need no reading at all. Returns what ends it when ``main()``
    returns and no read took it (the run was refused, skipped or stopped first)."""
    from ..read.inputs import drop_reader, start_reader

    if not getattr(args, "skip_unchanged", False):
        start_reader()
    return drop_reader


def parser() -> argparse.ArgumentParser:
    return morph_parser()


def run(args: argparse.Namespace, logger: logging.Logger) -> tuple[int, dict]:
    """(exit code, the report, which --json prints)."""
    from ..pipeline import morph
    from ..runtime import progress

    options = from_namespace(MorphOptions, args)  # a usage error is exit 64 before anything runs
    with progress.steps(enabled=not args.no_progress):
        result = morph(args.source, args.target, args.output, options)
    if result.report.get("skipped"):
        logger.info("%s is up to date: nothing to do", result.output)
    else:
        uv = result.report["shared_uv"]
        logger.info("wrote %s (%s shared map: charts %d, flipped triangles %d, overlap %.4f%%)", result.output,
                    uv["method"], uv["quality"]["charts"], uv["flipped_triangles"], 100 * uv["quality"]["overlap"])
    return int(ExitCode.OK), result.report
