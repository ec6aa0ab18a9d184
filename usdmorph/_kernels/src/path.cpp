// The shape path's per-face loops: rotation branches walked over the faces, each face's
// J(t) = R(t) S(t), and the lerped edges scattered into the solve's right-hand side
// (_kernels/path.py).
#include "kernels.hpp"

namespace usdmorph {

static const double PI = 3.141592653589793;

void walk_branches(const View<std::int64_t, 1>& order, const View<std::int64_t, 1>& parent, const View<double, 2>& rotvec,
                   const View<double, 2>& axis, const View<double, 2>& out) {
    const std::int64_t n = order.size(0);
    for (std::int64_t m = 0; m < n; ++m) {
        const std::int64_t f = order(m), p = parent(order(m));
        if (p < 0) continue;  // a root keeps its own branch
        double best = 0.0, best_d = std::numeric_limits<double>::infinity();
        for (std::int64_t k = -2; k < 3; ++k) {
            const double shift = 2.0 * PI * static_cast<double>(k);
            double d = 0.0;
            for (int i = 0; i < 3; ++i) {
                const double diff = rotvec(f, i) + shift * axis(f, i) - out(p, i);
                d += diff * diff;
            }
            if (d < best_d) {
                best = shift;
                best_d = d;
            }
        }
        for (int i = 0; i < 3; ++i) out(f, i) = rotvec(f, i) + best * axis(f, i);
    }
}

void scatter_lerped_edges(const View<double, 3>& jac, const View<double, 3>& edges, const View<double, 2>& len0,
                          const View<double, 2>& len1, double t, const View<std::int64_t, 1>& tail,
                          const View<std::int64_t, 1>& head, const View<double, 1>& weight, const View<double, 2>& out,
                          double length_floor, double plane_floor) {
    double v[3][3];
    double px[3] = {0, 0, 0}, py[3] = {0, 0, 0}, qx[3] = {0, 0, 0}, qy[3] = {0, 0, 0};
    const std::int64_t faces = jac.size(0);
    for (std::int64_t f = 0; f < faces; ++f) {
        for (int k = 0; k < 3; ++k)
            for (int i = 0; i < 3; ++i)
                v[k][i] = jac(f, i, 0) * edges(f, k, 0) + jac(f, i, 1) * edges(f, k, 1) + jac(f, i, 2) * edges(f, k, 2);
        const double a = (1.0 - t) * len0(f, 0) + t * len1(f, 0);
        const double b = (1.0 - t) * len0(f, 1) + t * len1(f, 1);
        const double c = (1.0 - t) * len0(f, 2) + t * len1(f, 2);
        const double q1 = std::sqrt(v[0][0] * v[0][0] + v[0][1] * v[0][1] + v[0][2] * v[0][2]);
        const double s0 = v[0][0] + v[1][0], s1 = v[0][1] + v[1][1], s2 = v[0][2] + v[1][2];
        const double nx = v[0][1] * s2 - v[0][2] * s1;
        const double ny = v[0][2] * s0 - v[0][0] * s2;
        const double nz = v[0][0] * s1 - v[0][1] * s0;
        const double nn = std::sqrt(nx * nx + ny * ny + nz * nz);
        if (a > length_floor && q1 > length_floor && nn > plane_floor * q1 * q1) {
            const double u0 = v[0][0] / q1, u1 = v[0][1] / q1, u2 = v[0][2] / q1;
            const double n0 = nx / nn, n1 = ny / nn, n2 = nz / nn;
            const double w0 = n1 * u2 - n2 * u1, w1 = n2 * u0 - n0 * u2, w2 = n0 * u1 - n1 * u0;
            qx[1] = q1;
            qy[1] = 0.0;
            qx[2] = s0 * u0 + s1 * u1 + s2 * u2;
            qy[2] = s0 * w0 + s1 * w1 + s2 * w2;
            const double x2 = (a * a + c * c - b * b) / (2.0 * a);
            px[1] = a;
            py[1] = 0.0;
            px[2] = x2;
            py[2] = std::sqrt(py_max(c * c - x2 * x2, 0.0));
            const double mpx = (px[1] + px[2]) / 3.0, mpy = (py[1] + py[2]) / 3.0;
            const double mqx = (qx[1] + qx[2]) / 3.0, mqy = (qy[1] + qy[2]) / 3.0;
            double cross = 0.0, dot = 0.0;
            for (int k = 0; k < 3; ++k) {
                cross += (px[k] - mpx) * (qy[k] - mqy) - (py[k] - mpy) * (qx[k] - mqx);
                dot += (px[k] - mpx) * (qx[k] - mqx) + (py[k] - mpy) * (qy[k] - mqy);
            }
            const double ang = std::atan2(cross, dot);
            const double cs = std::cos(ang), sn = std::sin(ang);
            for (int k = 0; k < 3; ++k) {
                const int k1 = (k + 1) % 3;
                const double ex = px[k1] - px[k], ey = py[k1] - py[k];
                const double dx = cs * ex - sn * ey, dy = sn * ex + cs * ey;
                v[k][0] = dx * u0 + dy * w0;
                v[k][1] = dx * u1 + dy * w1;
                v[k][2] = dx * u2 + dy * w2;
            }
        }
        for (int k = 0; k < 3; ++k) {
            const std::int64_t m = 3 * f + k;
            for (int i = 0; i < 3; ++i) {
                out(head(m), i) += weight(m) * v[k][i];
                out(tail(m), i) -= weight(m) * v[k][i];
            }
        }
    }
}

bool face_jacobians(const Parallel& par, const View<double, 2>& rotvec, const View<double, 3>& axes,
                    const View<double, 2>& log_sigma, double t, const View<double, 3>& out, double turn_floor) {
    return par.for_each(rotvec.size(0), [&](std::int64_t f) {
        const double x = t * rotvec(f, 0), y = t * rotvec(f, 1), z = t * rotvec(f, 2);
        const double angle = std::sqrt(x * x + y * y + z * z);
        double kx, ky, kz, c, sn;
        if (angle > turn_floor) {
            kx = x / angle;
            ky = y / angle;
            kz = z / angle;
            c = std::cos(angle);
            sn = std::sin(angle);
        } else {
            kx = ky = kz = 0.0;
            c = 1.0;
            sn = 0.0;
        }
        const double oc = 1.0 - c;
        const double r00 = c + kx * kx * oc, r01 = kx * ky * oc - kz * sn, r02 = kx * kz * oc + ky * sn;
        const double r10 = ky * kx * oc + kz * sn, r11 = c + ky * ky * oc, r12 = ky * kz * oc - kx * sn;
        const double r20 = kz * kx * oc - ky * sn, r21 = kz * ky * oc + kx * sn, r22 = c + kz * kz * oc;
        const double e0 = std::exp(t * log_sigma(f, 0)), e1 = std::exp(t * log_sigma(f, 1)), e2 = std::exp(t * log_sigma(f, 2));
        for (int j = 0; j < 3; ++j) {
            const double s0 = e0 * axes(f, 0, 0) * axes(f, j, 0) + e1 * axes(f, 0, 1) * axes(f, j, 1) + e2 * axes(f, 0, 2) * axes(f, j, 2);
            const double s1 = e0 * axes(f, 1, 0) * axes(f, j, 0) + e1 * axes(f, 1, 1) * axes(f, j, 1) + e2 * axes(f, 1, 2) * axes(f, j, 2);
            const double s2 = e0 * axes(f, 2, 0) * axes(f, j, 0) + e1 * axes(f, 2, 1) * axes(f, j, 1) + e2 * axes(f, 2, 2) * axes(f, j, 2);
            out(f, 0, j) = r00 * s0 + r01 * s1 + r02 * s2;
            out(f, 1, j) = r10 * s0 + r11 * s1 + r12 * s2;
            out(f, 2, j) = r20 * s0 + r21 * s1 + r22 * s2;
        }
    });
}

}  // namespace usdmorph
