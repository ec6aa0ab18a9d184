"""pxr boundary in: open a layer safely, find the mesh to morph, refuse composition errors
that touch it, and read back what a usdmorph output records of its job.

Every pxr warning or invalid object becomes a ``UsdMorphError`` here; nothing past the
``read/`` room sees a pxr type.
"""

from __future__ import annotations

import os

from pxr import Sdf, Tf, Usd, UsdGeom, UsdUtils

from ..errors import (
    InputError,
    InputNotFoundError,
    UsageError,
    exception_text,
    library_text,
    quote_path,
    safe_text,
)
from .magic import mismatch

USD_EXTENSIONS = (".usda", ".usdc", ".usd", ".usdz")


def start_usd() -> None:
    """Build USD's plugin and schema registries now (which starts its worker threads), as
    ``import usdmorph`` used to: a reader child calls it before capping its address space."""
    Usd.SchemaRegistry()


def open_stage(path: str, role: str, notes: list[str] | None = None, variants: tuple = ()) -> Usd.Stage:
    """Open ``path`` read-only with every layer detached from its file (faults.md R2), with
    the variant ``variants`` ((set, name), ...) selected (``select_variants``).

    USD's warnings while opening are collected into ``notes`` instead of printed (R8)."""
    if not os.path.exists(path):
        raise InputNotFoundError(f"{role} layer {quote_path(path)} does not exist; check the path or the mount.")
    if not os.path.isfile(path):
        raise InputNotFoundError(f"{role} layer {quote_path(path)} is not a file; pass a .usda, .usdc, .usd or .usdz layer.")
    if not os.access(path, os.R_OK):
        raise InputNotFoundError(f"{role} layer {quote_path(path)} cannot be read (permission denied); fix its permissions.")
    if os.path.splitext(path)[1].lower() not in USD_EXTENSIONS:
        raise InputError(f"{role} layer {quote_path(path)} is not a USD layer; pass a .usda, .usdc, .usd or .usdz file.")
    if os.path.getsize(path) == 0:
        raise InputError(f"{role} layer {quote_path(path)} is empty (0 bytes); the copy is incomplete or the export failed.")
    Sdf.Layer.SetDetachedLayerRules(Sdf.Layer.DetachedLayerRules().IncludeAll())
    delegate = UsdUtils.CoalescingDiagnosticDelegate()
    try:
        stage = Usd.Stage.Open(os.path.abspath(path), Usd.Stage.LoadAll)
    except Tf.ErrorException as exc:
        text = exception_text(exc)
        hint = " The file looks truncated (an incomplete copy?)." if "truncated" in text else ""
        raise InputError(f"{role} layer {quote_path(path)} cannot be opened{_sniff(path)}: {text}.{hint} Re-export it.") from None
    finally:
        for d in delegate.TakeUncoalescedDiagnostics():
            try:
                text = library_text(d.commentary)
            except Exception:  # noqa: BLE001 - faults.md D3: the text itself may not decode
                text = "(a warning whose text does not decode)"
            if notes is not None:
                notes.append(f"{role} layer {safe_text(path)}: {text}")
    if stage is None:
        raise InputError(f"{role} layer {quote_path(path)} cannot be opened; re-export it.")
    if variants:
        select_variants(stage, path, role, variants)
    return stage


def _variant_sets(stage: Usd.Stage) -> list[tuple[Usd.Prim, str]]:
    """(prim, set name) for every variant set on the default prim, then below it (in
    traversal order), else on every prim of the stage when it has no default prim."""
    root = stage.GetDefaultPrim()
    prims = Usd.PrimRange(root) if root else stage.Traverse()
    return [(p, name) for p in prims for name in p.GetVariantSets().GetNames()]


def select_variants(stage: Usd.Stage, path: str, role: str, variants: tuple) -> None:
    """Select each (set, name) of ``variants`` in the stage's session layer, in order (a set
    that a selection brings in can be selected after it): on the first prim that has the set,
    looking on the default prim, then below it. An unknown set or name is a ``UsageError``
    naming what the layer offers."""
    flag = f"--{role}-variant or --variant"
    for set_name, choice in variants:
        sets = _variant_sets(stage)
        found = next((p for p, name in sets if name == set_name), None)
        if found is None:
            offered = "; ".join(f"<{p.GetPath()}> {n} ({', '.join(p.GetVariantSets().GetVariantSet(n).GetVariantNames())})"
                                for p, n in sets)
            raise UsageError(f"{flag} {set_name}={choice}: {role} layer {quote_path(path)} has no variant set "
                             f"{set_name!r} on its default prim or below it; "
                             + (f"its variant sets: {offered}." if offered else "it has no variant sets."))
        vset = found.GetVariantSets().GetVariantSet(set_name)
        names = list(vset.GetVariantNames())
        if choice not in names:
            raise UsageError(f"{flag} {set_name}={choice}: variant set {set_name!r} on <{found.GetPath()}> in "
                             f"{quote_path(path)} has no variant {choice!r}; its variants: {', '.join(names)}.")
        with Usd.EditContext(stage, stage.GetSessionLayer()):
            vset.SetVariantSelection(choice)


def variant_selections(prim: Usd.Prim) -> tuple[tuple[str, str], ...]:
    """The variant selections in force on ``prim`` and its ancestors, outermost first:
    ((set, name), ...), what the mesh was read under."""
    out = []
    chain = []
    p = prim
    while p and not p.IsPseudoRoot():
        chain.append(p)
        p = p.GetParent()
    for p in reversed(chain):
        vsets = p.GetVariantSets()
        for name in vsets.GetNames():
            selection = vsets.GetVariantSet(name).GetVariantSelection()
            if selection:
                out.append((name, selection))
    return tuple(out)


def _sniff(path: str) -> str:
    """' (its bytes are a PNG image)' when the content does not match the extension."""
    ext = os.path.splitext(path)[1].lower()
    expected = {".usdc": "usdc", ".usda": "usda", ".usdz": "usdz"}.get(ext)
    return mismatch(path, expected, " (its bytes are not USD)" if expected else "")


def check_composition(stage: Usd.Stage, path: str, prim: Usd.Prim) -> None:
    """Refuse composition errors (missing references, sublayers, cycles ...) that can change
    ``prim``: errors at the prim, its ancestors (the pseudo-root for sublayers) or below it."""
    target = prim.GetPath()
    for error in stage.GetCompositionErrors():
        try:
            site = error.rootSite.path
        except Exception:  # noqa: BLE001
            site = Sdf.Path.absoluteRootPath
        if target.HasPrefix(site) or site.HasPrefix(target):
            raise InputError(
                f"composition error in {quote_path(path)} affecting <{target}>: {library_text(error)}; "
                "fix or remove that reference, payload or sublayer."
            )


def _meshes(stage: Usd.Stage, root: Usd.Prim | None = None) -> list[Usd.Prim]:
    prims = Usd.PrimRange(root, Usd.TraverseInstanceProxies()) if root else stage.Traverse(Usd.TraverseInstanceProxies())
    return [p for p in prims if p.IsA(UsdGeom.Mesh)]


def _list(prims: list[Usd.Prim], limit: int = 8) -> str:
    names = [f"<{p.GetPath()}>" for p in prims[:limit]]
    more = f" and {len(prims) - limit} more" if len(prims) > limit else ""
    return ", ".join(names) + more


def find_mesh(stage: Usd.Stage, path: str, prim_path: str | None, role: str) -> Usd.Prim:
    """The one mesh ``find_meshes`` finds; a side of several meshes is an ``InputError``
    naming them (for callers that morph one mesh)."""
    prims = find_meshes(stage, path, prim_path, role)
    if len(prims) != 1:
        raise InputError(f"{role} layer {quote_path(path)} holds {len(prims)} meshes: {_list(prims)}; "
                         f"choose one with --{role}-prim.")
    return prims[0]


def _renderable(stage: Usd.Stage, root: Usd.Prim | None, notes: list[str] | None, where: str) -> list[Usd.Prim]:
    """The meshes under ``root`` (the whole stage when None) that a render shows: purpose
    default or render, not invisible; a PointInstancer's prototypes are left out (they are
    drawn only through it, at its instances). What is left out is said in ``notes``."""
    prims = Usd.PrimRange(root, Usd.TraverseInstanceProxies()) if root else Usd.PrimRange.Stage(
        stage, Usd.TraverseInstanceProxies())
    out, skipped, instancers = [], [], []
    it = iter(prims)
    for p in it:
        if p.IsA(UsdGeom.PointInstancer):
            instancers.append(p)
            it.PruneChildren()
            continue
        if not p.IsA(UsdGeom.Mesh):
            continue
        image = UsdGeom.Imageable(p)
        purpose = image.ComputePurpose()
        if purpose not in (UsdGeom.Tokens.default_, UsdGeom.Tokens.render):
            skipped.append(f"<{p.GetPath()}> (purpose {purpose})")
        elif image.ComputeVisibility() == UsdGeom.Tokens.invisible:
            skipped.append(f"<{p.GetPath()}> (invisible)")
        else:
            out.append(p)
    if notes is not None and out:
        if skipped:
            notes.append(f"{where}: {len(skipped)} mesh{'es' if len(skipped) > 1 else ''} a render does not show "
                         f"{'are' if len(skipped) > 1 else 'is'} left out: "
                         + ", ".join(skipped[:8]) + (" ..." if len(skipped) > 8 else ""))
        if instancers:
            notes.append(f"{where}: point instancers are not morphed (their prototypes are drawn only at their "
                         f"instances): {_list(instancers)} left out")
    return out


def find_meshes(stage: Usd.Stage, path: str, prim_path: str | None, role: str,
                notes: list[str] | None = None) -> list[Usd.Prim]:
    """The meshes to morph, as one surface: ``prim_path``'s when given (the mesh it names, or every
    mesh below it that a render shows), else every such mesh below the default prim, else in the
    whole stage (``_renderable``)."""
    flag = f"--{role}-prim"
    where = f"{role} layer {quote_path(path)}"
    if prim_path:
        if not Sdf.Path.IsValidPathString(prim_path) or not Sdf.Path(prim_path).IsAbsolutePath() or not Sdf.Path(prim_path).IsPrimPath():
            raise UsageError(f"{flag} {prim_path!r} is not an absolute prim path; write it like /World/Cat.")
        prim = stage.GetPrimAtPath(prim_path)
        if not prim or not prim.IsValid():
            meshes = _meshes(stage)
            hint = f"meshes there: {_list(meshes)}" if meshes else "it has no meshes"
            variants = _variant_hint(stage, Sdf.Path(prim_path))
            if variants:
                hint += f"; it may be in an unselected variant ({variants}): select it in the layer"
            raise InputNotFoundError(f"no prim at <{prim_path}> in {quote_path(path)}; {hint}. Pass one with {flag}.")
        if prim.IsA(UsdGeom.Mesh):
            return [prim]
        found = _renderable(stage, prim, notes, where)
        if not found:
            meshes = _meshes(stage, prim) or _meshes(stage)
            raise InputError(
                f"<{prim_path}> in {quote_path(path)} is a {prim.GetTypeName() or 'typeless prim'} with no mesh below it "
                f"that a render shows; meshes: {_list(meshes) or 'none'}. Pass one with {flag}."
            )
        return found
    default = stage.GetDefaultPrim()
    found = _renderable(stage, default, notes, where) if default else []
    if not found:
        found = _renderable(stage, None, notes, where)
    if not found:
        hidden = _meshes(stage)
        if hidden:
            raise InputError(f"{where} shows no mesh: {_list(hidden)} are guides, proxies or invisible; "
                             f"name one with {flag}.")
        raise InputError(f"{where} holds no Mesh prim; pass a layer with a UsdGeom.Mesh.")
    return found


def _variant_hint(stage: Usd.Stage, path: Sdf.Path) -> str:
    """The variant sets on the existing ancestors of ``path``, with their selections."""
    out = []
    for ancestor in path.GetPrefixes():
        prim = stage.GetPrimAtPath(ancestor)
        if not prim:
            break
        vsets = prim.GetVariantSets()
        for name in vsets.GetNames():
            vs = vsets.GetVariantSet(name)
            out.append(f"<{ancestor}> {name} = {vs.GetVariantSelection() or '(none)'} of {', '.join(vs.GetVariantNames())}")
    return "; ".join(out)


def job_record(output: str, digest_attr: str, inputs_attr: str) -> tuple[str, list[str]] | None:
    """(digest, input files as absolute paths) a usdmorph output records (``write/digest.py``), or
    None when it records none or does not open."""
    try:
        layer = Sdf.Layer.OpenAsAnonymous(output)
    except Exception:  # noqa: BLE001 - an unreadable output is simply not up to date
        return None
    if layer is None:
        return None
    stage = Usd.Stage.Open(layer)
    base = os.path.dirname(os.path.abspath(output))
    for prim in stage.Traverse():
        attr = prim.GetAttribute(digest_attr)
        if attr and attr.Get():
            files = prim.GetAttribute(inputs_attr).Get() or []  # asset[] (0.5), string[] (0.4)
            paths = [getattr(f, "path", f) for f in files]
            return str(attr.Get()), [os.path.normpath(os.path.join(base, p)) for p in paths]
    return None

