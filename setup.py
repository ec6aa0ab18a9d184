"""The compiled kernels (usdmorph/_kernels/src, C++17 bound with pybind11); everything else about
the package is in pyproject.toml.

Built by ``pip install .`` on the installing machine: it needs a C++17 compiler (g++ 8+ or clang
7+; Debian's ``g++`` package) and fetches pybind11, a header-only build requirement, into the
build environment. The flags keep the numerics the kernels were written to: -O3, and no
contraction of a * b + c into an FMA (-ffp-contract=off), so every machine computes the same
bits; -fno-math-errno and -fno-trapping-math change no result (the kernels read neither errno nor
the FP flags) and let sqrt and the comparisons compile inline; no -march (a wheel built on one
node runs on the others; x86-64-v2 and v3 measured no faster).
"""

import os
import shutil

from pybind11.setup_helpers import ParallelCompile, Pybind11Extension, build_ext
from setuptools import setup

SOURCES = ["module.cpp", "raster.cpp", "sampling.cpp", "gutter.cpp", "pixels.cpp", "seams.cpp", "path.cpp", "charts.cpp",
           "triangles.cpp", "closest.cpp"]


class BuildKernels(build_ext):
    """build_ext that says plainly what is missing when there is no C++ compiler."""

    def build_extensions(self):
        compiler = getattr(self.compiler, "compiler_cxx", None) or getattr(self.compiler, "compiler_so", None) or []
        if compiler and shutil.which(compiler[0]) is None:
            raise SystemExit(f"usdmorph: error: building usdmorph's compiled kernels needs a C++17 compiler, and "
                             f"'{compiler[0]}' is not on PATH; install one (Debian/Ubuntu: apt-get install g++; "
                             "Fedora: dnf install gcc-c++; macOS: xcode-select --install) and run pip install again.")
        super().build_extensions()


ParallelCompile("USDMORPH_BUILD_JOBS", default=os.cpu_count() or 1).install()

setup(
    ext_modules=[Pybind11Extension(
        "usdmorph._kernels._native",
        [os.path.join("usdmorph", "_kernels", "src", name) for name in SOURCES],
        cxx_std=17,
        extra_compile_args=["-O3", "-ffp-contract=off", "-fno-math-errno", "-fno-trapping-math"],
        depends=[os.path.join("usdmorph", "_kernels", "src", name) for name in ("common.hpp", "geometry.hpp", "kernels.hpp")],
    )],
    cmdclass={"build_ext": BuildKernels},
)
