"""A short, deterministic run of the mutation fuzzer (tools/fuzz.py; the long run is by hand),
and every crashing mutant saved by earlier runs as a regression fixture."""

import os
import sys

import pytest
from conftest import ROOT, SAMPLES, run

from usdmorph.errors import ExitCode

sys.path.insert(0, os.path.join(ROOT, "tools"))
import fuzz  # noqa: E402

CRASHES = os.path.join(ROOT, "tests", "faults", "fuzz_crashes")


def test_short_fuzz_run_finds_no_unhandled_exception(tmp_path):
    stats = fuzz.fuzz(20, seed=11, timeout=20, crashes=str(tmp_path))
    assert stats["mutants"] == 20 * 14
    assert stats["unhandled"] == [], stats["unhandled"]
    assert stats["hang"] == [], stats["hang"]
    documented = {str(int(c)) for c in ExitCode} | {"memory"}
    assert set(stats.get("exit_codes", {})) <= documented, stats["exit_codes"]
    # every mutant is accounted for: accepted, refused with a documented code, or a library crash
    # the child absorbed; and the run exercised both outcomes
    crashed = {}
    for c in stats["crash"]:
        crashed[c["seed"]] = crashed.get(c["seed"], 0) + 1
    assert all(t["ok"] + t["refused"] + crashed.get(name, 0) == 20 for name, t in stats["by_seed"].items())
    assert sum(t["ok"] for t in stats["by_seed"].values()) > 0 and sum(t["refused"] for t in stats["by_seed"].values()) > 0


SAVED = sorted(f for f in os.listdir(CRASHES) if f.endswith((".usda", ".usdc"))) if os.path.isdir(CRASHES) else []


@pytest.mark.skipif(not SAVED, reason="no crashing mutants saved yet")
@pytest.mark.parametrize("name", SAVED)
def test_saved_crashers_end_as_a_clean_error(name, tmp_path, capsys):
    """crash_*: SIGSEGV in Usd.Stage.Open or a value read; hang_*: no answer in 10 s, memory
    growing (faults.md C1, C2). On the reader's budget for their few KB (2 GiB) a hang ends
    either at the timeout or when USD runs out of the memory it may have, whichever is first."""
    target = os.path.join(SAMPLES, "box_to_sphere", "sphere.usda")
    timeout = "4" if name.startswith("hang_") else "20"
    code, _o, err = run([os.path.join(CRASHES, name), target, "-o", tmp_path / "m.usdc", "--read-timeout", timeout], capsys)
    assert code == 65, err
    assert name in err and "Traceback" not in err
    assert ("did not finish" in err or "cannot be opened" in err) if name.startswith("hang_") else True
    assert not (tmp_path / "m.usdc").exists()
