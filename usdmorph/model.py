"""Frozen data passed between the stages of the pipeline (numpy arrays, no pxr objects).

Shapes and dtypes are part of the contract: every array below is documented with both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class UVSet:
    """A texture-coordinate primvar flattened to one index per face-vertex corner.

    values : (m, 2) float64, ``st`` with (0, 0) at the image's bottom-left.
    corner_index : (c,) int64, the value used by each face-vertex corner (c = len(faceVertexIndices)).
    interpolation : "vertex" or "faceVarying", as authored.
    """

    name: str
    values: np.ndarray
    corner_index: np.ndarray
    interpolation: str

    def corners(self) -> np.ndarray:
        """(c, 2) float64: the ``st`` of every face-vertex corner."""
        return self.values[self.corner_index]


@dataclass(frozen=True)
class TextureRef:
    """Where a mesh's colour texture comes from.

    ``resolved`` is the file to read; ``authored`` the asset path as written; ``origin`` the
    attribute it was found on (``</Looks/M/Tex.inputs:file>``) or ``"--source-texture"``.
    ``wrap`` is (wrapS, wrapT) for lookups outside [0, 1]: repeat, clamp, mirror or black.
    ``opacity_from_alpha``: the UsdPreviewSurface's ``opacity`` is this texture's ``outputs:a``.
    """

    resolved: str
    authored: str
    origin: str
    wrap: tuple[str, str] = ("repeat", "repeat")
    color_space: str = "auto"
    identifier: str = ""  # what to call it in reports: the package path for a texture inside a .usdz
    opacity_from_alpha: bool = False
    udim_tiles: tuple[tuple[int, str], ...] = ()  # (tile number, file) when the path holds <UDIM>
    fallback: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # the UsdUVTexture's, for missing tiles
    weight: float = 1.0  # the colour times this: standard_surface's base, open_pbr_surface's base_weight
    #: the st the texture is looked up at, as its network transforms the mesh's (``texcoord.py``:
    #: UsdTransform2d, MaterialX place2d, tiledimage's uvtiling / uvoffset); () for none
    transform: tuple = ()
    #: a UsdUVTexture's scale and bias (r, g, b, a) on the straight colour, after decoding
    scale: tuple = (1.0, 1.0, 1.0, 1.0)
    bias: tuple = (0.0, 0.0, 0.0, 0.0)

    @property
    def name(self) -> str:
        return self.identifier or self.resolved


#: UsdPreviewSurface inputs morphed besides diffuseColor: name -> (kind, MaterialX type, the
#: spec's default). "colour" inputs are colour-managed like diffuseColor; "data" never are;
#: "normal" is a tangent-space normal map, turned with the shared map's tangent frames.
SURFACE_INPUTS = {
    "normal": ("normal", "vector3", (0.0, 0.0, 1.0)),
    "emissiveColor": ("colour", "color3", (0.0, 0.0, 0.0)),
    "specularColor": ("colour", "color3", (0.0, 0.0, 0.0)),
    "metallic": ("data", "float", 0.0),
    "roughness": ("data", "float", 0.5),
    "clearcoat": ("data", "float", 0.0),
    "clearcoatRoughness": ("data", "float", 0.01),
    "opacity": ("data", "float", 1.0),
    "occlusion": ("data", "float", 1.0),
    "ior": ("data", "float", 1.5),
    "displacement": ("data", "float", 0.0),  # signed: warped without the clamp at 0
}


@dataclass(frozen=True)
class MaterialInput:
    """One UsdPreviewSurface input besides diffuseColor, as one input mesh's material has it.

    ``texture`` when a UsdUVTexture feeds it (its ``output``: rgb, r, g, b or a; ``scale`` and
    ``bias`` as authored, applied after decoding), else ``value``, the authored constant (a
    float, or an (r, g, b) tuple) or UsdPreviewSurface's default.
    """

    name: str
    texture: TextureRef | None = None
    output: str = "rgb"
    scale: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    bias: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    value: float | tuple[float, float, float] | None = None


@dataclass(frozen=True)
class FaceSubset:
    """A GeomSubset of a mesh's faces: its prim name, family (``materialBind``, or another) and
    the faces (int64, sorted, unique), with the family's type (``partition``, ``nonOverlapping``,
    ``unrestricted``)."""

    name: str
    family: str
    faces: np.ndarray
    family_type: str = "unrestricted"


@dataclass(frozen=True)
class Look:
    """What some faces of an input wear: the material a renderer shows there (a ``materialBind``
    GeomSubset's, else the mesh's own), as its colour texture and its other inputs.

    faces : (k,) int64, sorted, the faces (of the whole side: every part's, in order) it covers.
    """

    faces: np.ndarray
    texture: TextureRef
    material: tuple = ()  # MaterialInput, the surface's other inputs that are authored
    binding: str = ""  # what binds it: the material's path and the prim bound (for the log)


@dataclass(frozen=True)
class Part:
    """One mesh of a side read as a whole asset: its path below the asset's root (the output's
    mesh is named after it), the ranges of the side's points, faces and face-vertex corners it
    holds, and what only it has (subdivision scheme, GeomSubsets with faces counted in the part).
    """

    name: str  # "ambulance/geo": the prim path below the read root
    prim_path: str
    points: tuple[int, int]
    faces: tuple[int, int]
    corners: tuple[int, int]
    subdivision_scheme: str = "catmullClark"
    subsets: tuple = ()  # FaceSubset, faces counted from the part's first face
    reversed: bool = False  # its faces' corners were reversed to the side's orientation


@dataclass(frozen=True)
class MeshData:
    """One input mesh, read at one time code, in world space.

    points : (n, 3) float64, the mesh's points times its local-to-world transform at the read
    time (the target's then converted into the source's up axis and units).
    face_counts : (f,) int64.  face_indices : (c,) int64.
    """

    layer: str
    prim_path: str
    points: np.ndarray
    face_counts: np.ndarray
    face_indices: np.ndarray
    orientation: str
    subdivision_scheme: str
    uv: UVSet
    texture: TextureRef | None
    up_axis: str
    meters_per_unit: float
    time: str = "default"
    conversion: str = ""
    material: tuple[MaterialInput, ...] = ()  # the surface's other inputs that are authored
    transform: tuple = ()  # the local-to-world 4x4 (USD's row-vector convention) applied; () for none
    transform_time: str = ""  # when it was read ("default", "1", "1 (first time sample)")
    variants: tuple = ()  # ((set, name), ...) the variant selections in force on the mesh and its ancestors
    subsets: tuple = ()  # FaceSubset, the mesh's face GeomSubsets in prim order
    #: Look, per face the material a renderer shows when the faces wear more than one (each
    #: read as authored; ``material/bake.py`` bakes them into one atlas); () when every face
    #: wears ``texture`` and ``material``
    looks: tuple = ()
    #: Part, the meshes of a side read as one surface (a whole asset); () for one mesh
    parts: tuple = ()
    #: TextureRef, what the side's looks were baked from (the files the digest covers); ()
    baked_from: tuple = ()


@dataclass(frozen=True)
class Triangulation:
    """Fan triangulation of the polygons; the authored polygons are kept for output.

    corners : (t, 3) int64, face-vertex corner indices of each triangle.
    face : (t,) int64, the polygon each triangle came from.
    """

    corners: np.ndarray
    face: np.ndarray


@dataclass(frozen=True)
class SharedUV:
    """The shared ("interpolation") UV map both ends of the morph use.

    values : (k, 2) float64 st.  corner_index : (c,) int64, like ``UVSet.corner_index``.
    rotation_degrees : the global rotation applied to the source map (thesis eq. 3.4-3.5).
    flipped : triangles whose orientation is opposite to the rest of their UV island.
    degenerate : triangles of (near) zero area in the shared map.
    fit_scale, fit_offset : the similarity ``st' = st * scale + offset`` that fitted it in [0,1]²
    (``rotate`` only; ``arap`` packs its charts instead).
    charts, mirrored_charts, repaired_charts : pieces of the map (``arap``), those whose two
    input pieces are mirror images, and those the injectivity repair changed.
    quality : the report of ``shared_map.assess`` (flips, overlap, distortion, density).
    """

    values: np.ndarray
    corner_index: np.ndarray
    interpolation: str
    method: str
    blend: float
    rotation_degrees: float
    flipped: int
    degenerate: int
    fit_scale: float = 1.0
    fit_offset: tuple[float, float] = (0.0, 0.0)
    charts: int = 1
    mirrored_charts: int = 0
    repaired_charts: int = 0
    quality: dict = field(default_factory=dict)

    def corners(self) -> np.ndarray:
        return self.values[self.corner_index]


@dataclass(frozen=True)
class Image:
    """A decoded texture in memory.

    pixels : (h, w, len(channels)) float32, scene-linear, rows from the top of the image,
    colour premultiplied by alpha where there is alpha.
    channels : the layout, ``Y``, ``YA``, ``RGB`` or ``RGBA`` (usdmorph.channels).
    """

    path: str
    pixels: np.ndarray
    source_format: str
    source_color_space: str
    metadata: dict = field(default_factory=dict)
    channels: str = "RGB"

    @property
    def width(self) -> int:
        return int(self.pixels.shape[1])

    @property
    def height(self) -> int:
        return int(self.pixels.shape[0])
