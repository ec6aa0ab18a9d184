"""The ``usdmorph`` command: ``main(argv) -> int``, logging, exit codes. The only package that
prints; nothing imports it.

Verbs: ``usdmorph morph SOURCE TARGET -o OUT`` (also the bare ``usdmorph SOURCE TARGET -o OUT``;
``morph.py``), ``usdmorph batch MANIFEST`` (``farm/batch.py``) and ``usdmorph preview STAGE -o
SHEET.png`` (``preview/render.py``). Each verb module has ``parser()`` (rendered from the option table,
``usdmorph/options.py``) and ``run(args, logger) -> (exit code, what --json prints)``.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import logging
import os
import signal
import sys
import traceback

from ..errors import ExitCode, UsdMorphError, safe_text
from ..runtime.lifecycle import Terminated, die_with_parent, main_thread, on_sigint, on_sigterm, signals_handled
from . import batch, morph, preview
from .common import logging_for

VERBS = {"morph": morph, "batch": batch, "preview": preview}
#: what an interrupted verb leaves
_UNDONE = {"morph": "nothing was written.", "preview": "nothing was written.",
           "batch": "the rows that had finished are kept; the running ones were stopped and left nothing."}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    verb = _verb(argv)
    if argv and argv[0] == verb:
        argv.pop(0)
    try:
        args = VERBS[verb].parser().parse_args(argv)
    except SystemExit as exc:  # argparse printed its message
        return int(ExitCode.OK if exc.code in (0, None) else ExitCode.USAGE)
    with contextlib.ExitStack() as scope:
        try:
            logger = scope.enter_context(logging_for(args))
        except SystemExit as exc:
            print(exc, file=sys.stderr)
            return int(ExitCode.USAGE)
        return _run_verb(verb, args, logger, scope)


def _run_verb(verb: str, args, logger: logging.Logger, scope: contextlib.ExitStack) -> int:
    """The verb's run, its signals and its errors; ``scope`` closes what the run opened (the
    logging, an early reader child) when ``main()`` returns, whichever way."""
    # the libraries' extension modules load before SIGTERM becomes an exception: one raised
    # inside an extension's initialisation turns into a SystemError, which the USD library's
    # own import code can swallow (the run then went on, deaf to the signal). Until the
    # handler is set, SIGTERM ends the process outright, before anything is written.
    if hasattr(VERBS[verb], "early"):
        scope.callback(VERBS[verb].early(args))
    for name in getattr(VERBS[verb], "IMPORTS_FIRST", ()):
        importlib.import_module(name)
    signals_handled()
    previous = (signal.signal(signal.SIGTERM, on_sigterm), signal.signal(signal.SIGINT, on_sigint)) if main_thread() else None
    if not die_with_parent():
        print(f"usdmorph: error: terminated; {_UNDONE[verb]}", file=sys.stderr)
        return int(ExitCode.TERMINATED)
    try:
        code, payload = VERBS[verb].run(args, logger)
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
    except Terminated:
        print(f"usdmorph: error: terminated; {_UNDONE[verb]}", file=sys.stderr)
        return int(ExitCode.TERMINATED)
    except Exception as exc:  # noqa: BLE001 - a bug: say so, keep the traceback optional
        if _terminated_inside(exc):  # SIGTERM landed inside a library's call, which wrapped it
            print(f"usdmorph: error: terminated; {_UNDONE[verb]}", file=sys.stderr)
            return int(ExitCode.TERMINATED)
        if args.traceback:
            traceback.print_exc()
        logger.debug("internal error", exc_info=True)
        print(f"usdmorph: error: internal error ({type(exc).__name__}: {safe_text(exc)}); "
              "please report it with the output of --traceback.", file=sys.stderr)
        return int(ExitCode.SOFTWARE)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous[0])
            signal.signal(signal.SIGINT, previous[1])
        signals_handled()
        for h in logging.getLogger("usdmorph").handlers:
            h.flush()


def _verb(argv: list[str]) -> str:
    """The verb a command line names (``morph`` when it names none)."""
    return argv[0] if argv and argv[0] in VERBS else "morph"


def _terminated_inside(exc: BaseException) -> bool:
    """Whether ``exc`` wraps a ``Terminated`` (a SystemError from an extension module that was
    running when the signal's exception was raised)."""
    seen = 0
    while exc is not None and seen < 16:
        if isinstance(exc, Terminated):
            return True
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return False


def entry() -> None:
    """The ``usdmorph`` command. Once its work is done and said (every output committed, the
    report written, the streams flushed), the process ends without the interpreter's teardown:
    half a second of freeing arrays and unloading USD, numba and OpenImageIO that nothing
    needs (a library's own call to main() still returns normally). ``batch`` ends normally:
    its cluster's workers are shut down by the interpreter's exit handlers."""
    code = main()
    if _verb(sys.argv[1:]) == "batch":
        sys.exit(code)
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing left to say there
            pass
    os._exit(code)
