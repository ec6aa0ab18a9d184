"""Every tolerance of usdmorph, named once with its reason.

Module constants rather than a dataclass, so that the compiled kernels (numba freezes module
globals as compile-time constants) read the same values as the numpy code. Values are unitless
unless the name says otherwise; "pixel" means output texels.
"""

from __future__ import annotations

#: A floor for divisors that are zero only for degenerate input (a chart or triangle of no
#: area, a singular value of 0): keeps the arithmetic finite and changes no real value.
TINY = 1e-300

#: A triangle is degenerate when twice its area is at most this share of its longest edge
#: squared (plus ``FLOAT32_UV_NOISE``): its orientation has no reliable sign (triangles.py).
DEGENERATE_AREA = 1e-6
#: Two float32 ulps at 1.0, times the longest edge: the noise that UVs stored as float32 carry.
FLOAT32_UV_NOISE = 2.4e-7

#: A UV triangle whose area is at most this share of the map's extent squared has collapsed
#: to a point or a line (mesh.py's check of a whole map); the extent itself is floored at
#: ``MAP_EXTENT_FLOOR`` so an all-zero map counts as collapsed.
COLLAPSED_UV_AREA = 1e-12
MAP_EXTENT_FLOOR = 1e-30

#: Twice the area, in texels squared, below which a triangle covers no texel centre reliably:
#: the rasteriser and the seam sweep skip it (its neighbours cover the texels).
PIXEL_AREA = 1e-12
#: How far outside an edge (in barycentric units) a texel centre still belongs to a triangle:
#: closes the cracks that rounding would open between two triangles sharing an edge. Also
#: the rasteriser's padding of a triangle's bounding box, in texels.
EDGE_SLACK = 1e-9
#: A texel centre is strictly inside a triangle (for the overlap count) when all three
#: barycentric coordinates exceed this: texels on a shared edge are not counted twice.
STRICTLY_INSIDE = 1e-7
#: The seam sweep accepts a point across the seam this far outside the triangle there
#: (barycentric units), for the round-off of mapping it through the seam's similarity.
SEAM_SLACK = 1e-6
#: A seam edge shorter than this (texels squared) has no direction to continue along.
SEAM_EDGE_LENGTH2 = 1e-12

#: A lanczos3 tap offset below this is a tap on the texel centre (weight 1, the rest 0):
#: sin(x)/x is undefined at 0.
LANCZOS_CENTRE = 1e-9
#: A per-triangle shared -> input Jacobian with |det| at most this (texels squared per texel
#: squared) is singular: that triangle takes one sample and no footprint.
SINGULAR_JACOBIAN = 1e-12
#: The st edge matrix of a triangle with |det| at most this cannot turn a tangent frame.
SINGULAR_ST_FRAME = 1e-18
#: A normal (or tangent) shorter than this has no direction and is left as it is.
ZERO_LENGTH = 1e-12

#: Packing: a piece whose area is under this share of the largest piece's is too small to
#: tell xatlas's common scale (its texel rounding dominates).
SIZEABLE_PIECE = 1e-2
#: Packing: the thickness added to a flat piece's box so that a sliver has an extent.
PACKING_THICKNESS = 1e-9
#: Packing: a gap this close to the wanted gap (in texels) is the wanted gap.
PACKING_GAP = 1e-9

#: The shape path (``_kernels/path.py``): an edge length at most ``PATH_LENGTH_FLOOR`` has no
#: direction, and a face J e_src whose two edges span a normal at most ``PATH_PLANE_FLOOR``
#: times the first edge squared has no plane to turn the lerped lengths in (it keeps J e_src);
#: a rotation of at most ``PATH_TURN_FLOOR`` radians has no axis (the identity).
PATH_LENGTH_FLOOR = 1e-300
PATH_PLANE_FLOOR = 1e-24
PATH_TURN_FLOOR = 1e-12
