"""What every verb shares on the command line: logging to stderr and to ``--log-file``."""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys

from ..runtime import console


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
            raise SystemExit(f"usdmorph: error: usage: cannot open --log-file {args.log_file!r}: {exc.strerror}") from None
        file_handler.setFormatter(logging.Formatter("%(asctime)s %(process)d %(levelname)s %(message)s"))
        file_handler.setLevel(logging.DEBUG)
        logger.addHandler(file_handler)
        logger.setLevel(logging.DEBUG)
    logger.propagate = False
    console.guard(logger)  # a decoder catching libpng's lines in another thread holds ours meanwhile
    return logger


@contextlib.contextmanager
def logging_for(args: argparse.Namespace):
    """``setup_logging`` for as long as a ``main()`` runs, then the "usdmorph" logger as it was
    (its handlers, level and propagation; ours flushed and closed) and fd 2 no longer guarded, so
    a process that calls ``main()`` (a test, a TD's session) gets its logging back."""
    logger = logging.getLogger("usdmorph")
    saved = (list(logger.handlers), logger.level, logger.propagate)
    try:
        yield setup_logging(args)
    finally:
        ours = [h for h in logger.handlers if h not in saved[0]]
        console.unguard(logger)
        for handler in ours:
            handler.flush()
            handler.close()
        logger.handlers[:], logger.level, logger.propagate = saved[0], saved[1], saved[2]
