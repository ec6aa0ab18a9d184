"""Progress on a terminal (tqdm): a bar over a morph's steps or a batch's rows, drawn only when
stderr is a terminal, so farm logs get the plain log lines and no control characters. While a
bar is shown, usdmorph's log lines are written above it instead of through it."""

from __future__ import annotations

import contextlib
import logging
import sys
import time

from . import console
from .lifecycle import raise_pending

_bars: list = []  # the innermost bar last


def interactive() -> bool:
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


@contextlib.contextmanager
def steps(enabled: bool = True, total: int | None = None, unit: str = "step", what: str = "usdmorph"):
    """Within this block, ``advance(message)`` moves a bar (when ``enabled`` and on a terminal)."""
    if not (enabled and interactive()):
        yield None
        return
    from tqdm import tqdm
    from tqdm.contrib.logging import logging_redirect_tqdm

    with logging_redirect_tqdm(loggers=[logging.getLogger("usdmorph")]):
        console.guard(logging.getLogger("usdmorph"))  # tqdm's handler waits for a decoder too
        fmt = ("{desc}: {n_fmt}/{total_fmt} " + unit + "s |{bar}| {elapsed}<{remaining} {postfix}" if total
               else "{desc}: {elapsed} {postfix}")
        bar = tqdm(total=total, unit=unit, desc=what, file=sys.stderr, dynamic_ncols=True, leave=False, bar_format=fmt)
        _bars.append(bar)
        try:
            yield bar
        finally:
            _bars.remove(bar)
            bar.close()


def advance(message: str = "", count: int = 1) -> None:
    """One more step (or row) done; ``message`` names what runs now."""
    if _bars:
        bar = _bars[-1]
        if message:
            bar.set_postfix_str(message[:60], refresh=False)
        with console.free() as free:
            if free:
                bar.update(count)
            else:  # a decoder holds stderr: counted now, drawn at the next refresh
                bar.n += count


def note(message: str) -> None:
    """Name what runs now within a step (the file being written, the texture being warped)."""
    if _bars:
        with console.free() as free:
            _bars[-1].set_postfix_str(message[:60], refresh=free)


class StepTimer:
    """The named steps of a run: each logs its message, moves the bar and records its seconds
    (``times``, the report's ``timings_s``)."""

    def __init__(self):
        self.times: dict[str, float] = {}

    @contextlib.contextmanager
    def step(self, name: str, message: str):
        raise_pending()  # a signal whose exception was swallowed on its way ends the run here
        logging.getLogger("usdmorph").info(message)
        advance(message)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.times[name] = round(time.perf_counter() - t0, 4)
        raise_pending()
