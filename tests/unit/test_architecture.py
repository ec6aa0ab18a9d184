"""The house keeps its shape: layers, no cycles, heavy libraries in their rooms, library code
that never prints or exits, and one set of option names (stdlib ``ast`` only: nothing here
imports usdmorph's modules to learn about them).

Layers, from the bottom: the base modules (conventions, data, helpers), then ``runtime`` and
``options``, then the rooms of the flow (read -> correspond -> uv -> warp -> material -> shape ->
write) and the pictures, then ``pipeline`` and ``farm``, then ``cli``. A module may import from
its own layer or below, never above; within the rooms, only down the flow. ``planted`` shows
that each check fails on the fault it is for.
"""

from __future__ import annotations

import ast
import os

import pytest

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "usdmorph")

#: layer of each top-level module or package (a higher number may import a lower one)
LAYERS = {
    "_version": 0, "errors": 0, "tolerances": 0, "files": 0, "_kernels": 0,
    "model": 1, "triangles": 1, "udim": 1, "channels": 1, "texcoord": 1, "mesh": 2, "raster": 2, "report": 2,
    "runtime": 3, "options": 4,
    "read": 5, "correspond": 6, "uv": 7, "warp": 8, "material": 9, "shape": 10, "write": 11, "preview": 12,
    "pipeline": 13, "farm": 13, "__init__": 14, "cli": 15, "__main__": 16,
}
#: third-party libraries and the only places that may import them
ROOMS = {
    "pxr": ("read/usd_", "write/usd_", "write/schema.py", "preview/usd_scene.py"),
    "OpenImageIO": ("read/image_", "write/image_"),
    "OpenEXR": ("read/image_", "write/image_"),
    # nothing compiles at run time (issue 24): no JIT anywhere
    "numba": (), "llvmlite": (), "pyximport": (),
    "xatlas": ("uv/packing.py",),
    "igl": ("uv/untangle.py",),  # SLIM; closest points are the kernel room's since 0.8
    "MaterialX": ("read/mtlx_document.py",),
    "mitsuba": ("preview/render.py",),
    "drjit": ("preview/render.py",),
    "distributed": ("farm/batch.py",),
    "tqdm": ("runtime/progress.py",),
}
#: modules that may print or exit: the command line only
SPEAKERS = ("cli/", "__main__.py")


def modules(root: str = ROOT) -> dict[str, str]:
    """Relative path ('uv/arap.py') -> source, for every module of the package."""
    out = {}
    for folder, _dirs, files in os.walk(root):
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                with open(path, encoding="utf-8") as f:
                    out[os.path.relpath(path, root).replace(os.sep, "/")] = f.read()
    return out


def dotted(rel: str) -> str:
    parts = rel[:-3].split("/")
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(rel: str, source: str) -> list[tuple[str, int]]:
    """(absolute dotted name under usdmorph, or a third-party top-level name, line) for every
    import of the module, at any depth (a function's lazy import counts too)."""
    package = dotted(rel).split(".") if rel.endswith("__init__.py") else dotted(rel).split(".")[:-1]
    package = [p for p in package if p]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(a.name.split(".")[0] if not a.name.startswith("usdmorph") else a.name[len("usdmorph."):], node.lineno)
                    for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                mod = node.module or ""
                if mod.startswith("usdmorph"):
                    base = mod[len("usdmorph."):] if mod != "usdmorph" else ""
                    out += [((base + "." if base else "") + a.name, node.lineno) for a in node.names]
                else:
                    out.append((mod.split(".")[0], node.lineno))
                continue
            up = package[: len(package) - (node.level - 1)] if node.level > 1 else package
            base = ".".join([*up, *(node.module.split(".") if node.module else [])])
            out += [((base + "." if base else "") + a.name, node.lineno) for a in node.names]
    return out


def internal(name: str, known: set[str]) -> str | None:
    """The usdmorph module an imported name lives in ('uv.arap' for 'uv.arap.build'), or None."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in known:
            return ".".join(parts[:k])
    return None


def layer(mod: str) -> int:
    return LAYERS[mod.split(".")[0] or "__init__"]


def graph(mods: dict[str, str]) -> dict[str, set[str]]:
    known = {dotted(r) for r in mods} | {""}
    edges: dict[str, set[str]] = {}
    for rel, src in mods.items():
        me = dotted(rel)
        for name, _line in imports(rel, src):
            other = internal(name, known)
            if other is not None and other != me and other != "":
                edges.setdefault(me, set()).add(other)
    return edges


def upward_imports(mods: dict[str, str]) -> list[str]:
    out = []
    for me, others in graph(mods).items():
        for other in others:
            top_me, top_other = (me.split(".")[0] or "__init__"), other.split(".")[0]
            if top_me == top_other:
                continue  # inside one room: the cycle check keeps it honest
            if top_me == "__init__" and top_other in ("write", "pipeline", "options"):
                continue  # the public face: registers the schema, re-exports morph()
            if layer(other) > layer(me):
                out.append(f"{me} imports {other} (layer {layer(other)} above {layer(me)})")
    return sorted(out)


def cycles(mods: dict[str, str], by_room: bool = False) -> list[list[str]]:
    """Import cycles between modules (or, ``by_room``, between top-level rooms)."""
    edges = graph(mods)
    if by_room:
        rooms: dict[str, set[str]] = {}
        for a, bs in edges.items():
            for b in bs:
                ra, rb = a.split(".")[0], b.split(".")[0]
                if ra != rb and ra not in ("", "__init__"):
                    rooms.setdefault(ra, set()).add(rb)
        edges = rooms
    found, state = [], {}

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                found.append(path[path.index(nxt):] + [nxt] if nxt in path else [node, nxt])
            elif not state.get(nxt):
                visit(nxt, path + [nxt])
        state[node] = 2

    for start in sorted(edges):
        if not state.get(start):
            visit(start, [start])
    return found


def misplaced_libraries(mods: dict[str, str]) -> list[str]:
    out = []
    for rel, src in mods.items():
        for name, line in imports(rel, src):
            top = name.split(".")[0]
            if top in ROOMS and not rel.startswith(ROOMS[top]):
                out.append(f"{rel}:{line} imports {top}, which lives in {', '.join(ROOMS[top])}")
    return sorted(out)


def speakers(mods: dict[str, str]) -> list[str]:
    """Library code that prints or exits."""
    out = []
    for rel, src in mods.items():
        if rel.startswith(SPEAKERS):
            continue
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f"{getattr(f.value, 'id', '')}.{f.attr}" if isinstance(f, ast.Attribute) else ""
                if name in ("print", "exit", "quit", "sys.exit", "os._exit"):
                    out.append(f"{rel}:{node.lineno} calls {name}()")
            if isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(exc, ast.Name) and exc.id == "SystemExit":
                    out.append(f"{rel}:{node.lineno} raises SystemExit")
    return sorted(out)


def test_imports_go_down_or_sideways():
    assert upward_imports(modules()) == []


def test_no_import_cycles_between_modules_or_rooms():
    mods = modules()
    assert cycles(mods) == []
    assert cycles(mods, by_room=True) == []


def test_heavy_libraries_stay_in_their_rooms():
    assert misplaced_libraries(modules()) == []


def test_library_code_never_prints_or_exits():
    assert speakers(modules()) == []


def test_every_module_has_a_layer():
    tops = {r.split("/")[0].removesuffix(".py") for r in modules()}
    assert tops <= set(LAYERS), tops - set(LAYERS)


@pytest.mark.parametrize("fault", ["upward", "cycle", "library", "print"])
def test_each_check_fails_on_a_planted_fault(fault):
    """A planted upward import, cycle, ``import OpenImageIO`` in the shared-UV code and print
    are each found (the checks are not vacuous)."""
    mods = modules()
    if fault == "upward":
        mods["uv/charts.py"] += "\nfrom ..pipeline import morph\n"
        assert any(p.startswith("uv.charts imports pipeline") for p in upward_imports(mods))
    elif fault == "cycle":
        mods["model.py"] += "\nfrom .mesh import triangulate\n"  # mesh imports model
        assert ["mesh", "model", "mesh"] in cycles(mods) or ["model", "mesh", "model"] in cycles(mods)
    elif fault == "library":
        mods["uv/shared_map.py"] += "\nimport OpenImageIO as oiio\n"
        assert misplaced_libraries(mods) == ["uv/shared_map.py:%d imports OpenImageIO, which lives in read/image_, "
                                             "write/image_" % (mods["uv/shared_map.py"].count("\n"))]
    else:
        mods["warp/blend.py"] += "\nprint('hello')\n"
        assert speakers(mods)


def test_one_set_of_option_names():
    """The morph command's long flags, morph()'s keywords and a manifest row's keys are one
    set: the option table's names (``--half`` / ``--float`` are the two spellings of ``half``;
    ``isolate`` is for scripts and tests only)."""
    from usdmorph import options

    parser = options.morph_parser()
    flags = {s[2:].replace("-", "_") for a in parser._actions for s in a.option_strings if s.startswith("--")}
    common = {o.name for o in options.COMMON_OPTIONS} | {"help", "version", "output"}
    morph_flags = flags - common
    keywords = set(options.MorphOptions().flat())
    manifest = set(options.manifest_keys())
    assert morph_flags == (keywords - {"isolate", "half"}) | {"half", "float"}
    assert manifest == morph_flags - {o.name for o in options.MORPH_OPTIONS if not o.spec.per_row}
    for o in options.MORPH_OPTIONS:  # every flag renders the table's own name
        if o.spec.cli in ("value", "flag"):
            assert o.name in morph_flags


def test_the_table_matches_what_the_library_implements():
    """Choice lists are declared in the table; the rooms that implement them agree."""
    from usdmorph import channels, options
    from usdmorph.uv import shared_map
    from usdmorph.warp import resample
    from usdmorph.write import image_write

    assert set(options.FILTERS) == set(resample._KERNEL)
    assert set(options.UV_METHODS) == set(shared_map.METHODS)
    assert set(options.EXR_COMPRESSIONS) == set(image_write._EXR_CODES)
    assert tuple(channels.WORKING_SPACES) == options.WORKING_SPACES


def test_the_pipeline_is_short_named_steps():
    """No function of the flow over about 60 lines or 8 parameters."""
    long = []
    for rel in ("pipeline.py", "read/inputs.py", "material/keys.py", "write/plan.py", "write/textures.py", "report.py"):
        for node in ast.walk(ast.parse(modules()[rel])):
            if isinstance(node, ast.FunctionDef):
                lines = node.end_lineno - node.lineno + 1
                params = len(node.args.args) + len(node.args.kwonlyargs)
                if lines > 60 or params > 8:
                    long.append(f"{rel} {node.name}: {lines} lines, {params} parameters")
    assert long == []


def kernel_room_faults(mods: dict[str, str]) -> list[str]:
    """The compiled extension called from outside ``_kernels/``, a face of the room without a
    docstring, and imports of the room from anything but itself and ``tolerances`` (it swaps
    whole: issue 24)."""
    out = []
    for rel, src in mods.items():
        inside = rel.startswith("_kernels/")
        tree = ast.parse(src)
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "_native" and not inside:
                out.append(f"{rel}:{node.lineno} calls _native.{node.attr} outside _kernels/")
        if inside:
            for node in tree.body:
                if isinstance(node, ast.FunctionDef) and not node.name.startswith("_") and not ast.get_docstring(node):
                    out.append(f"{rel}: kernel {node.name} has no docstring")
            for name, line in imports(rel, src):
                top = name.split(".")[0]
                if top in mods_tops(mods) and top not in ("_kernels", "tolerances"):
                    out.append(f"{rel}:{line} imports {name}")
    return out


def mods_tops(mods: dict[str, str]) -> set[str]:
    return {r.split("/")[0].removesuffix(".py") for r in mods}


def test_every_compiled_loop_lives_in_the_kernel_room():
    assert kernel_room_faults(modules()) == []
    src = os.path.join(ROOT, "_kernels", "src")
    assert sorted(f for f in os.listdir(src) if f.endswith(".cpp")), "the room's C++ sources"
    planted = dict(modules())
    planted["warp/blend.py"] += "\n\nfrom .._kernels import _native\n_native.cross_fade(1, None, None, 0.5, None)\n"
    planted["_kernels/pixels.py"] += "\n\ndef silent(a):\n    pass\n\nfrom ..mesh import triangulate\n"
    faults = kernel_room_faults(planted)
    assert any("_native.cross_fade outside" in f for f in faults) and any("silent has no docstring" in f for f in faults)
    assert any("imports mesh" in f for f in faults)


#: what may start a thread or a child process: the run's one schedule, the child processes'
#: own module, the reader (its child is handed to the run), the batch's pool of rows
STARTERS = {"threading.Thread": ("runtime/schedule.py",), "Thread": ("runtime/schedule.py",),
            "Child": ("runtime/isolate.py", "read/inputs.py", "pipeline.py"),
            "Popen": ("runtime/isolate.py", "farm/rows.py")}


def unscheduled_starts(mods: dict[str, str]) -> list[str]:
    """Threads and children started outside the one scheduler (``runtime/schedule.py``); a
    ``ThreadPoolExecutor`` is allowed only as a ``with`` block (joined where it is made) or in
    the batch (its rows)."""
    out = []
    for rel, src in mods.items():
        tree = ast.parse(src)
        scoped = {id(item.context_expr) for node in ast.walk(tree) if isinstance(node, ast.With) for item in node.items}
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            name = f.id if isinstance(f, ast.Name) else (f"{f.value.id}.{f.attr}" if isinstance(f, ast.Attribute)
                                                          and isinstance(f.value, ast.Name) else getattr(f, "attr", ""))
            short = name.split(".")[-1]
            if short == "ThreadPoolExecutor" and id(node) not in scoped and not rel.startswith("farm/"):
                out.append(f"{rel}:{node.lineno} a ThreadPoolExecutor outside a with block")
            for starter, allowed in STARTERS.items():
                if name == starter and not rel.startswith(allowed):
                    out.append(f"{rel}:{node.lineno} starts {starter}")
    return out


def test_one_scheduler_starts_the_runs_threads_and_children():
    assert unscheduled_starts(modules()) == []
    planted = dict(modules())
    planted["uv/shared_map.py"] += "\nimport threading\nthreading.Thread(target=print).start()\n"
    planted["warp/resample.py"] += "\nfrom concurrent.futures import ThreadPoolExecutor\npool = ThreadPoolExecutor(2)\n"
    faults = unscheduled_starts(planted)
    assert any(f.startswith("uv/shared_map.py") and "threading.Thread" in f for f in faults)
    assert any(f.startswith("warp/resample.py") and "outside a with" in f for f in faults)


def test_every_package_is_installed():
    """``pip install .`` installs the packages pyproject.toml lists by name: a new room left out
    of the list works in a checkout and is missing from the wheel."""
    import tomllib

    with open(os.path.join(os.path.dirname(ROOT), "pyproject.toml"), "rb") as f:
        listed = set(tomllib.load(f)["tool"]["setuptools"]["packages"])
    found = {"usdmorph" + ("." + os.path.relpath(folder, ROOT).replace(os.sep, ".") if folder != ROOT else "")
             for folder, _dirs, files in os.walk(ROOT) if "__init__.py" in files}
    assert found <= listed, found - listed
