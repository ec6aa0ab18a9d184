"""The similarity (rotation, uniform scale, move; never a reflection) that puts the source on
the target: from three or more landmarks by Procrustes, else from the surfaces themselves:
centroids, area-derived scale and principal axes, every proper rotation the axes' signs allow
(and no turn at all), each refined by a few closest-point steps in both directions; the one
with the smallest residual wins."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..tolerances import TINY
from .surface import Surface

#: closest-point refinement steps per candidate rotation
REFINE_STEPS = 30
#: steps every candidate takes before the two best go on
COARSE_STEPS = 6
#: points drawn from each surface for the refinement
REFINE_SAMPLES = 2000
#: refinement steps of a whole asset's part from the wholes' alignment (its start is near: on the
#: car kit 12 steps end where 30 do, 6 fall short)
PART_REFINE_STEPS = 12
#: the refinement's damping, a share of the mean squared column of its system
DAMPING = 1e-3
#: a candidate within this share of the best residual is as good: the unturned one is kept then
TIE_SHARE = 0.05
#: a rival turn within this share of the best residual, which puts the source farther than
#: ``SELF_APART`` (share of its diagonal, mean) from itself, makes the alignment a guess: on
#: Spot -> Blub the cow facing the fish's tail is 3.4 % worse and 2.7 % apart; a chess piece's
#: turns about its axis are 0.3 % worse and 0.1 % apart; Utah -> Fancy teapot's spout onto the
#: handle is 9 % worse
AMBIGUOUS = 0.05
SELF_APART = 0.01


@dataclass(frozen=True)
class Similarity:
    """x -> scale * x @ rotation.T + offset."""

    rotation: np.ndarray  # (3, 3), det +1
    scale: float
    offset: np.ndarray  # (3,)
    method: str = "none"
    residual: float = 0.0  # mean symmetric closest-point distance after it, share of the target's diagonal
    candidates: int = 1
    rivals: tuple = ()  # (rotation, residual) of the other candidates after their first steps (automatic)

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(points) @ self.rotation.T + self.offset

    def figures(self) -> dict:
        angle = float(np.degrees(np.arccos(np.clip((np.trace(self.rotation) - 1.0) / 2.0, -1.0, 1.0))))
        return {"method": self.method, "rotation_degrees": round(angle, 3), "scale": float(self.scale),
                "offset": [float(v) for v in self.offset], "residual": float(self.residual),
                "candidates": self.candidates}


def umeyama(a: np.ndarray, b: np.ndarray, weights: np.ndarray | None = None) -> tuple[np.ndarray, float, np.ndarray]:
    """(rotation, scale, offset) minimising sum w |scale R a + t - b|^2 with det R = +1."""
    w = np.ones(len(a)) if weights is None else np.asarray(weights, dtype=np.float64)
    w = w / max(w.sum(), TINY)
    ma, mb = w @ a, w @ b
    da, db = a - ma, b - mb
    cov = (db * w[:, None]).T @ da
    u, sig, vt = np.linalg.svd(cov)
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2] = -1.0
    r = (u * d) @ vt
    var = float((w * (da * da).sum(axis=1)).sum())
    scale = float((sig * d).sum() / var) if var > TINY else 1.0
    return r, scale, mb - scale * (r @ ma)


def _axes(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Principal axes as columns, the widest first."""
    c = weights @ points
    d = points - c
    _vals, vecs = np.linalg.eigh((d * weights[:, None]).T @ d)
    return vecs[:, ::-1]


def _draw(surface: Surface, count: int, seed: int) -> np.ndarray:
    pts, w = surface.samples(count, seed=seed)
    if len(pts) <= count:
        return pts
    return pts[np.random.default_rng(seed).choice(len(pts), size=count, replace=False, p=w)]


def _rotation(omega: np.ndarray) -> np.ndarray:
    """The rotation exp([omega]x) (Rodrigues)."""
    angle = float(np.linalg.norm(omega))
    if angle < 1e-12:
        return np.eye(3)
    k = omega / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


def _residual(sim: Similarity, source: Surface, target: Surface, s_pts: np.ndarray, t_pts: np.ndarray) -> float:
    """Mean closest-point distance both ways, share of the target's diagonal."""
    fwd = target.closest(sim.apply(s_pts)).distance.mean()
    back = source.closest(((t_pts - sim.offset) @ sim.rotation) / sim.scale).distance.mean() * sim.scale
    return float(0.5 * (fwd + back) / max(target.diagonal, TINY))


def _refine(start: Similarity, source: Surface, target: Surface, s_pts: np.ndarray, t_pts: np.ndarray,
            steps: int = REFINE_STEPS) -> Similarity:
    """Point-to-plane steps in both directions (source samples onto the target with its
    normals, target samples onto the moved source with the source's), linearised in a small
    turn, scale and move about the target's centre, which converge where point-to-point
    steps slide slowly along a smooth surface."""
    r, s, t = start.rotation, start.scale, start.offset
    centre = t_pts.mean(axis=0)
    for _ in range(steps):
        moved = s * s_pts @ r.T + t
        fwd = target.closest(moved)
        back = source.closest(((t_pts - t) @ r) / s)
        p = np.concatenate([moved, s * back.point @ r.T + t]) - centre  # moved source points
        q = np.concatenate([fwd.point, t_pts]) - centre  # what they should reach
        n = np.concatenate([target.normals[fwd.tri], source.normals[back.tri] @ r.T])
        # (p + w x p + sigma p + tau - q) . n = 0 for (w, sigma, tau)
        a = np.concatenate([np.cross(p, n), (p * n).sum(axis=1, keepdims=True), n], axis=1)
        b = ((q - p) * n).sum(axis=1)
        # damped (Levenberg-Marquardt): a turn the surfaces do not constrain (a chess piece about
        # its axis, a ball) stays where it is instead of drifting with the closest points' noise
        damp = DAMPING * float((a * a).sum()) / a.shape[1]
        step = np.linalg.solve(a.T @ a + damp * np.eye(a.shape[1]), a.T @ b)
        turn, grow = _rotation(step[:3]), float(np.clip(1.0 + step[3], 0.5, 2.0))  # a step never flips
        # x -> grow * turn (moved(x) - centre) + centre + tau
        r = turn @ r
        s = grow * s
        t = grow * (turn @ (t - centre)) + centre + step[4:]
        if np.abs(step).max() < 1e-6:
            break
    found = Similarity(r, s, t, start.method)
    return dataclasses.replace(found, residual=_residual(found, source, target, s_pts, t_pts))


def automatic(source: Surface, target: Surface) -> Similarity:
    """The best of the candidate rotations, each refined."""
    s_pts, t_pts = _draw(source, REFINE_SAMPLES, 1), _draw(target, REFINE_SAMPLES, 2)
    cs, ct = source.centroid(), target.centroid()
    scale = float(np.sqrt(target.area / source.area)) if source.area > 0 and target.area > 0 else 1.0
    es = _axes(*source.samples(REFINE_SAMPLES))
    et = _axes(*target.samples(REFINE_SAMPLES))
    rotations = [np.eye(3)]
    for signs in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)):
        for flip in (1.0, -1.0):  # es and et's own handedness: keep the product proper
            r = et @ np.diag(signs) @ np.diag([1.0, 1.0, flip]) @ es.T
            if np.linalg.det(r) > 0:
                rotations.append(r)
    # a few steps for every candidate, then the two best to the end
    found = [_refine(Similarity(r, scale, ct - scale * (r @ cs), "automatic"), source, target, s_pts, t_pts,
                     COARSE_STEPS) for r in rotations]
    coarse = list(found)
    order = sorted(range(len(found)), key=lambda k: found[k].residual)[:2]
    found = {k: _refine(found[k], source, target, s_pts, t_pts) for k in sorted(set(order) | {0})}
    best = min(found.values(), key=lambda f: f.residual)
    if found[0].residual <= best.residual * (1.0 + TIE_SHARE):  # as good unturned: keep the inputs' own pose
        best = found[0]
    coarse = [f for k, f in enumerate(coarse) if k not in found] + [f for f in found.values() if f is not best]
    rivals = tuple((f.rotation, f.residual) for f in coarse if f is not best)
    return Similarity(best.rotation, best.scale, best.offset, "automatic", best.residual, len(rotations), rivals)


def ambiguity(sim: Similarity, source: Surface) -> tuple[float, float, float] | None:
    """A rival rotation the surfaces cannot tell from the chosen one: its residual within
    ``AMBIGUOUS`` of the best, though it puts the source materially elsewhere (the source turned
    by the difference lies farther than ``SELF_APART`` of its diagonal from itself, mean): a cow
    facing a fish's tail fits about as well as facing its head. (the rival's residual, the turn
    between them in degrees, the source's distance from itself under that turn), or None. A
    turn the source is symmetric under (a chess piece about its axis) is no rival."""
    if not sim.rivals:
        return None
    pts = _draw(source, REFINE_SAMPLES, 1)
    centre = source.centroid()
    worst = None
    for rotation, residual in sim.rivals:
        if residual > sim.residual * (1.0 + AMBIGUOUS):
            continue
        turn = sim.rotation.T @ rotation  # the rival as a turn of the source
        apart = float(source.closest((pts - centre) @ turn.T + centre).distance.mean() / max(source.diagonal, TINY))
        if apart > SELF_APART and (worst is None or apart > worst[2]):
            angle = float(np.degrees(np.arccos(np.clip((np.trace(turn) - 1.0) / 2.0, -1.0, 1.0))))
            worst = (residual, angle, apart)
    return worst


def from_start(start: Similarity, source: Surface, target: Surface, steps: int = PART_REFINE_STEPS) -> Similarity:
    """``start`` refined (``_refine``): for a part of a whole asset, from the alignment of the
    wholes, which already says how the part is turned (a wheel's candidate turns are alike)."""
    s_pts, t_pts = _draw(source, REFINE_SAMPLES, 1), _draw(target, REFINE_SAMPLES, 2)
    found = _refine(start, source, target, s_pts, t_pts, steps)
    return Similarity(found.rotation, found.scale, found.offset, "from the whole's alignment", found.residual, 1)


def from_landmarks(source_points: np.ndarray, target_points: np.ndarray, source: Surface,
                   target: Surface) -> Similarity:
    """Procrustes with scale on three or more landmarks that span a plane."""
    r, s, t = umeyama(source_points, target_points)
    s_pts, t_pts = _draw(source, REFINE_SAMPLES, 1), _draw(target, REFINE_SAMPLES, 2)
    found = Similarity(r, s, t, "landmarks")
    return dataclasses.replace(found, residual=_residual(found, source, target, s_pts, t_pts))


def spans_plane(points: np.ndarray, diagonal: float) -> bool:
    """Three or more points not all on one line (to a thousandth of the diagonal)."""
    if len(points) < 3:
        return False
    d = points - points.mean(axis=0)
    sv = np.linalg.svd(d, compute_uv=False)
    return bool(sv[1] > 1e-3 * max(diagonal, TINY))
