"""The shape path's per-face loops: rotation branches walked over the faces, each face's
J(t) = R(t) S(t), and the lerped edges scattered into the solve's right-hand side
(``shape/path.py`` is their face; points (n, 3) float64, faces (t, 3) point indices)."""

from __future__ import annotations

import numpy as np

from ..tolerances import PATH_LENGTH_FLOOR, PATH_PLANE_FLOOR, PATH_TURN_FLOOR
from ._jit import kernel, parallel, prange


@kernel
def walk_branches(order, parent, rotvec, axis, out):
    """In breadth-first order (``charts.breadth_first``: each face after the face it was reached
    from, ``parent``): the branch
    r + 2 pi k r/|r|, k in -2..2, nearest its parent's chosen one."""
    for n in range(len(order)):
        f, p = order[n], parent[order[n]]
        if p < 0:  # a root keeps its own branch
            continue
        best, best_d = 0.0, np.inf
        for k in range(-2, 3):
            shift = 2.0 * np.pi * k
            d = 0.0
            for i in range(3):
                diff = rotvec[f, i] + shift * axis[f, i] - out[p, i]
                d += diff * diff
            if d < best_d:
                best, best_d = shift, d
        for i in range(3):
            out[f, i] = rotvec[f, i] + best * axis[f, i]


@kernel
def scatter_lerped_edges(jac, edges, len0, len1, t, tail, head, weight, out):
    """out[head] += w e and out[tail] -= w e for every face's three edges, where e is the edge
    J e_src given the length on the straight path between the ends' (``len0``, ``len1`` (t, 3)):
    the triangle of those lengths, turned in the plane of the triangle J e_src to fit it best
    (2D Procrustes about the centroids). A face whose J e_src has no plane (or whose lengths
    vanish) keeps J e_src."""
    v = np.empty((3, 3))
    px, py, qx, qy = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    for f in range(len(jac)):
        for k in range(3):
            for i in range(3):
                v[k, i] = jac[f, i, 0] * edges[f, k, 0] + jac[f, i, 1] * edges[f, k, 1] + jac[f, i, 2] * edges[f, k, 2]
        a = (1.0 - t) * len0[f, 0] + t * len1[f, 0]
        b = (1.0 - t) * len0[f, 1] + t * len1[f, 1]
        c = (1.0 - t) * len0[f, 2] + t * len1[f, 2]
        # the plane of J e_src: u along its first edge, w across it (corners 0, v0, v0 + v1)
        q1 = np.sqrt(v[0, 0] ** 2 + v[0, 1] ** 2 + v[0, 2] ** 2)
        s0, s1, s2 = v[0, 0] + v[1, 0], v[0, 1] + v[1, 1], v[0, 2] + v[1, 2]
        nx = v[0, 1] * s2 - v[0, 2] * s1
        ny = v[0, 2] * s0 - v[0, 0] * s2
        nz = v[0, 0] * s1 - v[0, 1] * s0
        nn = np.sqrt(nx * nx + ny * ny + nz * nz)
        if a > PATH_LENGTH_FLOOR and q1 > PATH_LENGTH_FLOOR and nn > PATH_PLANE_FLOOR * q1 * q1:
            u0, u1, u2 = v[0, 0] / q1, v[0, 1] / q1, v[0, 2] / q1
            n0, n1, n2 = nx / nn, ny / nn, nz / nn
            w0, w1, w2 = n1 * u2 - n2 * u1, n2 * u0 - n0 * u2, n0 * u1 - n1 * u0
            qx[1], qy[1] = q1, 0.0
            qx[2], qy[2] = s0 * u0 + s1 * u1 + s2 * u2, s0 * w0 + s1 * w1 + s2 * w2
            # the triangle of the lengths: corner 1 at (a, 0), |corner 2| = c, |corner 2 - corner 1| = b
            x2 = (a * a + c * c - b * b) / (2.0 * a)
            px[1], py[1] = a, 0.0
            px[2], py[2] = x2, np.sqrt(max(c * c - x2 * x2, 0.0))
            mpx, mpy = (px[1] + px[2]) / 3.0, (py[1] + py[2]) / 3.0
            mqx, mqy = (qx[1] + qx[2]) / 3.0, (qy[1] + qy[2]) / 3.0
            cross, dot = 0.0, 0.0
            for k in range(3):
                cross += (px[k] - mpx) * (qy[k] - mqy) - (py[k] - mpy) * (qx[k] - mqx)
                dot += (px[k] - mpx) * (qx[k] - mqx) + (py[k] - mpy) * (qy[k] - mqy)
            ang = np.arctan2(cross, dot)
            cs, sn = np.cos(ang), np.sin(ang)
            for k in range(3):
                k1 = (k + 1) % 3
                ex, ey = px[k1] - px[k], py[k1] - py[k]
                dx, dy = cs * ex - sn * ey, sn * ex + cs * ey
                v[k, 0] = dx * u0 + dy * w0
                v[k, 1] = dx * u1 + dy * w1
                v[k, 2] = dx * u2 + dy * w2
        for k in range(3):
            m = 3 * f + k
            for i in range(3):
                out[head[m], i] += weight[m] * v[k, i]
                out[tail[m], i] -= weight[m] * v[k, i]


@parallel
def face_jacobians(rotvec, axes, log_sigma, t, out):
    """Per face: R(t) by Rodrigues' formula from t * rotvec, S(t) = V diag(exp(t log sigma)) V^T,
    J = R S; one compiled pass (the frames' hot path)."""
    for f in prange(len(rotvec)):
        x, y, z = t * rotvec[f, 0], t * rotvec[f, 1], t * rotvec[f, 2]
        angle = np.sqrt(x * x + y * y + z * z)
        if angle > PATH_TURN_FLOOR:
            kx, ky, kz = x / angle, y / angle, z / angle
            c, sn = np.cos(angle), np.sin(angle)
        else:
            kx, ky, kz, c, sn = 0.0, 0.0, 0.0, 1.0, 0.0
        oc = 1.0 - c
        r00, r01, r02 = c + kx * kx * oc, kx * ky * oc - kz * sn, kx * kz * oc + ky * sn
        r10, r11, r12 = ky * kx * oc + kz * sn, c + ky * ky * oc, ky * kz * oc - kx * sn
        r20, r21, r22 = kz * kx * oc - ky * sn, kz * ky * oc + kx * sn, c + kz * kz * oc
        e0, e1, e2 = np.exp(t * log_sigma[f, 0]), np.exp(t * log_sigma[f, 1]), np.exp(t * log_sigma[f, 2])
        for j in range(3):
            # column j of S = sum_k e_k v_k v_k[j]
            s0 = e0 * axes[f, 0, 0] * axes[f, j, 0] + e1 * axes[f, 0, 1] * axes[f, j, 1] + e2 * axes[f, 0, 2] * axes[f, j, 2]
            s1 = e0 * axes[f, 1, 0] * axes[f, j, 0] + e1 * axes[f, 1, 1] * axes[f, j, 1] + e2 * axes[f, 1, 2] * axes[f, j, 2]
            s2 = e0 * axes[f, 2, 0] * axes[f, j, 0] + e1 * axes[f, 2, 1] * axes[f, j, 1] + e2 * axes[f, 2, 2] * axes[f, j, 2]
            out[f, 0, j] = r00 * s0 + r01 * s1 + r02 * s2
            out[f, 1, j] = r10 * s0 + r11 * s1 + r12 * s2
            out[f, 2, j] = r20 * s0 + r21 * s1 + r22 * s2
