"""A crash in a library never takes the run down, and no output is ever lost (issue 3).

Short deterministic versions of the campaigns in tools/campaigns.py."""

import os
import resource
import signal
import subprocess
import sys

import pytest
from conftest import ROOT, SAMPLES, run

from usdmorph.errors import ExitCode, InputError, ResourceError
from usdmorph.runtime.isolate import run_isolated
from usdmorph.write.commit import OutputLock

sys.path.insert(0, os.path.join(ROOT, "tools"))
import campaigns  # noqa: E402

BOX = [os.path.join(SAMPLES, "box_to_sphere", n) for n in ("box.usda", "sphere.usda")]


def test_a_segfault_in_the_child_is_an_error_naming_the_file():
    with pytest.raises(InputError, match=r"reading 'bad.usdc' crashed the USD library \(SIGSEGV\)"):
        run_isolated("crashers", "segfault", {}, what="reading", path="bad.usdc", timeout=30)


def test_a_hang_in_the_child_times_out():
    with pytest.raises(InputError, match=r"'slow.usda' did not finish within 1 s.*--read-timeout"):
        run_isolated("crashers", "hang", {}, what="reading", path="slow.usda", timeout=1)


def test_running_out_of_memory_in_the_child_is_a_resource_error():
    with pytest.raises(ResourceError, match=r"needs more than the 3000 MiB allowed.*--read-memory-mb") as info:
        run_isolated("crashers", "eat_memory", {}, what="reading", path="big.usdc", memory_mb=3000)
    assert info.value.exit_code == ExitCode.RESOURCES


def test_the_childs_own_errors_and_results_come_back():
    with pytest.raises(InputError, match="passed through"):
        run_isolated("crashers", "refuse", {}, what="reading", path="x")
    assert run_isolated("crashers", "answer", {"x": 3}, what="reading", path="x") == {"x": 3}


def test_deeply_nested_usda_is_stopped_not_fatal(tmp_path, capsys):
    """faults.md C6: a 200 KB .usda nested 100,000 deep ran 13 minutes, then the OOM killer."""
    bad = tmp_path / "deep.usda"
    depth = 100_000
    bad.write_text('#usda 1.0\ndef Mesh "M"\n{\n    double3 a = ' + "(" * depth + "1" + ")" * depth + "\n}\n")
    code, _o, err = run([bad, BOX[1], "-o", tmp_path / "m.usdc", "--read-timeout", "3"], capsys)
    assert code == 65, err
    assert "deep.usda" in err and "did not finish within 3 s" in err
    assert not (tmp_path / "m.usdc").exists()


def test_composition_errors_touching_the_mesh_are_refused(tmp_path, capsys):
    layer = tmp_path / "comp.usda"
    text = open(BOX[0], encoding="utf-8").read().replace('def Xform "Box" (', 'def Xform "Box" (\n    references = @./missing.usda@', 1)
    layer.write_text(text)
    os.symlink(os.path.join(SAMPLES, "box_to_sphere", "box.png"), tmp_path / "box.png")
    code, _o, err = run([layer, BOX[1], "-o", tmp_path / "m.usdc"], capsys)
    assert code == 65, err
    assert "composition error in" in err and "comp.usda" in err and "</Box/Mesh>" in err and "missing.usda" in err


def test_a_held_lock_makes_a_second_writer_exit_75(tmp_path, capsys):
    out = tmp_path / "m.usdc"
    with OutputLock(str(out)):
        code, _o, err = run([*BOX, "-o", out], capsys)
    assert code == 75, err
    assert "another usdmorph" in err and "m.usdc" in err and f"pid {os.getpid()}" in err
    assert not out.exists()
    assert run([*BOX, "-o", out, "-q"], capsys)[0] == 0
    assert not (tmp_path / "m.usdc.lock").exists()


def test_a_killed_lock_holder_does_not_leave_the_output_stuck(tmp_path, capsys):
    out = tmp_path / "m.usdc"
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; sys.path.insert(0, %r); from usdmorph.write.commit import OutputLock;"
        "l = OutputLock(%r).acquire(); print('held', flush=True); time.sleep(60)") % (ROOT, str(out))],
        stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    assert run([*BOX, "-o", out, "-q"], capsys)[0] == 75
    holder.kill()
    holder.wait()
    assert (tmp_path / "m.usdc.lock").exists()  # left by the killed holder ...
    assert run([*BOX, "-o", out, "-q"], capsys)[0] == 0  # ... and reused
    assert campaigns.strays(str(out)) == []


def test_staging_left_by_a_killed_run_is_removed_by_the_next(tmp_path, capsys):
    out = tmp_path / "m.usdc"
    stale = tmp_path / ".m.usdc.staging-dead1234"
    (stale / "textures").mkdir(parents=True)
    (stale / "textures" / "x.exr").write_bytes(b"partial")
    assert run([*BOX, "-o", out, "-q"], capsys)[0] == 0
    assert not stale.exists() and campaigns.strays(str(out)) == []


def _limited(limit):
    def pre():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return pre


def test_a_file_size_limit_fails_with_74_and_keeps_the_previous_output(tmp_path):
    out = tmp_path / "m.usdc"
    cmd = [sys.executable, "-m", "usdmorph", *BOX, "-o", str(out), "-q"]
    subprocess.run(cmd, check=True)
    before = campaigns.snapshot(str(out))
    proc = subprocess.run([*cmd, "--force", "--frames", "1:10"], preexec_fn=_limited(30_000), capture_output=True, text=True)
    assert proc.returncode == 74, proc.stderr
    line = [x for x in proc.stderr.splitlines() if "error:" in x]
    assert len(line) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert campaigns.snapshot(str(out)) == before
    assert campaigns.strays(str(out)) == [] and campaigns.orphans(str(out)) == 0


@pytest.mark.parametrize("sig,code,word", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
def test_a_signal_cleans_up_and_exits_with_its_code(tmp_path, sig, code, word):
    out = tmp_path / "m.usdc"
    proc = subprocess.Popen([sys.executable, "-m", "usdmorph", *campaigns.SAMPLE, "-o", str(out), "--texture-size", "4096"],
                            stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:
        if "warping" in line:
            break
    proc.send_signal(sig)
    _rest = proc.stderr.read()
    assert proc.wait(timeout=60) == code, _rest
    assert word in _rest
    assert not out.exists() and os.listdir(tmp_path) == []


def test_kills_at_random_moments_leave_the_old_or_the_new_output():
    figures = campaigns.kill_campaign(runs=4, seed=1, size="256")
    assert figures["corrupt"] == 0 and figures["absent"] == 0, figures
    assert figures["strays_after_clean_run"] == 0, figures


def test_concurrent_writers_give_exactly_one_complete_result():
    figures = campaigns.concurrent_campaign(trials=2, writers=(3,), size="128")
    assert figures["3"]["mixed_or_corrupt"] == 0 and figures["3"]["strays"] == 0, figures
    assert set(figures["3"]["exit_codes"]) <= {"0", "75"}, figures
    assert figures["after_killed_holder_exit"] == 0


def test_a_reader_starved_of_memory_is_exit_33_not_a_crash(tmp_path, capsys):
    """faults.md C4: USD segfaults or raises under a tight address-space limit; either way the
    parent reports it."""
    code, _o, err = run([*BOX, "-o", tmp_path / "m.usdc", "--read-memory-mb", "400"], capsys)
    assert code in (33, 65), err
    assert "box.usda" in err and "Traceback" not in err
    assert not (tmp_path / "m.usdc").exists()


def test_a_script_without_a_main_guard_can_call_morph(tmp_path):
    """The reader's child is a fresh interpreter: it must not re-run the caller's script (as
    multiprocessing's spawn would)."""
    script = tmp_path / "td.py"
    out = tmp_path / "m.usdc"
    script.write_text(
        "import usdmorph\n"
        f"print('run', flush=True)\n"
        f"r = usdmorph.morph({BOX[0]!r}, {BOX[1]!r}, {str(out)!r})\n"
        "print(round(r.report['shared_uv']['rotation_degrees'], 3))\n"
    )
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["run", "120.0"]  # the script ran exactly once
