"""usdmorph batch (issue 7): manifests, the local pool and a real Dask LocalCluster, retries,
skipping what is up to date, and the summary."""

from __future__ import annotations

import hashlib
import json
import os
import shutil

import pytest
from conftest import run
from hypothesis import given, settings
from hypothesis import strategies as st
from procs import row_processes

from usdmorph.errors import UsageError
from usdmorph.farm.manifest import read_manifest


def _pairs(tmp_path, samples):
    """Copies of the two sample pairs (so a test may edit them) and a JSON manifest of both."""
    for name in ("box_to_sphere", "blob_to_peanut"):
        shutil.copytree(os.path.join(samples, name), tmp_path / name)
    rows = [{"source": "box_to_sphere/box.usda", "target": "box_to_sphere/sphere.usda", "output": "out/box.usdc",
             "texture_size": 64, "frames": "1:24"},
            {"source": "blob_to_peanut/blob.usda", "target": "blob_to_peanut/peanut.usda", "output": "out/blob.usdc",
             "texture_size": 64, "filter": "bilinear", "material_interface": True}]
    manifest = tmp_path / "jobs.json"
    manifest.write_text(json.dumps(rows))
    return manifest, rows


def _digests(folder) -> dict:
    out = {}
    for d, _s, files in os.walk(folder):
        for f in files:
            path = os.path.join(d, f)
            with open(path, "rb") as f:
                out[os.path.relpath(path, folder)] = hashlib.sha256(f.read()).hexdigest()
    return out


def test_json_and_csv_manifests_give_the_same_rows(tmp_path, samples):
    manifest, _rows = _pairs(tmp_path, samples)
    csv = tmp_path / "jobs.csv"
    csv.write_text("source,target,output,texture_size,frames,filter,material_interface\n"
                   "box_to_sphere/box.usda,box_to_sphere/sphere.usda,out/box.usdc,64,1:24,,\n"
                   "blob_to_peanut/blob.usda,blob_to_peanut/peanut.usda,out/blob.usdc,64,,bilinear,true\n")
    a, b = read_manifest(str(manifest)), read_manifest(str(csv))
    assert [r.argv() for r in a] == [r.argv() for r in b]
    assert a[0].source == str(tmp_path / "box_to_sphere" / "box.usda")  # relative to the manifest
    assert "--material-interface" in a[1].args and "--frames" not in a[1].args


@pytest.mark.parametrize("row, message", [
    ({"source": "a", "target": "b"}, r"row 1 has no output"),
    ({"source": "a", "target": "b", "output": "c", "frmaes": "1:2"}, r"row 1 has an unknown option 'frmaes'"),
    ({"source": "a", "target": "b", "output": "c", "filter": "sinc"}, r"row 1: argument --filter: invalid choice"),
    ({"source": "a", "target": "b", "output": "c", "tiled": "maybe"}, r"row 1: tiled is a flag"),
    ({"source": "a", "target": "b", "output": "c", "json": True}, r"row 1 sets 'json', which the batch sets"),
])
def test_a_bad_row_stops_the_batch_before_anything_runs(tmp_path, row, message):
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps([row]))
    with pytest.raises(UsageError, match=message):
        read_manifest(str(manifest))


def test_two_rows_writing_one_output_are_refused(tmp_path):
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps([{"source": "a", "target": "b", "output": "o.usdc"}] * 2))
    with pytest.raises(UsageError, match="rows 1 and 2 write the same output"):
        read_manifest(str(manifest))


def test_local_batch_makes_skips_and_remakes(tmp_path, samples, capsys):
    manifest, _rows = _pairs(tmp_path, samples)
    code, _out, err = run(["batch", manifest, "--workers", "2", "--log-dir", tmp_path / "logs"], capsys)
    assert code == 0, err
    for n in (1, 2):  # each row's own log, at debug level
        assert " INFO building the shared UV map" in (tmp_path / "logs" / f"row{n:04d}.log").read_text()
    summary = json.loads((tmp_path / "jobs.summary.json").read_text())
    assert summary["counts"] == {"ok": 2, "skipped": 0, "failed": 0}
    assert "row  status" in err and "2 made, 0 up to date" in err
    first = _digests(tmp_path / "out")

    code, out, err = run(["batch", manifest, "--dry-run", "--json"], capsys)  # what a run would do: skip both
    assert code == 0 and [r["action"] for r in json.loads(out)["rows"]] == ["skip", "skip"]
    code, _out, err = run(["batch", manifest, "--workers", "2"], capsys)  # nothing changed: both skipped
    assert code == 0 and json.loads((tmp_path / "jobs.summary.json").read_text())["counts"]["skipped"] == 2
    assert _digests(tmp_path / "out") == first

    # a new texture for one pair: that row is made again, the other is still up to date
    tex = tmp_path / "blob_to_peanut" / "peanut.exr"
    import OpenImageIO as oiio
    half = oiio.ImageBufAlgo.mul(oiio.ImageBuf(str(tex)), 0.5)
    assert half.write(str(tex))
    code, out, err = run(["batch", manifest, "--dry-run", "--json"], capsys)
    assert [r["action"] for r in json.loads(out)["rows"]] == ["skip", "remake"]
    code, out, err = run(["batch", manifest, "--workers", "1", "--json"], capsys)
    assert code == 0, err
    rows = {r["row"]: r for r in json.loads(out)["rows"]}
    assert rows[1]["status"] == "skipped" and rows[2]["status"] == "ok"

    code, out, err = run(["batch", manifest, "--force", "--json"], capsys)  # --force makes every row
    assert code == 0 and json.loads(out)["counts"]["ok"] == 2


def test_a_rows_own_report_and_threads_win(tmp_path, samples, capsys):
    from usdmorph.farm.rows import row_command

    manifest, rows = _pairs(tmp_path, samples)
    rows[0].update(report="reports/box.json", threads=1)
    (tmp_path / "reports").mkdir()
    manifest.write_text(json.dumps(rows))
    row = read_manifest(str(manifest))[0]
    argv = row_command(row, False, 2, "/tmp/x.json")
    assert argv.count("--report") == 1 and argv.count("--threads") == 1
    assert argv[argv.index("--threads") + 1] == "1"
    code, out, err = run(["batch", manifest, "--json"], capsys)
    assert code == 0, err
    digest = json.loads((tmp_path / "reports" / "box.json").read_text())["job_digest"]
    assert json.loads(out)["rows"][0]["job_digest"] == digest


def test_a_failing_row_does_not_stop_the_others_and_is_retried_only_when_it_may_pass(tmp_path, samples, capsys):
    manifest, rows = _pairs(tmp_path, samples)
    rows.append({"source": "missing.usda", "target": "box_to_sphere/sphere.usda", "output": "out/missing.usdc"})
    manifest.write_text(json.dumps(rows))
    # a run holding row 1's lock: exit 75, which a second try may pass
    from usdmorph.write.commit import OutputLock

    (tmp_path / "out").mkdir()
    with OutputLock(str(tmp_path / "out" / "box.usdc")):
        code, out, err = run(["batch", manifest, "--retries", "1", "--json", "--summary", tmp_path / "s.json"], capsys)
    assert code == 1
    result = {r["row"]: r for r in json.loads(out)["rows"]}
    assert result[1]["status"] == "failed" and result[1]["exit_code"] == 75 and result[1]["attempts"] == 2
    assert result[2]["status"] == "ok"
    assert result[3]["exit_code"] == 66 and result[3]["attempts"] == 1 and "missing.usda" in result[3]["message"]
    assert json.loads((tmp_path / "s.json").read_text())["counts"] == {"ok": 1, "skipped": 0, "failed": 2}
    assert "trying again (1 of 1)" in err


def test_a_dask_local_cluster_makes_the_same_files(tmp_path, samples, capsys):
    pytest.importorskip("distributed")
    manifest, _rows = _pairs(tmp_path, samples)
    code, out, err = run(["batch", manifest, "--local-cluster", "2", "--json"], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["executor"].startswith("dask LocalCluster, 2 workers") and summary["counts"]["ok"] == 2
    dask_files = _digests(tmp_path / "out")
    shutil.rmtree(tmp_path / "out")
    code, out, err = run(["batch", manifest, "--workers", "2", "--json"], capsys)
    assert code == 0, err
    assert _digests(tmp_path / "out") == dask_files  # the same jobs, the same bytes
    assert [r["job_digest"] for r in json.loads(out)["rows"]] == [r["job_digest"] for r in summary["rows"]]

    # a scheduler that is already running, reached by its address
    from distributed import LocalCluster

    shutil.rmtree(tmp_path / "out")
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
        code, out, err = run(["batch", manifest, "--scheduler", cluster.scheduler_address, "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["executor"] == f"dask {cluster.scheduler_address}"
    assert _digests(tmp_path / "out") == dask_files


def test_an_unreachable_scheduler_is_a_usage_error(monkeypatch):
    distributed = pytest.importorskip("distributed")
    from usdmorph.farm.batch import open_cluster

    def refuse(address, timeout):
        raise OSError(f"Timed out trying to connect to {address} after {timeout}")

    monkeypatch.setattr(distributed, "Client", refuse)
    with pytest.raises(UsageError, match=r"cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'.*check the address"):
        open_cluster("tcp://127.0.0.1:9", None)


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to find the row processes")
@pytest.mark.parametrize("how", ["SIGTERM", "SIGKILL"])
def test_a_stopped_batch_stops_its_running_rows(tmp_path, samples, how):
    """SIGTERM: the batch stops its rows and says so. SIGKILL (the batch gets no say): each row
    is told by Linux that its parent died and ends itself. Either way nothing is left."""
    import signal
    import subprocess
    import sys
    import time

    manifest, rows = _pairs(tmp_path, samples)
    for r in rows:
        r["texture_size"] = 4096  # long enough to be caught running
    manifest.write_text(json.dumps(rows))
    proc = subprocess.Popen([sys.executable, "-m", "usdmorph", "batch", str(manifest), "--workers", "2"],
                            stderr=subprocess.PIPE, text=True)
    marker = str(tmp_path / "out")
    deadline = time.time() + 60
    while not row_processes(marker) and time.time() < deadline:
        time.sleep(0.1)
    assert row_processes(marker), "no row process started"
    time.sleep(0.5)
    proc.send_signal(getattr(signal, how))
    _out, err = proc.communicate(timeout=60)
    if how == "SIGTERM":
        assert proc.returncode == 143 and "the running ones were stopped" in err
    else:
        assert proc.returncode == -signal.SIGKILL
    deadline = time.time() + 30
    while row_processes(marker) and time.time() < deadline:
        time.sleep(0.2)
    assert row_processes(marker) == []
    left = [os.path.join(d, f) for d, ds, fs in os.walk(tmp_path / "out") for f in fs + ds]
    assert left == [], left  # no output, no staging folder, no lock


def test_a_rows_warnings_reach_the_summary(monkeypatch, tmp_path):
    from usdmorph.farm import rows as batch
    from usdmorph.farm.rows import Row

    monkeypatch.setattr(batch, "_run", lambda argv, env: (0, "usdmorph: UDIM tiles 1003 of <x> do not exist\n"))
    result = batch.run_row(Row(1, "a.usda", "b.usda", str(tmp_path / "o.usdc"), ()))
    assert result.status == "ok" and result.warnings == ["UDIM tiles 1003 of <x> do not exist"]
    monkeypatch.setattr(batch, "_run", lambda argv, env: (65, "usdmorph: a warning\nusdmorph: error: bad input: broken\n"))
    result = batch.run_row(Row(1, "a.usda", "b.usda", str(tmp_path / "o.usdc"), ()), retries=3)
    assert result.attempts == 1 and result.message == "bad input: broken" and result.warnings == ["a warning"]

def _nest(inner):
    return st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3)


_values = st.recursive(st.none() | st.booleans() | st.integers(-5, 5000) | st.floats(allow_nan=True) | st.text(max_size=12),
                       _nest, max_leaves=6)
_keys = st.sampled_from(["source", "target", "output", "frames", "texture_size", "tiled", "filter", "half", "padding",
                         "source_prim", "udim_out", "json", "nonsense", ""])


@settings(max_examples=150, deadline=None)
@given(rows=st.lists(st.dictionaries(_keys, _values, max_size=6), max_size=3) | _values)
def test_any_json_manifest_gives_rows_or_one_clear_error(tmp_path_factory, rows):
    """Whatever the JSON holds, reading it gives checked rows or a UsdMorphError, never another
    exception (the short version of a manifest fuzz campaign)."""
    from usdmorph.errors import UsdMorphError

    folder = tmp_path_factory.mktemp("m")
    path = folder / "m.json"
    path.write_text(json.dumps(rows))
    try:
        parsed = read_manifest(str(path))
    except UsdMorphError as exc:
        assert "\n" not in exc.message and str(path) in exc.message
        return
    assert parsed and all(r.output and r.source and r.target for r in parsed)


def test_a_row_may_give_landmarks_and_the_digest_hashes_their_content(tmp_path):
    import dataclasses

    from tests.helpers.pairs import pair_meshes
    from tests.unit.test_correspond import _mesh
    from usdmorph.model import TextureRef
    from usdmorph.options import MorphOptions
    from usdmorph.write.digest import files_read, job_digest

    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps([{"source": "a.usda", "target": "b.usda", "output": "o.usdc",
                                     "landmarks": "lm/pairs.json", "correspondence": "surface"}]))
    (row,) = read_manifest(str(manifest))
    assert row.args[row.args.index("--landmarks") + 1] == str(tmp_path / "lm" / "pairs.json")  # the manifest's folder
    assert row.args[row.args.index("--correspondence") + 1] == "surface"
    layer, texture = tmp_path / "a.usda", tmp_path / "a.png"
    layer.write_text("#usda 1.0\n")
    texture.write_bytes(b"png")
    source, _t, _truth = pair_meshes(rings=4, levels=1)
    mesh = dataclasses.replace(_mesh(source[1], source[2], source[3], layer=str(layer)),
                               texture=TextureRef(resolved=str(texture), authored="a.png", origin="test"))
    pairs = tmp_path / "pairs.json"
    digests = []
    for content in ('{"landmarks": [{"name": "a", "source": {"vertex": 1}, "target": {"vertex": 2}}]}',
                    '{"landmarks": [{"name": "a", "source": {"vertex": 1}, "target": {"vertex": 3}}]}'):
        pairs.write_text(content)
        read = files_read(mesh, mesh, str(tmp_path / "scratch"), str(pairs))
        assert read == [str(layer), str(texture), str(pairs)]
        digests.append(job_digest(read, MorphOptions.from_flat(landmarks=str(pairs))))
    assert digests[0] != digests[1]
