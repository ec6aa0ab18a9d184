"""Which processes are running, from /proc (Linux): for the tests and campaigns that check a
stopped batch left no row behind."""

from __future__ import annotations

import os


def row_processes(marker: str) -> list[int]:
    """The pids of ``usdmorph morph`` processes whose command line holds ``marker``."""
    pids = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if " morph " in cmd and marker in cmd:
                pids.append(int(pid))
    return pids
