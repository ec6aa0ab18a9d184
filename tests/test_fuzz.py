"""A short, deterministic run of the mutation fuzzer (tools/fuzz.py; the long run is by hand),
and every crashing mutant saved by earlier runs as a regression fixture."""

import os
import sys

import pytest

from conftest import ROOT, SAMPLES, run
from usdmorph.errors import ExitCode

sys.path.insert(0, os.path.join(ROOT, "tools"))
import fuzz  # noqa: E402

CRASHES = os.path.join(ROOT, "tests", "fuzz_crashes")


def test_short_fuzz_run_finds_no_unhandled_exception(tmp_path):
    stats = fuzz.fuzz(20, seed=11, timeout=20, crashes=str(tmp_path))
    assert stats["mutants"] == 20 * 14
    assert stats["unhandled"] == [], stats["unhandled"]
    assert stats["hang"] == [], stats["hang"]
    documented = {str(int(c)) for c in ExitCode} | {"memory"}
    assert set(stats.get("exit_codes", {})) <= documented, stats["exit_codes"]
    # every seed kind was both accepted (some mutants still decode) or refused cleanly
    assert all(t["ok"] + t["refused"] == 20 for t in stats["by_seed"].values()) or stats["crash"]


SAVED = sorted(f for f in os.listdir(CRASHES) if f.endswith((".usda", ".usdc"))) if os.path.isdir(CRASHES) else []


@pytest.mark.skipif(not SAVED, reason="no crashing mutants saved yet")
@pytest.mark.parametrize("name", SAVED)
def test_saved_crashers_end_as_a_clean_error(name, tmp_path, capsys):
    target = os.path.join(SAMPLES, "box_to_sphere", "sphere.usda")
    code, _o, err = run([os.path.join(CRASHES, name), target, "-o", tmp_path / "m.usdc", "--read-timeout", "20"], capsys)
    assert code == 65, err
    assert name in err and "Traceback" not in err
