"""Only usd_*.py and schema.py import pxr; only image_io.py imports OpenImageIO / OpenEXR."""

import ast
import os

PKG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "usdmorph")


def _imports(path):
    tree = ast.parse(open(path, encoding="utf-8").read())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split(".")[0]


def test_heavy_imports_stay_at_their_boundaries():
    offenders = []
    for name in sorted(os.listdir(PKG)):
        if not name.endswith(".py"):
            continue
        mods = set(_imports(os.path.join(PKG, name)))
        if "pxr" in mods and not (name.startswith("usd_") or name == "schema.py"):
            offenders.append(f"{name} imports pxr")
        if mods & {"OpenImageIO", "OpenEXR"} and name != "image_io.py":
            offenders.append(f"{name} imports OpenImageIO/OpenEXR")
    assert not offenders, offenders


def test_library_code_never_prints_or_exits():
    for name in sorted(os.listdir(PKG)):
        if not name.endswith(".py") or name in ("cli.py", "__main__.py"):
            continue
        tree = ast.parse(open(os.path.join(PKG, name), encoding="utf-8").read())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
                raise AssertionError(f"{name}:{node.lineno} prints")
            if isinstance(node, ast.Attribute) and node.attr == "exit" and getattr(node.value, "id", "") == "sys":
                raise AssertionError(f"{name}:{node.lineno} calls sys.exit")
