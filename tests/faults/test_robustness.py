"""A crash in a library never takes the run down, and no output is ever lost (issue 3).

Short deterministic versions of the campaigns in tools/campaigns.py."""

import os
import re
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
    assert not (tmp_path / ".m.usdc.lock").exists()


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
    assert (tmp_path / ".m.usdc.lock").exists()  # left by the killed holder, hidden ...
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


def test_a_full_disk_fails_cleanly_and_leaves_no_lock(tmp_path, capsys, monkeypatch):
    """Issue 15, item 7: on a full disk the lock's own few bytes could not be written: exit 70
    (internal error) and ``m.usdc.lock`` left behind. Now the lock holds without them, the run
    ends with the disk-full error (74), and nothing is left beside the output. (By hand, on a
    full 64 KiB tmpfs: exit 74, the folder as it was.)"""
    import errno

    from usdmorph.write import commit

    real_write = os.write

    def full_disk_write(fd, data):
        if b'"pid"' in bytes(data):  # the lock's holder record
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    class Full:
        f_bavail, f_frsize = 0, 4096

    monkeypatch.setattr(commit.os, "write", full_disk_write)
    monkeypatch.setattr(commit.os, "statvfs", lambda _p: Full())
    out = tmp_path / "m.usdc"
    code, _o, err = run([*BOX, "-o", out], capsys)
    assert code == 74, err
    assert "free" in err and err.count("usdmorph: error:") == 1
    assert os.listdir(tmp_path) == []  # no output, no texture folder, no staging, no lock, hidden or not


@pytest.mark.parametrize("flag, where", [("--report", "missing/r.json"), ("--report", "ro/r.json"),
                                         ("--report", "dir"), ("--debug-images", "ro/pics"), ("--debug-images", "afile")])
def test_an_unwritable_report_or_picture_folder_is_refused_before_anything_is_written(tmp_path, capsys, flag, where):
    """Issue 15, item 8: an unwritable --report failed after the output was committed (exit 65,
    output written). Now it is exit 73 before the run, and nothing is written."""
    (tmp_path / "ro").mkdir()
    (tmp_path / "dir").mkdir()
    (tmp_path / "afile").write_text("x")
    os.chmod(tmp_path / "ro", 0o555)
    out = tmp_path / "out" / "m.usdc"
    try:
        if where.startswith("ro/") and os.geteuid() == 0:
            code, err = _without_root_powers([*BOX, "-o", out, flag, tmp_path / where])
        else:
            code, _o, err = run([*BOX, "-o", out, flag, tmp_path / where], capsys)
    finally:
        os.chmod(tmp_path / "ro", 0o755)
    assert code == 73, err
    assert err.count("usdmorph: error:") == 1 and where.split("/")[0] in err
    assert not (tmp_path / "out").exists()


def _without_root_powers(args) -> tuple[int, str]:
    """(exit code, stderr) of the command run as root without the capabilities that let root
    write into a folder whose mode says no (CI runs as root): a read-only folder is then one."""
    import shutil

    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root and util-linux's setpriv is not here to drop CAP_DAC_OVERRIDE")
    done = subprocess.run([setpriv, "--bounding-set=-dac_override,-dac_read_search", "--", sys.executable, "-m", "usdmorph",
                           *map(str, args), "--no-progress"], capture_output=True, text=True, timeout=600)
    return done.returncode, done.stderr


def test_dropping_root_powers_makes_a_read_only_folder_read_only(tmp_path):
    """The helper above does what the test needs: without it, root writes into ``ro/``."""
    if os.geteuid() != 0:
        pytest.skip("only root can write into a read-only folder")
    import shutil

    if shutil.which("setpriv") is None:
        pytest.skip("no setpriv")
    (tmp_path / "ro").mkdir(mode=0o555)
    try:
        done = subprocess.run(["setpriv", "--bounding-set=-dac_override,-dac_read_search", "--", "touch",
                               str(tmp_path / "ro" / "x")], capture_output=True)
        assert done.returncode != 0 and not (tmp_path / "ro" / "x").exists()
    finally:
        os.chmod(tmp_path / "ro", 0o755)


def test_the_readers_budget_follows_the_size_of_the_layers(tmp_path):
    """Issue 15, item 5: the reader's timeout and memory cap grow from a floor with the bytes of
    the layers read, never past the old defaults."""
    from usdmorph.runtime.isolate import DEFAULT_TIMEOUT_S, default_memory_mb, read_budget

    small = tmp_path / "s.usda"
    small.write_bytes(b"#usda 1.0\n")
    assert read_budget([str(small), str(small)]) == (10.0, min(2048, default_memory_mb()))
    big = tmp_path / "b.usdc"
    with open(big, "wb") as f:
        f.truncate(50 * 2**20)  # 50 MiB (sparse)
    seconds, memory = read_budget([str(small), str(big)])
    assert seconds == min(DEFAULT_TIMEOUT_S, 10.0 + 100.0) and memory == min(default_memory_mb(), 2048 + 1200)
    assert read_budget([str(tmp_path / "missing.usda")]) == (10.0, min(2048, default_memory_mb()))
    # a small root layer whose payloads sit beside it, or below: they count
    root = tmp_path / "asset" / "root.usda"
    (tmp_path / "asset" / "payloads").mkdir(parents=True)
    root.write_bytes(b"#usda 1.0\n")
    with open(tmp_path / "asset" / "payloads" / "geo.usdc", "wb") as f:
        f.truncate(10 * 2**20)
    assert read_budget([str(root)]) == (min(DEFAULT_TIMEOUT_S, 30.0), min(default_memory_mb(), 2048 + 240))


def test_a_few_kb_that_nest_without_end_are_refused_on_the_default_budget(tmp_path, capsys):
    """faults.md C6: 200 KB of nested tuples grew the reader past 4 GiB over 25-41 s on 0.4.0's
    defaults (120 s, half the machine). On the budget of its size (10 s, 2 GiB) it is refused
    as a memory or time problem, naming the file (by hand: exit 33 after 7.5 s)."""
    deep = tmp_path / "deep.usda"
    deep.write_bytes(b'#usda 1.0\ndef Mesh "M" {\n double3 a = ' + b"(" * 100_000 + b"1" + b")" * 100_000 + b"\n}\n")
    code, _o, err = run([deep, BOX[1], "-o", tmp_path / "m.usdc"], capsys)
    assert code in (33, 65), err
    assert "deep.usda" in err and re.search(r"more than the 20\d\d MiB|within 1\d(\.\d)? s", err), err
    assert not (tmp_path / "m.usdc").exists()


def _damaged(path, how):
    data = bytearray(open(path, "rb").read())
    if how == "zeroed chunk":
        data[len(data) // 2: len(data) // 2 + 4096] = bytes(4096)
    elif how == "not an exr":
        data = bytearray(b"P6\n4 4\n255\n" + bytes(48))
    else:  # truncated at that fraction
        data = data[: int(len(data) * float(how))]
    open(path, "wb").write(bytes(data))


@pytest.mark.parametrize("tiled", [False, True], ids=["scanlines", "tiled MIP"])
@pytest.mark.parametrize("how", ["0.5", "0.99", "0.9999", "zeroed chunk", "not an exr"])
def test_the_read_back_refuses_a_damaged_exr_and_passes_a_whole_one(tmp_path, how, tiled):
    # scanline files are decoded by OpenEXR, tiled ones level by level by OpenImageIO
    import numpy as np

    from usdmorph.errors import WriteError
    from usdmorph.write.image_write import verify_exr, write_exr

    rng = np.random.default_rng(7)
    path = str(tmp_path / "t.exr")
    write_exr(path, rng.random((96, 160, 3), dtype=np.float32), tiled=tiled)  # noise: ZIP leaves it large
    verify_exr(path, (160, 96))
    with pytest.raises(WriteError, match="does not read back complete"):
        verify_exr(path, (96, 160))  # the wrong size
    _damaged(path, how)
    with pytest.raises(WriteError, match=r"written texture '.*t\.exr' does not read back complete"):
        verify_exr(path, (160, 96))


def test_a_signal_whose_exception_was_swallowed_ends_the_run_at_the_next_step():
    """Python raises a signal handler's exception wherever the main thread is; inside a
    finaliser or a library's blanket except it is dropped. The step timer raises it again."""
    from usdmorph.runtime import lifecycle, progress

    timer = progress.StepTimer()
    try:
        lifecycle.on_sigint(signal.SIGINT, None)
    except KeyboardInterrupt:
        pass  # swallowed on its way
    try:
        with pytest.raises(KeyboardInterrupt):
            with timer.step("next", "the next step"):
                pass
        lifecycle.signals_handled()
        with timer.step("after", "a step once the command line has reported it"):
            pass
    finally:
        lifecycle.signals_handled()


def test_a_signal_stops_a_compiled_kernel_in_the_middle(tmp_path):
    """Issue 24: a kernel launched from the main thread asks Python for signals as it runs: a
    SIGINT during a large warp stops it before its last row (the rows after stay unwritten)."""
    script = tmp_path / "k.py"
    script.write_text(
        "import signal, sys, threading, os, numpy as np\n"
        "from usdmorph._kernels import sampling\n"
        "h = w = 4096\n"
        "tri_id = np.zeros((h, w), np.int32); inside = np.zeros((h, w), bool); bary = np.full((h, w, 3), 1 / 3, np.float32)\n"
        "tri = np.array([[[0.1, 0.1], [0.9, 0.1], [0.5, 0.9]]]); jac = np.zeros((1, 2, 2)); subs = np.full(1, 8, np.int32)\n"
        "tex = np.ones((64, 64, 3), np.float32); out = np.full((h, w, 3), np.nan, np.float32)\n"
        "threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
        "try:\n"
        "    sampling.sample(tri_id, inside, bary, tri, jac, subs, tex, 0, 0, 3, 3, out)  # lanczos3, 8x8 sub-samples: slow\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', int(np.isnan(out[-1, -1, 0])))\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert done.stdout.split() == ["interrupted", "1"], (done.stdout, done.stderr[-2000:])
