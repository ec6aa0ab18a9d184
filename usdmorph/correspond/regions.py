"""Parts as regions (issue 26): where both meshes name their parts alike — GeomSubsets of faces,
the Teapot's Body/Lid/Spout/Handle and body/lid/spout/handle — each source part goes onto its
namesake. Every closest-point question of the fit (the proxy's, the dense bend's, the pull's,
the projection's) is then asked within a part: a source point looks only at its part's
namesake on the target, a target sample only at the source part that goes onto its part.

``--regions auto`` (the default) pairs the subsets whose names match case-insensitively, when
at least two do; ``off`` pairs none; a FILE.json pairs names that differ:
``{"regions": {"Body": "body", "Lid": "lid_top"}}`` (source subset -> target subset). Faces in
no paired subset form one more region on each side, paired with each other (or, where one side
has none, left free to go anywhere). Landmarks still win where given (they are met exactly).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, InputNotFoundError, quote_path
from .surface import Hit, Surface

#: the label of a point that may land anywhere
ANY = -1

REGION_MODES = ("auto", "off")


@dataclass
class Regions:
    """Per source triangle and per target triangle, the index of its pair (``names``), or the
    pair of the faces in no subset, or ``ANY``."""

    source: np.ndarray  # (ts,) int64
    target: np.ndarray  # (tt,) int64
    names: list  # [(source name, target name)], the pairs' names, the unnamed rest last if any
    _subs: dict = field(default_factory=dict)

    def vertex_labels(self, tris: np.ndarray, count: int) -> np.ndarray:
        """(n,) each source vertex's region: that of a triangle using it (the highest-numbered,
        so that a named part wins over the unnamed rest where they meet)."""
        out = np.full(count, ANY, dtype=np.int64)
        np.maximum.at(out, tris.ravel(), np.repeat(self.source, 3))
        return out

    def figures(self) -> dict:
        return {"pairs": [{"source": a, "target": b} for a, b in self.names],
                "source_faces": [int((self.source == k).sum()) for k in range(len(self.names))],
                "target_faces": [int((self.target == k).sum()) for k in range(len(self.names))]}


def closest(surface: Surface, queries: np.ndarray, labels: np.ndarray, tri_labels: np.ndarray,
            cache: dict | None = None) -> Hit:
    """``surface.closest`` with each query restricted to the triangles of its label
    (``tri_labels``; a query labelled ``ANY``, or whose label no triangle has, looks at all)."""
    q = np.asarray(queries, dtype=np.float64).reshape(-1, 3)
    dist, tri = np.zeros(len(q)), np.zeros(len(q), np.int64)
    bary, point = np.zeros((len(q), 3)), np.zeros((len(q), 3))
    for label in np.unique(labels):
        mine = labels == label
        own = np.nonzero(tri_labels == label)[0] if label != ANY else np.zeros(0, np.int64)
        if len(own) == 0:
            sub, index = surface, None
        else:
            key = (id(surface), int(label))
            if cache is not None and key in cache:
                sub, index = cache[key]
            else:
                sub, index = Surface(surface.points, surface.tris[own]), own
                if cache is not None:
                    cache[key] = (sub, index)
        hit = sub.closest(q[mine])
        dist[mine], bary[mine], point[mine] = hit.distance, hit.bary, hit.point
        tri[mine] = hit.tri if index is None else index[hit.tri]
    return Hit(dist, tri, bary, point)


def find(src, tgt, s_face_of_tri: np.ndarray, t_face_of_tri: np.ndarray, mode: str) -> Regions | None:
    """The regions of ``src`` and ``tgt`` (``model.MeshData``; their GeomSubsets), per triangle
    (``*_face_of_tri``: each triangle's face), or None (fewer than two names pair, or ``off``).
    ``mode``: "auto", "off" or a FILE.json path."""
    if mode == "off" or not src.subsets or not tgt.subsets:
        return None
    s_names, t_names = {s.name: s.faces for s in src.subsets}, {s.name: s.faces for s in tgt.subsets}
    if mode == "auto":
        t_fold = {}
        for name in t_names:
            t_fold.setdefault(name.casefold(), name)
        pairs = [(name, t_fold[name.casefold()]) for name in s_names if name.casefold() in t_fold]
        if len(pairs) < 2:
            return None
    else:
        pairs = _read_pairs(mode, src, tgt, s_names, t_names)
    s_face = np.full(len(src.face_counts), len(pairs), dtype=np.int64)  # the unnamed rest
    t_face = np.full(len(tgt.face_counts), len(pairs), dtype=np.int64)
    for k, (a, b) in enumerate(pairs):
        s_face[s_names[a]] = k
        t_face[t_names[b]] = k
    names = list(pairs)
    s_rest, t_rest = (s_face == len(pairs)).any(), (t_face == len(pairs)).any()
    if s_rest and t_rest:
        names.append(("(in no subset)", "(in no subset)"))
    else:  # the rest of one side has no counterpart: free
        s_face[s_face == len(pairs)] = ANY
        t_face[t_face == len(pairs)] = ANY
    return Regions(s_face[s_face_of_tri], t_face[t_face_of_tri], names)


def _read_pairs(path: str, src, tgt, s_names: dict, t_names: dict) -> list:
    where = quote_path(path)
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except FileNotFoundError:
        raise InputNotFoundError(f"regions file {where} does not exist; check the path.") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the regions file {where}: {exc}; give a readable JSON file.") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"regions file {where} is not JSON (line {exc.lineno}: {exc.msg}); "
                         'write {"regions": {"SourceSubset": "TargetSubset"}}.') from None
    table = data.get("regions") if isinstance(data, dict) else None
    if not isinstance(table, dict) or not table:
        raise InputError(f'regions file {where} has no "regions" table; write {{"regions": {{"SourceSubset": '
                         '"TargetSubset"}}}.')
    pairs = []
    for a, b in table.items():
        if a not in s_names:
            raise InputError(f"regions file {where} names {a!r}, which is no GeomSubset of {quote_path(src.layer)} "
                             f"<{src.prim_path}>; it has {', '.join(sorted(s_names)) or 'none'}.")
        if not isinstance(b, str) or b not in t_names:
            raise InputError(f"regions file {where} pairs {a!r} with {b!r}, which is no GeomSubset of "
                             f"{quote_path(tgt.layer)} <{tgt.prim_path}>; it has {', '.join(sorted(t_names)) or 'none'}.")
        pairs.append((a, b))
    return pairs
