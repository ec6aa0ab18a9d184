// The small formulas the raster, the seams and the normals share (_kernels/geometry.py's).
#pragma once

#include "common.hpp"

namespace usdmorph {

// Barycentric coordinates of (x, y) in a triangle, inv = 1 / twice its signed area (thesis eq. 3.10).
inline void barycentric(double x, double y, double x0, double y0, double x1, double y1, double x2, double y2, double inv,
                        double& l0, double& l1, double& l2) {
    l0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) * inv;
    l1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) * inv;
    l2 = 1.0 - l0 - l1;
}

// (ok, l0, l1, l2) of (x, y) in triangle k of tri_px (t, 3, 2); false (and zeros) for a
// triangle of less than PIXEL_AREA.
inline bool barycentric_in(double x, double y, const View<double, 3>& tri_px, std::int64_t k, double pixel_area,
                           double& l0, double& l1, double& l2) {
    const double x0 = tri_px(k, 0, 0), y0 = tri_px(k, 0, 1);
    const double x1 = tri_px(k, 1, 0), y1 = tri_px(k, 1, 1);
    const double x2 = tri_px(k, 2, 0), y2 = tri_px(k, 2, 1);
    const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if (std::fabs(area) < pixel_area) {
        l0 = l1 = l2 = 0.0;
        return false;
    }
    barycentric(x, y, x0, y0, x1, y1, x2, y2, 1.0 / area, l0, l1, l2);
    return true;
}

// (squared distance, u): the point a + u (b - a), u in [0, 1], of segment ab closest to p.
inline double closest_on_segment(double px, double py, double ax, double ay, double bx, double by, double& u) {
    const double dx = bx - ax;
    const double dy = by - ay;
    const double den = dx * dx + dy * dy;
    u = 0.0;
    if (den > 0.0) {
        u = ((px - ax) * dx + (py - ay) * dy) / den;
        u = py_min(py_max(u, 0.0), 1.0);
    }
    const double cx = ax + u * dx;
    const double cy = ay + u * dy;
    return (px - cx) * (px - cx) + (py - cy) * (py - cy);
}

}  // namespace usdmorph
