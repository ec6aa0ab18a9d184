"""The target's textures through a surface correspondence, texel by texel where it matters.

The wrapped target (``correspond/match.py``) carries the target's UVs at the source's corners,
and a texel of a source triangle inside one chart of the target's map is looked up through
them like any other. A source triangle whose corners land in different charts straddles a
seam of the target's map: interpolating its corners' UVs would sweep across the map and
smear. Its texels are instead taken one by one: the texel's point on the end surface, the
closest point of the target there, the target's own UV at that point (``Straddles``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..correspond.match import Match
from .coverage import Coverage
from .normals import tangent_frames, turns_between


@dataclass(frozen=True)
class Straddles:
    """Texels of straddling triangles: flat indices (k,) into the (h, w) output, the target's
    st there (k, 2) and its triangle (k,), and the source triangle each lies on (k,)."""

    texels: np.ndarray
    st: np.ndarray
    target_tri: np.ndarray
    source_tri: np.ndarray

    def __len__(self) -> int:
        return len(self.texels)


def straddle_texels(coverage: Coverage, match: Match, tri_vertices: np.ndarray) -> Straddles:
    """Where each texel of a straddling triangle reads the target. ``tri_vertices`` (t, 3): the
    source's triangles as vertex indices."""
    tri_id = coverage.tri_id.ravel()
    hit = tri_id >= 0
    hit[hit] = match.straddles[tri_id[hit]]
    texels = np.nonzero(hit)[0]
    tris = tri_id[texels]
    bary = coverage.bary.reshape(-1, 3)[texels].astype(np.float64)
    points = np.einsum("kc,kcd->kd", bary, match.end[tri_vertices[tris]])
    found = match.surface.closest(points)
    st = np.einsum("kc,kcd->kd", found.bary, match.target_st[found.tri])
    return Straddles(texels=texels, st=st, target_tri=found.tri, source_tri=tris)


def normal_turns(straddles: Straddles, match: Match, end_tri_points: np.ndarray, shared_tri_st: np.ndarray) -> np.ndarray:
    """(k, 2, 2) per straddling texel: from the target's own tangent frame there (its triangle
    on the target's geometry and map) to the shared map's on the end geometry."""
    tp = match.surface.points[match.surface.tris[straddles.target_tri]]
    own = tangent_frames(tp, match.target_st[straddles.target_tri])
    return turns_between(own, tangent_frames(end_tri_points[straddles.source_tri], shared_tri_st[straddles.source_tri]))
