"""The fault-injection suite: every catalogue row with a non-zero exit (shared/faults.md §3).

For each generated fixture: the documented exit code, exactly one error line naming the file
(and the prim), no traceback, nothing written, and a previous output left byte-identical."""

import os

import pytest
from conftest import run
from fault_fixtures import cases

from usdmorph.errors import ExitCode

CASES = cases()
DOCUMENTED = {int(c) for c in ExitCode}


def _tree(folder):
    """Every file (with its bytes) and folder below ``folder``."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs:
            out[os.path.relpath(os.path.join(root, name), folder) + "/"] = b""
        for name in files:
            path = os.path.join(root, name)
            if os.path.islink(path):
                out[os.path.relpath(path, folder)] = ("link", os.readlink(path))
            else:
                out[os.path.relpath(path, folder)] = open(path, "rb").read()
    return out


def test_the_battery_reaches_every_failure_class_of_the_tool():
    """Each exit code a user's input can cause (the error tree's classes) is what at least one
    case of the battery expects."""
    import inspect

    from usdmorph import errors

    raised = {cls.exit_code for _n, cls in inspect.getmembers(errors, inspect.isclass)
              if issubclass(cls, errors.UsdMorphError) and cls is not errors.UsdMorphError}
    expected = {int(c.code) for c in CASES}
    # memory (33), a full disk (74) and a held lock (75) need a process set up for them: they
    # are test_robustness.py's (the memory cap, statvfs and OutputLock cases), not the battery's
    elsewhere = {errors.ExitCode.SOFTWARE, errors.ExitCode.RESOURCES, errors.ExitCode.IO, errors.ExitCode.LOCKED}
    assert {int(code) for code in raised - elsewhere} <= expected, sorted(raised - elsewhere)
    assert len({c.id for c in CASES}) == len(CASES)  # one id each


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_fault(case, tmp_path, capsys):
    argv, needles = case.make(str(tmp_path))
    if case.previous_output:
        code, _o, err = run([*argv, "-q"], capsys)
        assert code == 0, err
    before = _tree(tmp_path)
    code, _out, err = run([*argv, *case.extra], capsys)
    assert code in DOCUMENTED
    assert code == case.code, err
    lines = [line for line in err.splitlines() if line.startswith("usdmorph: error: ")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    after = _tree(tmp_path)
    assert after == before, sorted(set(after) ^ set(before))  # nothing written, nothing changed
