"""Where usdmorph's schema files are, and telling USD about them before USD is loaded (no
``pxr`` import here: ``import usdmorph`` stays light, and the command's reader child starts
before USD loads in the parent)."""

from __future__ import annotations

import os
import sys

#: USD's list of extra plugin folders, read once when its plugin registry starts
PLUGIN_PATH_VAR = "PXR_PLUGINPATH_NAME"


def schema_dir() -> str:
    """The folder holding plugInfo.json: the installed ``usdmorph.schemas`` package (see
    pyproject.toml), or the repository's top-level ``schemas/`` when the package is imported
    from a source checkout."""
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # usdmorph/
    for folder in (os.path.join(package, "schemas"), os.path.join(os.path.dirname(package), "schemas")):
        if os.path.isfile(os.path.join(folder, "plugInfo.json")):
            return folder
    import importlib.util

    spec = importlib.util.find_spec("usdmorph.schemas")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("usdmorph's schema files are missing; reinstall usdmorph")
    return list(spec.submodule_search_locations)[0]


def announce() -> bool:
    """Before USD is loaded: add the schema folder to PXR_PLUGINPATH_NAME (after any folders
    already named there), so USD registers the plugin when it starts, in this process and in
    the children it starts. Returns False when USD is already loaded (register it then with
    ``schema.register``)."""
    if any(name.startswith("pxr.") for name in sys.modules):  # a USD library is loaded: too late
        return False
    folder = schema_dir()
    named = [p for p in os.environ.get(PLUGIN_PATH_VAR, "").split(os.pathsep) if p]
    if folder not in named:
        os.environ[PLUGIN_PATH_VAR] = os.pathsep.join([*named, folder])
    return True
