"""Landmarks: the user's pairs of points, one on each mesh, that must land on each other.

The file (``--landmarks FILE.json``)::

    {"landmarks": [{"name": "left_eye", "source": [x, y, z], "target": [x, y, z]},
                   {"name": "tail_tip", "source": {"vertex": 17}, "target": [x, y, z]}]}

A 3-list is a position in that input stage's world space at the read time; ``{"vertex": N}``
indexes that mesh's own points. A position within ``SNAP_SHARE`` of its mesh's bounding-box
diagonal is snapped to the surface; farther is refused. Every problem is an ``InputError``
(exit 65) naming the file and the entry.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, InputNotFoundError, quote_path
from .surface import Surface

#: a landmark position may lie this far (share of its mesh's diagonal) off the surface
SNAP_SHARE = 0.02


@dataclass(frozen=True)
class Landmark:
    """One pair as the file gives it: each side an int (a vertex) or a (3,) position."""

    name: str
    source: int | tuple
    target: int | tuple


@dataclass(frozen=True)
class Placed:
    """The landmarks on both surfaces: names, and per side (m,) triangles, (m, 3)
    barycentrics and (m, 3) points; ``snapped`` (m, 2) how far each was moved onto its
    surface (0 for a vertex)."""

    names: tuple
    source_tri: np.ndarray
    source_bary: np.ndarray
    source_point: np.ndarray
    target_tri: np.ndarray
    target_bary: np.ndarray
    target_point: np.ndarray
    snapped: np.ndarray

    def __len__(self) -> int:
        return len(self.names)


def _entry_error(path: str, where: str, problem: str) -> InputError:
    return InputError(f"landmarks file {quote_path(path)} {where}: {problem}")


def _side(value, path: str, where: str, side: str):
    if isinstance(value, dict):
        if set(value) != {"vertex"} or isinstance(value["vertex"], bool) or not isinstance(value["vertex"], int):
            raise _entry_error(path, where, f'its "{side}" must be [x, y, z] or {{"vertex": N}} with a whole number N; '
                               "fix the entry.")
        return int(value["vertex"])
    if (isinstance(value, list) and len(value) == 3
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        return tuple(float(v) for v in value)
    raise _entry_error(path, where, f'its "{side}" must be [x, y, z] (three finite numbers) or {{"vertex": N}}; '
                       "fix the entry.")


def read_landmarks(path: str) -> list[Landmark]:
    """Parse and check the file's form (not yet against the meshes)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except FileNotFoundError:
        raise InputNotFoundError(f"landmarks file {quote_path(path)} does not exist; check --landmarks.") from None
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or "it is not UTF-8 text"
        raise InputError(f"landmarks file {quote_path(path)} cannot be read: {reason}; check --landmarks.") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"landmarks file {quote_path(path)} is not JSON (line {exc.lineno}, column {exc.colno}: "
                         f"{exc.msg}); fix the file.") from None
    if not isinstance(data, dict) or not isinstance(data.get("landmarks"), list):
        raise InputError(f'landmarks file {quote_path(path)} must be an object with a "landmarks" list; '
                         'write it like {"landmarks": [{"name": "eye", "source": [x, y, z], "target": [x, y, z]}]}.')
    out, seen = [], {}
    for k, entry in enumerate(data["landmarks"]):
        where = f"entry {k}"
        if not isinstance(entry, dict):
            raise _entry_error(path, where, 'is not an object; write it like {"name": "eye", "source": [x, y, z], '
                               '"target": [x, y, z]}.')
        name = entry.get("name", f"#{k}")
        if not isinstance(name, str) or not name:
            raise _entry_error(path, where, 'its "name" must be a non-empty string; fix the entry.')
        where = f'entry {k} ("{name}")'
        if name in seen:
            raise _entry_error(path, where, f"repeats the name of entry {seen[name]}; give each landmark its own name.")
        seen[name] = k
        for side in ("source", "target"):
            if side not in entry:
                raise _entry_error(path, where, f'has no "{side}"; every landmark needs both sides.')
        unknown = sorted(set(entry) - {"name", "source", "target"})
        if unknown:
            raise _entry_error(path, where, f"has unknown key{'s' if len(unknown) > 1 else ''} "
                               f"{', '.join(map(repr, unknown))}; the keys are name, source and target.")
        out.append(Landmark(name, _side(entry["source"], path, where, "source"),
                            _side(entry["target"], path, where, "target")))
    if not out:
        raise InputError(f"landmarks file {quote_path(path)} lists no landmarks; add some or drop --landmarks.")
    return out


def _place_side(values: list, surface: Surface, convert, path: str, names: list, side: str, prim: str):
    """(tri, bary, point, snapped distance) of one side's landmarks on ``surface``."""
    n = len(surface.points)
    points = np.zeros((len(values), 3))
    is_vertex = np.zeros(len(values), dtype=bool)
    for k, v in enumerate(values):
        if isinstance(v, int):
            if not 0 <= v < n:
                raise _entry_error(path, f'entry {k} ("{names[k]}")', f'its {side} vertex {v} is outside [0, {n}) of '
                                   f"<{prim}>; fix the index.")
            points[k] = surface.points[v]
            is_vertex[k] = True
        else:
            points[k] = convert(np.array([v]))[0]
    hit = surface.closest(points)
    limit = SNAP_SHARE * surface.diagonal
    far = np.nonzero(~is_vertex & (hit.distance > limit))[0]
    if len(far):
        k = int(far[np.argmax(hit.distance[far])])
        raise _entry_error(path, f'entry {k} ("{names[k]}")',
                           f"its {side} position lies {hit.distance[k] / max(surface.diagonal, 1e-300):.1%} of the "
                           f"diagonal from <{prim}>'s surface (at most {SNAP_SHARE:.0%} is snapped onto it); give a "
                           "point on the surface, in the stage's world space at the read time, or a vertex.")
    return hit.tri, hit.bary, np.where(is_vertex[:, None], points, hit.point), np.where(is_vertex, 0.0, hit.distance)


def place(landmarks: list[Landmark], path: str, source: Surface, target: Surface, source_prim: str,
          target_prim: str, convert_target=lambda p: p) -> Placed:
    """The landmarks on both surfaces. ``convert_target`` maps a target-side position from the
    target stage's world space into the frame the target's points are in (up axis, units)."""
    names = [lm.name for lm in landmarks]
    s_tri, s_bary, s_point, s_snap = _place_side([lm.source for lm in landmarks], source, lambda p: p, path, names,
                                                 "source", source_prim)
    t_tri, t_bary, t_point, t_snap = _place_side([lm.target for lm in landmarks], target, convert_target, path, names,
                                                 "target", target_prim)
    return Placed(tuple(names), s_tri, s_bary, s_point, t_tri, t_bary, t_point, np.stack([s_snap, t_snap], axis=1))
