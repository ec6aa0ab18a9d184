"""The command line: success, one-line errors with file, prim and fix, exit codes, nothing written."""

import json
import os
import shutil
import subprocess
import sys

import pytest
from builders import analytic_image, disc_mesh_pair, grid_mesh, write_mesh_layer, write_texture
from conftest import run

BOX = ("box_to_sphere/box.usda", "box_to_sphere/sphere.usda")


def _box(samples):
    return [os.path.join(samples, p) for p in BOX]


def _files(folder):
    return sorted(os.path.relpath(os.path.join(d, f), folder) for d, _s, fs in os.walk(folder) for f in fs)


def test_cli_morphs_and_reports(tmp_path, samples, capsys):
    out = tmp_path / "morph" / "box_to_sphere.usdc"
    report = tmp_path / "report.json"
    code, stdout, err = run([*_box(samples), "-o", out, "--report", report, "--frames", "1:24", "--debug-images", tmp_path / "pics"], capsys)
    assert code == 0, err
    assert out.is_file()
    sets = os.listdir(tmp_path / "morph" / "box_to_sphere_textures")
    assert len(sets) == 1 and (tmp_path / "morph" / "box_to_sphere_textures" / sets[0] / "source_warped.exr").is_file()
    assert sorted(os.listdir(tmp_path / "morph")) == ["box_to_sphere.usdc", "box_to_sphere_textures"]  # no lock, no staging
    data = json.loads(report.read_text())
    assert data["shared_uv"]["rotation_degrees"] == pytest.approx(120.0, abs=1e-3)
    assert data["shared_uv"]["flipped_triangles"] == 0
    assert data["source"]["texture"]["size"] == [256, 256] and data["texture_size"] == [256, 256]
    assert set(data["timings_s"]) >= {"read_meshes", "read_textures", "shared_uv", "warp", "write"}
    assert {"uv_maps.png", "source_uv.png", "shared_uv_source.png", "source_warped.png", "target_warped.png"} <= set(
        os.listdir(tmp_path / "pics"))
    assert stdout == ""  # the report goes to stdout only with --json


def test_json_prints_the_report_on_stdout(tmp_path, samples, capsys):
    code, stdout, _err = run([*_box(samples), "-o", tmp_path / "m.usda", "--json", "-q"], capsys)
    assert code == 0 and json.loads(stdout)["triangles"] == 60


def test_python_m_usdmorph_runs(tmp_path, samples):
    out = tmp_path / "m.usdc"
    proc = subprocess.run([sys.executable, "-m", "usdmorph", *_box(samples), "-o", str(out), "-q"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert out.is_file()


def _assert_one_line_error(err, code, expected_code, *needles):
    lines = [line for line in err.splitlines() if line.startswith("usdmorph: error: ")]
    assert code == expected_code, err
    assert len(lines) == 1, err
    assert all(line.startswith("usdmorph: ") for line in err.splitlines() if line.strip()), err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


def test_existing_output_needs_force(tmp_path, samples, capsys):
    out = tmp_path / "m.usdc"
    assert run([*_box(samples), "-o", out, "-q"], capsys)[0] == 0
    before = out.read_bytes()
    code, _o, err = run([*_box(samples), "-o", out], capsys)
    _assert_one_line_error(err, code, 73, "exists", "--force")
    assert out.read_bytes() == before
    code, _o, err = run([*_box(samples), "-o", out, "--force", "--frames", "1:10", "-q"], capsys)
    assert code == 0 and out.read_bytes() != before
    assert not [f for f in os.listdir(tmp_path) if "staging" in f or ".old-" in f]


def test_output_equal_to_an_input_is_refused(tmp_path, samples, capsys):
    shutil.copytree(os.path.join(samples, "box_to_sphere"), tmp_path / "in")
    src = tmp_path / "in" / "box.usda"
    before = src.read_bytes()
    code, _o, err = run([src, tmp_path / "in" / "sphere.usda", "-o", src, "--force"], capsys)
    _assert_one_line_error(err, code, 73, "is the input", "box.usda")
    assert src.read_bytes() == before


@pytest.mark.parametrize(
    "args,expected,needles",
    [
        (["--source-prim", "/World/Head"], 66, ["no prim at </World/Head>", "box.usda", "</Box/Mesh>", "--source-prim"]),
        (["--source-prim", "World/Head"], 64, ["not an absolute prim path"]),
        (["--source-prim", "/Box/Looks/Paint"], 65, ["</Box/Looks/Paint>", "no mesh below", "</Box/Mesh>"]),
        (["--uv-primvar", "uv"], 65, ["no primvars:uv", "box.usda", "<"]),
        (["--frames", "10:1"], 64, ["START < END"]),
        (["--frames", "ten"], 64, ["START:END"]),
        (["--uv-blend", "2"], 64, ["[0, 1]"]),
        (["--source-texture", "/nonexistent/tex.png"], 66, ["/nonexistent/tex.png", "does not exist"]),
        (["--fallback-keys", "1"], 64, ["at least 2"]),
        (["--texture-size", "0"], 64, ["--texture-size"]),
        (["--bogus"], 64, []),
        (["--path-tolerance", "0.5"], 64, ["--path-tolerance 0.5", "[0, 0.1]"]),
        (["--path-tolerance=-1e-3"], 64, ["--path-tolerance -0.001", "[0, 0.1]"]),
        (["--landmarks", "/nonexistent/pairs.json"], 66, ["/nonexistent/pairs.json", "does not exist"]),
    ],
)
def test_bad_options_and_inputs_give_one_line_errors_and_write_nothing(tmp_path, samples, capsys, args, expected, needles):
    out = tmp_path / "out" / "m.usdc"
    code, _o, err = run([*_box(samples), "-o", out, *args], capsys)
    if args == ["--bogus"]:
        assert code == 64
    else:
        _assert_one_line_error(err, code, expected, *needles)
    assert not (tmp_path / "out").exists() or _files(tmp_path / "out") == []


def test_missing_layer(tmp_path, samples, capsys):
    code, _o, err = run([tmp_path / "nope.usda", _box(samples)[1], "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 66, "nope.usda", "does not exist")


def test_not_a_usd_layer(tmp_path, samples, capsys):
    bad = tmp_path / "bad.usda"
    bad.write_text("this is not usd")
    code, _o, err = run([bad, _box(samples)[1], "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 65, "bad.usda", "cannot be opened")
    assert not (tmp_path / "m.usdc").exists()


def test_topology_mismatch(tmp_path, capsys):
    p, c, i, uv = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", tex)
    p2, c2, i2, uv2 = grid_mesh(3, 2)
    b = write_mesh_layer(str(tmp_path / "b.usda"), p2, c2, i2, uv2, None, "vertex", tex)
    code, _o, err = run([a, b, "-o", tmp_path / "m.usdc", "--correspondence", "index"], capsys)
    _assert_one_line_error(err, code, 65, "a.usda", "</World/Mesh>", "b.usda", "9 points", "12 points")
    assert not (tmp_path / "m.usdc").exists()
    code, _o, err = run([a, a, "-o", tmp_path / "m.usdc", "--correspondence", "index", "--landmarks",
                         tmp_path / "p.json"], capsys)
    _assert_one_line_error(err, code, 64, "--landmarks", "--correspondence surface")


def test_every_mesh_is_read_and_a_bad_one_is_named(tmp_path, capsys):
    """A layer's meshes are all read (a whole asset): a second mesh with no faces is refused by
    name; naming the good mesh with --source-prim morphs it alone."""
    p, c, i, uv = grid_mesh(2, 2)
    tex = write_texture(str(tmp_path / "t.exr"), analytic_image(16))
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", tex, extra_meshes=("Hat",))
    code, _o, err = run([a, a, "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 65, "</World/Hat>", "faceVertexCounts")
    code, _o, err = run([a, a, "-o", tmp_path / "m.usdc", "--source-prim", "/World/Mesh", "--target-prim", "/World/Mesh", "-q"], capsys)
    assert code == 0, err


def test_mesh_without_material_needs_a_texture(tmp_path, capsys):
    p, c, i, uv = grid_mesh(2, 2)
    a = write_mesh_layer(str(tmp_path / "a.usda"), p, c, i, uv, None, "vertex", None)
    code, _o, err = run([a, a, "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 65, "a.usda", "</World/Mesh>", "no bound material", "--source-texture")
    tex = write_texture(str(tmp_path / "t.png"), analytic_image(16))
    code, _o, err = run([a, a, "-o", tmp_path / "m.usdc", "--source-texture", tex, "--target-texture", tex, "-q"], capsys)
    assert code == 0, err


def test_missing_texture_names_the_shader_input(tmp_path, capsys):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 0, 90)
    os.remove(tmp_path / "pair" / "tgt.exr")
    code, _o, err = run([s, t, "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 66, "</Tgt/Looks/M/Tex.inputs:file>", "tgt.exr", "--target-texture")


def test_damaged_texture(tmp_path, capsys):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 0, 90)
    path = tmp_path / "pair" / "tgt.exr"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    code, _o, err = run([s, t, "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 65, "tgt.exr", "</Tgt/Looks/M/Tex.inputs:file>")
    assert not (tmp_path / "m.usdc").exists()
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".")]


def test_png_named_exr_is_refused(tmp_path, capsys):
    s, t, *_ = disc_mesh_pair(str(tmp_path / "pair"), 0, 90)
    write_texture(str(tmp_path / "pair" / "fake.png"), analytic_image(8))
    os.replace(tmp_path / "pair" / "fake.png", tmp_path / "pair" / "tgt.exr")
    code, _o, err = run([s, t, "-o", tmp_path / "m.usdc"], capsys)
    _assert_one_line_error(err, code, 65, "tgt.exr")


def readme_exit_codes(readme: str) -> dict[int, str]:
    """The README's exit-code table (the one headed ``| code | meaning |``): code -> meaning."""
    lines = readme.splitlines()
    start = next(i for i, line in enumerate(lines) if line.replace(" ", "") == "|code|meaning|")
    table = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        code, meaning = (cell.strip() for cell in line.strip().strip("|").split("|", 1))
        table[int(code)] = meaning
    return table


def test_exit_codes_are_documented_in_the_readme():
    readme = open(os.path.join(os.path.dirname(__file__), "..", "..", "README.md"), encoding="utf-8").read()
    from usdmorph.errors import ExitCode

    table = readme_exit_codes(readme)
    assert set(table) == {int(code) for code in ExitCode}  # every code, and no code the tool lacks
    assert all(table.values())
    # the table reader itself: a row removed is seen
    assert 75 not in readme_exit_codes(readme.replace("| 75 |", "not a row |"))


def test_the_cli_offers_exactly_what_the_library_does():
    from usdmorph import channels
    from usdmorph.options import morph_parser
    from usdmorph.uv.shared_map import METHODS
    from usdmorph.warp.resample import _KERNEL
    from usdmorph.write.image_write import _EXR_CODES

    actions = {a.dest: a for a in morph_parser()._actions}
    assert set(actions["filter"].choices) == set(_KERNEL)  # the kernels resample has
    assert set(actions["uv_method"].choices) == set(METHODS)
    assert set(actions["compression"].choices) == set(_EXR_CODES)
    assert set(actions["working_space"].choices) == set(channels.WORKING_SPACES)


def test_tiled_mipmapped_exrs_with_another_compression(tmp_path, samples, capsys):
    import OpenImageIO as oiio

    out = tmp_path / "m.usdc"
    report = tmp_path / "r.json"
    code, _o, err = run([*_box(samples), "-o", out, "--tiled", "--compression", "zstd", "--report", report], capsys)
    assert code == 0, err
    data = json.loads(report.read_text())
    assert data["exr"] == {"half": True, "compression": "zstd", "tiled_mipmapped": True, "color_space": "lin_rec709",
                           "channels": "RGB", "opacity_from_alpha": False}
    for path in data["textures"]:
        inp = oiio.ImageInput.open(path)
        spec = inp.spec()
        assert (spec.tile_width, spec.tile_height) == (64, 64) and spec.get_string_attribute("compression") == "zstd"
        levels = 0
        while inp.seek_subimage(0, levels):
            levels += 1
        inp.close()
        assert levels == 9  # 256 down to 1
        assert spec.get_string_attribute("software").startswith("usdmorph")


def test_sixteen_bit_inputs_keep_their_precision_in_float_exrs(tmp_path, capsys):
    """Half floats hold 11 bits: a 16-bit PNG input makes the EXRs 32-bit float unless
    --half is asked for; 8-bit inputs stay half."""
    import numpy as np
    import OpenImageIO as oiio

    points, counts, indices, base = grid_mesh(4, 4)
    folder = tmp_path / "in"
    folder.mkdir()
    ramp = (np.linspace(0, 65535, 64 * 64).reshape(64, 64, 1).repeat(3, axis=2)).astype(np.uint16)
    png16 = str(folder / "ramp16.png")
    out = oiio.ImageOutput.create(png16)
    out.open(png16, oiio.ImageSpec(64, 64, 3, "uint16"))
    out.write_image(ramp)
    out.close()
    tex8 = write_texture(str(folder / "t8.png"), analytic_image(64))
    s = write_mesh_layer(str(folder / "s.usda"), points, counts, indices, base, None, "vertex", png16, root="S")
    t = write_mesh_layer(str(folder / "t.usda"), points, counts, indices, base * 0.8 + 0.1, None, "vertex", tex8, root="T")
    for extra, fmt in (([], "float"), (["--half"], "half")):
        report = tmp_path / f"r{len(extra)}.json"
        code, _o, err = run([s, t, "-o", tmp_path / f"m{len(extra)}.usdc", "--report", report, *extra], capsys)
        assert code == 0, err
        data = json.loads(report.read_text())
        inp = oiio.ImageInput.open(data["textures"][0])
        assert str(inp.spec().format) == fmt and data["exr"]["half"] == (fmt == "half")
        inp.close()


def test_padding_sets_the_gap_between_charts(tmp_path, samples, capsys):
    report = tmp_path / "r.json"
    code, _o, err = run([*_box(samples), "-o", tmp_path / "m.usdc", "--padding", "24", "--report", report], capsys)
    assert code == 0, err
    assert json.loads(report.read_text())["shared_uv"]["quality"]["padding_texels"] >= 24
    code, _o, err = run([*_box(samples), "-o", tmp_path / "n.usdc", "--padding", "-3"], capsys)
    assert code != 0 and "--padding -3 must lie in [0, 1024]" in err and "Traceback" not in err
    assert not (tmp_path / "n.usdc").exists()


def test_udim_out_writes_tiles_from_the_command_line(tmp_path, samples, capsys):
    report = tmp_path / "r.json"
    code, _o, err = run([*_box(samples), "-o", tmp_path / "m.usdc", "--udim-out", "--udim-tiles", "2",
                         "--texture-size", "64", "--report", report], capsys)
    assert code == 0, err
    rep = json.loads(report.read_text())
    assert rep["udim_tiles"] and set(rep["udim_tiles"]) <= {1001, 1002}
    assert all(".10" in os.path.basename(f) for f in rep["textures"])
    code, _o, err = run([*_box(samples), "-o", tmp_path / "n.usdc", "--udim-tiles", "2"], capsys)
    assert code == 64 and "--udim-tiles needs --udim-out" in err and "Traceback" not in err


def test_log_level_and_log_file(tmp_path, samples, capsys):
    log_file = tmp_path / "run.log"
    code, _o, err = run([*_box(samples), "-o", tmp_path / "m.usdc", "--texture-size", "64", "--log-level", "warning",
                         "--log-file", log_file], capsys)
    assert code == 0, err
    assert "building the shared UV map" not in err and "wrote" not in err  # info is below warning
    text = log_file.read_text()
    assert " INFO building the shared UV map" in text and " INFO wrote " in text
    code, _o, err = run([*_box(samples), "-o", tmp_path / "n.usdc", "--log-file", tmp_path / "no" / "such.log"], capsys)
    assert code == 64 and "--log-file" in err


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path, samples, capsys):
    code, _o, err = run([*_box(samples), "-o", tmp_path / "m.usdc", "--texture-size", "64"], capsys)
    assert code == 0 and "\r" not in err and "\x1b[" not in err
    assert all(line.startswith("usdmorph: ") for line in err.splitlines())


def test_the_morph_verb_is_the_bare_form(tmp_path, samples, capsys):
    code, _o, err = run(["morph", *_box(samples), "-o", tmp_path / "m.usdc", "--texture-size", "64", "--report",
                         tmp_path / "a.json"], capsys)
    assert code == 0, err
    code, _o, err = run([*_box(samples), "-o", tmp_path / "n.usdc", "--texture-size", "64", "--report",
                         tmp_path / "b.json"], capsys)
    assert code == 0, err
    a, b = (json.loads((tmp_path / f).read_text())["job_digest"] for f in ("a.json", "b.json"))
    assert a == b
    code, out, _e = run(["--help"], capsys)
    assert code == 0 and "usdmorph batch MANIFEST" in out and "usdmorph preview" in out


def test_identical_inputs_and_options_give_identical_files(tmp_path, samples, capsys):
    """A retried farm task writes the same bytes: every file of two runs (all cores, one
    thread; tiled MIP-mapped EXRs) is identical."""
    for folder, threads in (("a", "0"), ("b", "1")):
        code, _o, err = run([*_box(samples), "-o", tmp_path / folder / "m.usdc", "--texture-size", "128", "--tiled",
                             "--threads", threads], capsys)
        assert code == 0, err
    files = _files(tmp_path / "a")
    assert files == _files(tmp_path / "b") and len(files) == 6
    for name in files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_skip_unchanged(tmp_path, samples, capsys):
    args = [*_box(samples), "-o", tmp_path / "m.usdc", "--texture-size", "64", "--skip-unchanged"]
    code, _o, err = run(args, capsys)
    assert code == 0 and "wrote" in err
    code, _o, err = run(args, capsys)
    assert code == 0 and "up to date" in err
    code, _o, err = run([*args, "--frames", "1:24"], capsys)  # other options: made again, no --force needed
    assert code == 0 and "made from other inputs or options" in err and "wrote" in err
    (tmp_path / "x.usdc").write_bytes(b"not ours")
    code, _o, err = run([*_box(samples), "-o", tmp_path / "x.usdc", "--skip-unchanged"], capsys)
    assert code == 73 and "--force" in err  # not made by usdmorph: never replaced unasked


def test_the_extension_modules_load_before_sigterm_becomes_an_exception(tmp_path):
    """A SIGTERM raised as an exception inside an extension module's initialisation became a
    SystemError that the USD library's import code swallowed, and the run went on deaf to it
    (2 of 30 runs signalled 0.15-0.7 s after their start; 0 of 70 since). The pipeline, and
    with it USD's, OpenImageIO's and OpenEXR's modules, is imported before the handler is set."""
    probe = (
        "import signal, sys\n"
        "real = signal.signal\n"
        "def spy(sig, handler):\n"
        "    if sig == signal.SIGTERM and callable(handler):\n"
        "        print('pipeline imported:', 'usdmorph.pipeline' in sys.modules, 'UsdGeom:', 'pxr.UsdGeom' in sys.modules)\n"
        "    return real(sig, handler)\n"
        "signal.signal = spy\n"
        "from usdmorph.cli import main\n"
        f"sys.exit(main(['{tmp_path}/a.usda', '{tmp_path}/b.usda', '-o', '{tmp_path}/m.usdc']))\n")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert proc.returncode == 66, proc.stderr  # the inputs do not exist: refused, after the handler
    assert "pipeline imported: True UsdGeom: True" in proc.stdout


def test_a_terminated_wrapped_by_a_library_still_reads_as_terminated():
    from usdmorph.cli import _terminated_inside
    from usdmorph.runtime.lifecycle import Terminated

    try:
        try:
            raise Terminated()
        except Terminated as inner:
            raise SystemError("initialization of _usdGeom raised unreported exception") from inner
    except SystemError as exc:
        assert _terminated_inside(exc)
    assert not _terminated_inside(ValueError("a bug"))


def test_a_refused_run_leaves_no_reader_child_waiting(tmp_path, samples):
    """cli's morph.early starts the reader's child before the imports; a run refused before
    reading (here: the output exists, no --force) ends it instead of leaving it idle in the
    calling process."""
    from usdmorph.cli import main
    from usdmorph.read import inputs

    out = tmp_path / "m.usdc"
    out.write_text("#usda 1.0\n")
    started = []
    real = inputs.Child

    class Spy(real):
        def __init__(self, module):
            super().__init__(module)
            started.append(self)

    inputs.Child = Spy
    try:
        code = main([*_box(samples), "-o", str(out), "-q"])
    finally:
        inputs.Child = real
    assert code == 73
    assert len(started) == 1 and not inputs._ahead
    assert started[0].proc.poll() is not None  # ended, not waiting for a job
