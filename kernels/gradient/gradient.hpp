// Finite-difference gradients of a scalar field (the Gradient node): per axis central stencils of
// order 2 or 4 inside and one-sided ones of the same order at the edges, every stencil a sum of
// w * (f[a] - f[b]) so constants give exactly 0; sums in double, rounded once. The stencil tables
// are shared with the OpenCL backend (backends/opencl/gradient.cpp), which applies the same weights
// in the same order.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/data_types.hpp"
#include "kernels/common/progress.hpp"

namespace pf::kernels {

// One derivative at one position: sum over terms of w * (f[p + a] - f[p + b]) (offsets in samples).
struct GradientStencil {
    struct Term {
        int a = 0;
        int b = 0;
        double w = 0;
    };
    std::array<Term, 4> terms{};
    int count = 0;
};

// The stencil of every position along an axis of n samples, spacing h; weights include 1/h and sign.
struct GradientAxis {
    std::vector<GradientStencil> at;  // at[p], p in [0, n)
    int reach = 0;            // positions [reach, n - reach) use the interior stencil at[reach]
};

GradientAxis gradient_axis(std::size_t n, double h, int order, double sign);

// grad f (sign +1) or -grad f (sign -1) of `src` on grid g. Runs the slabs in `chunks` parallel
// passes; between passes, on the calling thread, reports the fraction done (progress may throw to
// stop). T is float or double.
template <class T>
std::array<SampleArray<T>, 3> gradient(const SampleArray<T>& src, const Grid3& g, int order, double sign,
                                       std::size_t chunks, const Progress& progress);

// "V" -> "V/m", "" -> "1/m", "C/m^3" -> "C/m^3/m".
std::string gradient_unit(const std::string& unit);

}  // namespace pf::kernels
