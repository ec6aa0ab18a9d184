// usdmorph._kernels._native: the room's loops bound for Python (pybind11).
//
// Every argument is checked here (dtype, rank, writability of outputs) and viewed without a
// copy: an output of the wrong dtype is a TypeError, never a silent copy that would leave the
// caller's array unwritten. The loops run with the GIL released; a parallel loop's calling
// thread, when it is Python's main thread, asks Python every 20 ms or so whether a signal came
// (PyErr_CheckSignals: SIGINT's KeyboardInterrupt, SIGTERM's handler), and a loop stopped that
// way raises what the handler raised as soon as its threads have finished their item.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "kernels.hpp"

namespace py = pybind11;
using namespace usdmorph;

namespace {

template <typename T, int N>
View<T, N> view(const py::array& a, const char* name, bool writable) {
    if (a.ndim() != N)
        throw py::type_error(std::string(name) + ": expected " + std::to_string(N) + " dimensions, got " + std::to_string(a.ndim()));
    if (a.dtype().kind() != py::dtype::of<T>().kind() || a.itemsize() != static_cast<py::ssize_t>(sizeof(T)))
        throw py::type_error(std::string(name) + ": wrong dtype " + std::string(py::str(a.dtype())));
    if (writable && !a.writeable()) throw py::value_error(std::string(name) + ": the output is read-only");
    if (!(a.flags() & py::array::c_style)) throw py::type_error(std::string(name) + ": the array must be C-contiguous");
    View<T, N> v;
    v.data = static_cast<T*>(const_cast<void*>(a.data()));
    for (int d = 0; d < N; ++d) v.shape[d] = a.shape(d);
    return v;
}

template <typename T, int N>
View<T, N> in(const py::array& a, const char* name) { return view<T, N>(a, name, false); }
template <typename T, int N>
View<T, N> out(const py::array& a, const char* name) { return view<T, N>(a, name, true); }

bool on_main_thread() {
    // imported on each call (a dictionary lookup once loaded): a static py::object would be
    // released after the interpreter is gone, at the process's exit
    py::module_ threading = py::module_::import("threading");
    return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

Parallel parallel(int threads) {
    Parallel par;
    par.threads = std::max(1, threads);
    if (on_main_thread())
        par.interrupted = [] {
            py::gil_scoped_acquire gil;
            return PyErr_CheckSignals() != 0;
        };
    return par;
}

// Runs a parallel kernel without the GIL; raises what a signal handler raised if it stopped.
template <typename F>
void released(int threads, F&& kernel) {
    Parallel par = parallel(threads);
    bool finished;
    {
        py::gil_scoped_release nogil;
        finished = kernel(par);
    }
    if (!finished) throw py::error_already_set();
}

template <typename F>
auto released_serial(F&& kernel) {
    py::gil_scoped_release nogil;
    return kernel();
}

}  // namespace

PYBIND11_MODULE(_native, m) {
    m.doc() = "usdmorph's compiled kernels (see usdmorph/_kernels/__init__.py); called only through their faces.";

    m.def("sweep", [](int threads, int mode, py::array tri_px, std::int64_t height, std::int64_t width, double pad, double radius,
                      py::array inside, py::array tri_id, py::array bary, py::array dist2, py::array count, double edge_slack,
                      double pixel_area, double strictly_inside) {
        auto a = in<double, 3>(tri_px, "tri_px");
        auto b = in<bool, 2>(inside, "inside");
        auto c = out<std::int32_t, 2>(tri_id, "tri_id");
        auto d = out<float, 3>(bary, "bary");
        auto e = out<float, 2>(dist2, "dist2");
        auto f = out<std::int32_t, 2>(count, "count");
        released(threads, [&](const Parallel& par) {
            return sweep(par, mode, a, height, width, pad, radius, b, c, d, e, f, edge_slack, pixel_area, strictly_inside);
        });
    });

    m.def("sample", [](int threads, py::array tri_id, py::array inside, py::array bary, py::array src_tri_st, py::array jac,
                       py::array subs, py::array texture, std::int64_t wrap_s, std::int64_t wrap_t, std::int64_t kind,
                       std::int64_t radius, py::array out_, double lo, double lanczos_centre) {
        auto a = in<std::int32_t, 2>(tri_id, "tri_id");
        auto b = in<bool, 2>(inside, "inside");
        auto c = in<float, 3>(bary, "bary");
        auto d = in<double, 3>(src_tri_st, "src_tri_st");
        auto e = in<double, 3>(jac, "jac");
        auto f = in<std::int32_t, 1>(subs, "subs");
        auto g = in<float, 3>(texture, "texture");
        auto o = out<float, 3>(out_, "out");
        released(threads, [&](const Parallel& par) {
            return sample(par, a, b, c, d, e, f, g, wrap_s, wrap_t, kind, radius, o, lo, lanczos_centre);
        });
    });

    m.def("jacobians", [](int threads, py::array shared_tri_st, py::array input_tri_st, double out_w, double out_h, double in_w,
                          double in_h, std::int64_t limit, double slack, py::array jac, py::array subs, double singular) {
        auto a = in<double, 3>(shared_tri_st, "shared_tri_st");
        auto b = in<double, 3>(input_tri_st, "input_tri_st");
        auto c = out<double, 3>(jac, "jac");
        auto d = out<std::int32_t, 1>(subs, "subs");
        released(threads, [&](const Parallel& par) {
            return jacobians(par, a, b, out_w, out_h, in_w, in_h, limit, slack, c, d, singular);
        });
    });

    m.def("nearest_known", [](int threads, py::array known, py::array off) {
        auto a = in<bool, 2>(known, "known");
        auto b = out<std::int32_t, 3>(off, "off");
        released(threads, [&](const Parallel& par) { return nearest_known(par, a, b); });
    });

    m.def("dilate", [](int threads, py::array img, py::array off) {
        auto a = out<float, 3>(img, "img");
        auto b = in<std::int32_t, 3>(off, "off");
        released(threads, [&](const Parallel& par) { return dilate(par, a, b); });
    });

    m.def("cross_fade", [](int threads, py::array a_, py::array b_, double w, py::array o_) {
        auto a = in<float, 3>(a_, "a");
        auto b = in<float, 3>(b_, "b");
        auto o = out<float, 3>(o_, "out");
        released(threads, [&](const Parallel& par) { return cross_fade(par, a, b, w, o); });
    });

    m.def("to_half", [](int threads, py::array bits, py::array o_, bool clamp) {
        auto a = in<std::uint32_t, 3>(bits, "bits");
        auto o = out<std::uint16_t, 3>(o_, "out");
        released(threads, [&](const Parallel& par) { return to_half(par, a, o, clamp); });
    });

    m.def("blend_to_half", [](int threads, py::array a_, py::array b_, double weight, py::array o_) {
        auto a = in<float, 3>(a_, "a");
        auto b = in<float, 3>(b_, "b");
        auto o = out<std::uint16_t, 3>(o_, "out");
        released(threads, [&](const Parallel& par) { return blend_to_half(par, a, b, weight, o); });
    });

    m.def("reframe", [](int threads, py::array img, py::array tri_id, py::array offsets, bool has_offsets, py::array u,
                        double zero_length) {
        auto a = out<float, 3>(img, "img");
        auto b = in<std::int32_t, 2>(tri_id, "tri_id");
        auto c = in<std::int32_t, 3>(offsets, "offsets");
        auto d = in<double, 3>(u, "u");
        released(threads, [&](const Parallel& par) { return reframe(par, a, b, c, has_offsets, d, zero_length); });
    });

    m.def("normalise", [](int threads, py::array img, double zero_length) {
        auto a = out<float, 3>(img, "img");
        released(threads, [&](const Parallel& par) { return normalise(par, a, zero_length); });
    });

    m.def("continue_across", [](py::array tri_px, py::array tri_a, py::array tri_b, py::array a_, py::array b_, py::array chart,
                                py::array inside, py::array tri_id, py::array bary, double reach, py::array best,
                                double pixel_area, double seam_edge_length2, double seam_slack) {
        auto p = in<double, 3>(tri_px, "tri_px");
        auto ta = in<std::int64_t, 1>(tri_a, "tri_a");
        auto tb = in<std::int64_t, 1>(tri_b, "tri_b");
        auto la = in<std::int64_t, 2>(a_, "a");
        auto lb = in<std::int64_t, 2>(b_, "b");
        auto ch = in<std::int64_t, 1>(chart, "chart");
        auto ins = in<bool, 2>(inside, "inside");
        auto id = out<std::int32_t, 2>(tri_id, "tri_id");
        auto ba = out<float, 3>(bary, "bary");
        auto be = out<double, 2>(best, "best");
        released(1, [&](const Parallel& par) {
            return continue_across(par, p, ta, tb, la, lb, ch, ins, id, ba, reach, be, pixel_area, seam_edge_length2, seam_slack);
        });
    });

    m.def("walk_branches", [](py::array order, py::array parent, py::array rotvec, py::array axis, py::array o_) {
        auto a = in<std::int64_t, 1>(order, "order");
        auto b = in<std::int64_t, 1>(parent, "parent");
        auto c = in<double, 2>(rotvec, "rotvec");
        auto d = in<double, 2>(axis, "axis");
        auto o = out<double, 2>(o_, "out");
        released_serial([&] { walk_branches(a, b, c, d, o); return 0; });
    });

    m.def("scatter_lerped_edges", [](py::array jac, py::array edges, py::array len0, py::array len1, double t, py::array tail,
                                     py::array head, py::array weight, py::array o_, double length_floor, double plane_floor) {
        auto a = in<double, 3>(jac, "jac");
        auto b = in<double, 3>(edges, "edges");
        auto c = in<double, 2>(len0, "len0");
        auto d = in<double, 2>(len1, "len1");
        auto e = in<std::int64_t, 1>(tail, "tail");
        auto f = in<std::int64_t, 1>(head, "head");
        auto g = in<double, 1>(weight, "weight");
        auto o = out<double, 2>(o_, "out");
        released_serial([&] { scatter_lerped_edges(a, b, c, d, t, e, f, g, o, length_floor, plane_floor); return 0; });
    });

    m.def("face_jacobians", [](int threads, py::array rotvec, py::array axes, py::array log_sigma, double t, py::array o_,
                               double turn_floor) {
        auto a = in<double, 2>(rotvec, "rotvec");
        auto b = in<double, 3>(axes, "axes");
        auto c = in<double, 2>(log_sigma, "log_sigma");
        auto o = out<double, 3>(o_, "out");
        released(threads, [&](const Parallel& par) { return face_jacobians(par, a, b, c, t, o, turn_floor); });
    });

    m.def("crossings", [](py::array values, py::array edges, py::array chart, py::array order, py::array o_, py::array crossed) {
        auto a = in<double, 2>(values, "values");
        auto b = in<std::int64_t, 2>(edges, "edges");
        auto c = in<std::int64_t, 1>(chart, "chart");
        auto d = in<std::int64_t, 1>(order, "order");
        auto o = out<std::int64_t, 1>(o_, "out");
        auto e = out<bool, 1>(crossed, "crossed");
        released_serial([&] { crossings(a, b, c, d, o, e); return 0; });
    });

    m.def("breadth_first", [](py::array indptr, py::array indices, py::array seeds, py::array use, py::array order,
                              py::array parent) {
        auto a = in<std::int64_t, 1>(indptr, "indptr");
        auto b = in<std::int64_t, 1>(indices, "indices");
        auto c = in<std::int64_t, 1>(seeds, "seeds");
        auto d = in<bool, 1>(use, "use");
        auto e = out<std::int64_t, 1>(order, "order");
        auto f = out<std::int64_t, 1>(parent, "parent");
        return released_serial([&] { return breadth_first(a, b, c, d, e, f); });
    });

    m.def("unwrap_along", [](py::array gamma, py::array order, py::array parent, py::array o_) {
        auto a = in<double, 1>(gamma, "gamma");
        auto b = in<std::int64_t, 1>(order, "order");
        auto c = in<std::int64_t, 1>(parent, "parent");
        auto o = out<double, 1>(o_, "out");
        released_serial([&] { unwrap_along(a, b, c, o); return 0; });
    });

    m.def("signed_areas", [](py::array t, py::array o_) {
        auto a = in<double, 3>(t, "t");
        auto o = out<double, 1>(o_, "out");
        released_serial([&] { signed_areas(a, o); return 0; });
    });

    m.def("degenerate", [](py::array t, double k_area, double k_noise, py::array o_) {
        auto a = in<double, 3>(t, "t");
        auto o = out<bool, 1>(o_, "out");
        released_serial([&] { degenerate(a, k_area, k_noise, o); return 0; });
    });

    m.def("weld", [](py::array points, py::array st, py::array values, py::array corner_index) {
        auto a = in<std::int64_t, 1>(points, "points");
        auto b = in<double, 2>(st, "st");
        auto c = out<double, 2>(values, "values");
        auto d = out<std::int64_t, 1>(corner_index, "corner_index");
        return released_serial([&] { return weld(a, b, c, d); });
    });

    m.def("build_tree", [](py::array tri, std::int64_t leaf, py::array lo, py::array hi, py::array child, py::array order) {
        auto a = in<double, 3>(tri, "tri");
        auto b = out<double, 2>(lo, "lo");
        auto c = out<double, 2>(hi, "hi");
        auto d = out<std::int64_t, 2>(child, "child");
        auto e = out<std::int64_t, 1>(order, "order");
        return released_serial([&] { return build_tree(a, leaf, b, c, d, e); });
    });

    m.def("closest_points", [](int threads, py::array tri, py::array lo, py::array hi, py::array child, py::array order,
                               py::array queries, py::array dist2, py::array out_tri, py::array bary) {
        auto a = in<double, 3>(tri, "tri");
        auto b = in<double, 2>(lo, "lo");
        auto c = in<double, 2>(hi, "hi");
        auto d = in<std::int64_t, 2>(child, "child");
        auto e = in<std::int64_t, 1>(order, "order");
        auto f = in<double, 2>(queries, "queries");
        auto o1 = out<double, 1>(dist2, "dist2");
        auto o2 = out<std::int64_t, 1>(out_tri, "tri");
        auto o3 = out<double, 2>(bary, "bary");
        released(threads, [&](const Parallel& par) {
            return closest_points(par, a, b, c, d, e, f, o1, o2, o3);
        });
    });
}
