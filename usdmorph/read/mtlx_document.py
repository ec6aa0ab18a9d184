"""MaterialX documents referenced into USD (``references = @look.mtlx@</MaterialX/Materials>``),
read with MaterialX's own Python library: usd-core's wheel has no MaterialX file-format plugin, so
USD composes nothing there and the mesh's binding points at a material that does not exist.

``material_colour`` follows the document as a renderer would for the base colour: the
``surfacematerial`` -> its ``surfaceshader`` (standard_surface, open_pbr_surface or
UsdPreviewSurface) -> the colour input (``base_color`` / ``diffuseColor``) -> a value, or a node
graph's output -> an ``image`` / ``tiledimage`` node -> its ``file`` (relative to the document,
with its ``fileprefix``) and ``colorspace``. The only module that imports MaterialX.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import InputError, quote_path

#: the colour input of each surface shader usdmorph reads, its weight input, and the weight where
#: MaterialX's standard library is not at hand (its own default wins: ``_library_default``)
_COLOUR = {"standard_surface": ("base_color", "base", 1.0), "open_pbr_surface": ("base_color", "base_weight", 1.0),
           "UsdPreviewSurface": ("diffuseColor", "", 1.0)}
#: MaterialX colour spaces that are sRGB-encoded (the rest is decoded as stored: linear)
_SRGB = ("srgb_texture", "srgb_displayp3")


@dataclass(frozen=True)
class MtlxColour:
    """What a document's material shows as its base colour: a texture (``file``, ``colorspace``:
    "sRGB" or "raw") or a constant ``value``, times ``weight``; ``origin`` names the node."""

    file: str = ""
    colorspace: str = "auto"
    value: tuple | None = None
    weight: float = 1.0
    origin: str = ""
    transform: tuple = ()  # the st the image is looked up at (``texcoord.py``); () for the mesh's own


def _read(path: str, where: str = ""):
    """The document at ``path``, read (and upgraded to the library's version) by MaterialX, once
    per version of the file (the colour and the other inputs read it for each mesh bound to it);
    ``where``: the mesh bound to it, for messages."""
    stat = os.stat(path)
    key = (os.path.abspath(path), stat.st_mtime_ns, stat.st_size)
    if key not in _DOCUMENTS:
        _DOCUMENTS.clear()  # the last few documents of one read: no more
        _DOCUMENTS[key] = _parse(path, where)
    return _DOCUMENTS[key]


_DOCUMENTS: dict = {}


def _parse(path: str, where: str):
    import MaterialX as mx

    bound = f" (bound to mesh {where})" if where else ""

    doc = mx.createDocument()
    try:
        mx.readFromXmlFile(doc, path)
    except mx.ExceptionParseError as exc:
        raise InputError(f"MaterialX document {quote_path(path)}{bound} does not parse{_line_of(path, str(exc))}: "
                         f"{str(exc).strip()}; fix the document (it must be valid XML).") from None
    except mx.Exception as exc:
        raise InputError(f"MaterialX document {quote_path(path)}{bound} cannot be read: {str(exc).strip()}; "
                         "fix the document.") from None
    return doc


def _line_of(path: str, message: str) -> str:
    """' at line N' for MaterialX's 'at character K' (its parser counts characters), else ''."""
    import re

    found = re.search(r"at character (\d+)", message)
    if not found:
        return ""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read(int(found.group(1)))
    except OSError:
        return ""
    return f" at line {text.count(chr(10)) + 1}"


def material_names(path: str) -> list[str]:
    """The names of the document's materials (``surfacematerial`` nodes)."""
    return [m.getName() for m in _read(path).getMaterialNodes()]


def material_colour(path: str, name: str, where: str) -> MtlxColour:
    """The base colour of material ``name`` in the document at ``path`` (see the module)."""
    doc = _read(path, where)
    material = doc.getChild(name)
    if material is None or material.getCategory() != "surfacematerial":
        names = [m.getName() for m in doc.getMaterialNodes()]
        raise InputError(f"MaterialX document {quote_path(path)} has no material {name!r} (bound to mesh {where}); "
                         f"its materials: {', '.join(names) or 'none'}. Fix the binding or the document.")
    shader_input = material.getInput("surfaceshader")
    shader = shader_input.getConnectedNode() if shader_input is not None else None
    if shader is None:
        raise InputError(f"material {name!r} in {quote_path(path)} has no surfaceshader; fix the document.")
    category = shader.getCategory()
    if category not in _COLOUR:
        raise InputError(f"material {name!r} in {quote_path(path)} is shaded by {category!r}; usdmorph reads "
                         f"{', '.join(_COLOUR)}: bake it into one of those, or pass --source-texture/--target-texture FILE.")
    colour_name, weight_name, _fallback = _COLOUR[category]
    weight = 1.0
    if weight_name:
        own = shader.getInput(weight_name)
        weight = float(own.getValue()) if own is not None and own.getValue() is not None else _library_default(shader, weight_name)
    node_name = f"<{shader.getNamePath()}.{colour_name}> in {quote_path(path)}"
    inp = shader.getInput(colour_name)
    if inp is None:
        default = (0.8, 0.8, 0.8) if category != "UsdPreviewSurface" else (0.18, 0.18, 0.18)
        return MtlxColour(value=default, weight=weight, origin=f"{node_name} (the shader's default)")
    node = _node_behind(inp)
    if node is None:
        value = inp.getValue()
        if value is None:
            raise InputError(f"{node_name} is fed by nothing usdmorph can read; give it a value or an image, or pass "
                             "--source-texture/--target-texture FILE.")
        return MtlxColour(value=tuple(float(v) for v in value)[:3], weight=weight, origin=node_name)
    if node.getCategory() not in ("image", "tiledimage"):
        raise InputError(f"{node_name} is fed by a {node.getCategory()} node usdmorph cannot bake; bake it into an image, "
                         "or pass --source-texture/--target-texture FILE.")
    resolved, space = _image_file(node, path)
    return MtlxColour(file=resolved, colorspace=space, weight=weight, origin=f"<{node.getNamePath()}.file> in {quote_path(path)}",
                      transform=image_transform(node))


def _vec(node, name: str, default):
    inp = node.getInput(name)
    value = inp.getValue() if inp is not None else None
    if value is None:
        return default
    return tuple(float(v) for v in value) if hasattr(value, "__len__") else float(value)


def image_transform(node) -> tuple:
    """The map from the mesh's UVs to the st an image / tiledimage node reads (``texcoord.py``):
    a tiledimage's uvtiling and uvoffset, then every place2d on its texcoord input, composed."""
    from .. import texcoord

    out = texcoord.tiled(_vec(node, "uvtiling", (1.0, 1.0)), _vec(node, "uvoffset", (0.0, 0.0))) \
        if node.getCategory() == "tiledimage" else ()
    inp = node.getInput("texcoord")
    for _ in range(8):
        place = inp.getConnectedNode() if inp is not None else None
        if place is None or place.getCategory() != "place2d":
            break
        out = texcoord.compose(out, texcoord.place2d(_vec(place, "pivot", (0.0, 0.0)), _vec(place, "scale", (1.0, 1.0)),
                                                     _vec(place, "rotate", 0.0), _vec(place, "offset", (0.0, 0.0)),
                                                     int(_vec(place, "operationorder", 0.0))))
        inp = place.getInput("texcoord")
    return out


def _image_file(node, path: str) -> tuple[str, str]:
    """(the file an image / tiledimage node reads, resolved against the document's folder and
    its fileprefix; "sRGB" or "raw" from its colorspace, else the document's)."""
    file_input = node.getInput("file")
    authored = file_input.getValueString() if file_input is not None else ""
    if not authored:
        raise InputError(f"image node <{node.getNamePath()}> in {quote_path(path)} names no file; fix the document.")
    resolved = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), file_input.getActiveFilePrefix() + authored))
    if not os.path.isfile(resolved):
        raise InputError(f"texture {quote_path(resolved)} (from <{node.getNamePath()}.file> in {quote_path(path)}) "
                         "does not exist; fix the document's file or fileprefix.")
    space = file_input.getActiveColorSpace() or ""
    return resolved, "sRGB" if space in _SRGB else "raw"


_LIBRARY: list = []


def _library_default(shader, name: str) -> float:
    """The default of input ``name`` of ``shader``'s node definition in MaterialX's standard
    library (a document is read upgraded to the library's version, whose defaults then apply)."""
    import MaterialX as mx

    if not _LIBRARY:
        lib = mx.createDocument()
        mx.loadLibraries(mx.getDefaultDataLibraryFolders(), mx.getDefaultDataSearchPath(), lib)
        _LIBRARY.append(lib)
    nodedef = _LIBRARY[0].getNodeDef(shader.getNodeDefString() or f"ND_{shader.getCategory()}_surfaceshader")
    value = nodedef.getInput(name).getValue() if nodedef is not None and nodedef.getInput(name) is not None else None
    return float(value) if value is not None else _COLOUR[shader.getCategory()][2]


@dataclass(frozen=True)
class MtlxInput:
    """One surface input of a document's material besides the colour, in UsdPreviewSurface's
    terms: a texture (``file``, ``colorspace``, ``output`` "rgb" or "r", ``scale`` and ``bias``
    applied after decoding) or a constant ``value``."""

    name: str
    file: str = ""
    colorspace: str = "raw"
    output: str = "rgb"
    scale: tuple = (1.0, 1.0, 1.0, 1.0)
    bias: tuple = (0.0, 0.0, 0.0, 0.0)
    value: float | tuple | None = None
    transform: tuple = ()  # the st the image is looked up at (``texcoord.py``); () for the mesh's own


#: the MaterialX categories of the surface shaders read, and the USD shader ids their names are under
SHADER_IDS = {"standard_surface": "ND_standard_surface_surfaceshader", "open_pbr_surface": "ND_open_pbr_surface_surfaceshader",
              "UsdPreviewSurface": "ND_UsdPreviewSurface_surfaceshader"}


def material_inputs(path: str, name: str, where: str, names_by_id: dict, types: dict) -> list[MtlxInput]:
    """The other surface inputs of material ``name``: for each UsdPreviewSurface input in
    ``types`` (name -> MaterialX type) but diffuseColor, the shader's own input
    (``names_by_id[shader id][name]`` = (own name, weight input, weight default, own default);
    UsdPreviewSurface's own names when the id has none) as a texture or a constant, times its
    weight. A normal through a ``normalmap`` node is decoded as 2 x - 1."""
    doc = _read(path, where)
    material = doc.getChild(name)
    shader = material.getInput("surfaceshader").getConnectedNode() if material is not None else None
    if shader is None or shader.getCategory() not in SHADER_IDS:
        return []
    names = names_by_id.get(SHADER_IDS[shader.getCategory()], {})
    out = []
    for preview, mx_type in types.items():
        if names and preview not in names:
            continue
        own, weight_name, weight_default, own_default = names[preview] if names else (preview, "", 1.0, None)
        weight = 1.0
        if weight_name:
            w = shader.getInput(weight_name)
            weight = float(w.getValue()) if w is not None and w.getValue() is not None else float(weight_default)
            if weight == 0.0:
                continue
        inp = shader.getInput(own)
        if inp is None:
            if own_default is not None:
                out.append(MtlxInput(name=preview, value=float(own_default)))
            continue
        node = _node_behind(inp)
        scale, bias = (1.0, 1.0, 1.0, 1.0), (0.0, 0.0, 0.0, 0.0)
        if node is not None and node.getCategory() == "normalmap":
            scale, bias = (2.0, 2.0, 2.0, 1.0), (-1.0, -1.0, -1.0, 0.0)
            node = node.getInput("in").getConnectedNode() if node.getInput("in") is not None else None
        if node is not None and node.getCategory() in ("image", "tiledimage"):
            resolved, space = _image_file(node, path)
            if weight != 1.0:
                scale = tuple(v * weight for v in scale[:3]) + scale[3:]
                bias = tuple(v * weight for v in bias[:3]) + bias[3:]
            out.append(MtlxInput(name=preview, file=resolved, colorspace=space,
                                 output="r" if mx_type == "float" else "rgb", scale=scale, bias=bias,
                                 transform=image_transform(node)))
            continue
        if node is not None:
            raise InputError(f"<{shader.getNamePath()}.{own}> in {quote_path(path)} (mesh {where}) is fed by a "
                             f"{node.getCategory()} node, not an image; bake it into an image.")
        value = inp.getValue()
        if value is None:
            continue
        if mx_type == "float":
            out.append(MtlxInput(name=preview, value=float(value if not hasattr(value, "__len__") else value[0]) * weight))
        else:
            out.append(MtlxInput(name=preview, value=tuple(float(v) * weight for v in value)))
    return out


def _node_behind(inp):
    """The node an input reads, through a node graph's output, or None."""
    node = inp.getConnectedNode()
    if node is None and inp.getNodeGraphString():
        graph = inp.getDocument().getNodeGraph(inp.getNodeGraphString())
        out = graph.getOutput(inp.getOutputString()) if graph is not None else None
        node = out.getConnectedNode() if out is not None else None
    return node
