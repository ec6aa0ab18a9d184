// Every kernel of the room, as module.cpp binds them. Those that take a Parallel run over its
// threads and return false when it was interrupted (a signal to the calling thread).
#pragma once

#include "common.hpp"
#include "geometry.hpp"

namespace usdmorph {

// raster.cpp
bool sweep(const Parallel& par, int mode, const View<double, 3>& tri_px, std::int64_t height, std::int64_t width, double pad,
           double radius, const View<bool, 2>& inside, const View<std::int32_t, 2>& tri_id, const View<float, 3>& bary,
           const View<float, 2>& dist2, const View<std::int32_t, 2>& count, double edge_slack, double pixel_area,
           double strictly_inside);

// sampling.cpp
bool sample(const Parallel& par, const View<std::int32_t, 2>& tri_id, const View<bool, 2>& inside, const View<float, 3>& bary,
            const View<double, 3>& src_tri_st, const View<double, 3>& jac, const View<std::int32_t, 1>& subs,
            const View<float, 3>& texture, std::int64_t wrap_s, std::int64_t wrap_t, std::int64_t kind, std::int64_t radius,
            const View<float, 3>& out, double lo, double lanczos_centre);
bool jacobians(const Parallel& par, const View<double, 3>& shared_tri_st, const View<double, 3>& input_tri_st, double out_w,
               double out_h, double in_w, double in_h, std::int64_t limit, double slack, const View<double, 3>& jac,
               const View<std::int32_t, 1>& subs, double singular_jacobian);

// gutter.cpp
bool nearest_known(const Parallel& par, const View<bool, 2>& known, const View<std::int32_t, 3>& off);
bool dilate(const Parallel& par, const View<float, 3>& img, const View<std::int32_t, 3>& off);

// pixels.cpp
bool cross_fade(const Parallel& par, const View<float, 3>& a, const View<float, 3>& b, double w, const View<float, 3>& out);
bool to_half(const Parallel& par, const View<std::uint32_t, 3>& bits, const View<std::uint16_t, 3>& out, bool clamp);
bool blend_to_half(const Parallel& par, const View<float, 3>& a, const View<float, 3>& b, double weight,
                   const View<std::uint16_t, 3>& out);
bool reframe(const Parallel& par, const View<float, 3>& img, const View<std::int32_t, 2>& tri_id,
             const View<std::int32_t, 3>& offsets, bool has_offsets, const View<double, 3>& u, double zero_length);
bool normalise(const Parallel& par, const View<float, 3>& img, double zero_length);

// seams.cpp
bool continue_across(const Parallel& par, const View<double, 3>& tri_px, const View<std::int64_t, 1>& tri_a,
                     const View<std::int64_t, 1>& tri_b, const View<std::int64_t, 2>& a, const View<std::int64_t, 2>& b,
                     const View<std::int64_t, 1>& chart, const View<bool, 2>& inside, const View<std::int32_t, 2>& tri_id,
                     const View<float, 3>& bary, double reach, const View<double, 2>& best, double pixel_area,
                     double seam_edge_length2, double seam_slack);

// path.cpp
void walk_branches(const View<std::int64_t, 1>& order, const View<std::int64_t, 1>& parent, const View<double, 2>& rotvec,
                   const View<double, 2>& axis, const View<double, 2>& out);
void scatter_lerped_edges(const View<double, 3>& jac, const View<double, 3>& edges, const View<double, 2>& len0,
                          const View<double, 2>& len1, double t, const View<std::int64_t, 1>& tail,
                          const View<std::int64_t, 1>& head, const View<double, 1>& weight, const View<double, 2>& out,
                          double length_floor, double plane_floor);
bool face_jacobians(const Parallel& par, const View<double, 2>& rotvec, const View<double, 3>& axes,
                    const View<double, 2>& log_sigma, double t, const View<double, 3>& out, double turn_floor);

// charts.cpp
void crossings(const View<double, 2>& values, const View<std::int64_t, 2>& edges, const View<std::int64_t, 1>& chart,
               const View<std::int64_t, 1>& order, const View<std::int64_t, 1>& out, const View<bool, 1>& crossed);
std::int64_t breadth_first(const View<std::int64_t, 1>& indptr, const View<std::int64_t, 1>& indices,
                           const View<std::int64_t, 1>& seeds, const View<bool, 1>& use, const View<std::int64_t, 1>& order,
                           const View<std::int64_t, 1>& parent);
void unwrap_along(const View<double, 1>& gamma, const View<std::int64_t, 1>& order, const View<std::int64_t, 1>& parent,
                  const View<double, 1>& out);

// triangles.cpp
void signed_areas(const View<double, 3>& t, const View<double, 1>& out);
void degenerate(const View<double, 3>& t, double k_area, double k_noise, const View<bool, 1>& out);
std::int64_t weld(const View<std::int64_t, 1>& points, const View<double, 2>& st, const View<double, 2>& values,
                  const View<std::int64_t, 1>& corner_index);

// closest.cpp
std::int64_t build_tree(const View<double, 3>& tri, std::int64_t leaf, const View<double, 2>& lo, const View<double, 2>& hi,
                        const View<std::int64_t, 2>& child, const View<std::int64_t, 1>& order);
bool closest_points(const Parallel& par, const View<double, 3>& tri, const View<double, 2>& lo, const View<double, 2>& hi,
                    const View<std::int64_t, 2>& child, const View<std::int64_t, 1>& order, const View<double, 2>& queries,
                    const View<double, 1>& dist2, const View<std::int64_t, 1>& out_tri, const View<double, 2>& bary);

}  // namespace usdmorph
