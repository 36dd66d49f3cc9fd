// Electric potential of a charge density on a grid: V(r) = k * integral rho(r') / |r - r'| dV',
// k = 1 / (4 pi eps0). The kernels behind PotentialFromDensity, callable directly (benchmark).
// Free space (Hockney): the Green's function sampled on a grid padded per axis to an even
// 7-smooth size >= 2N - 1, linear convolution by pruned 1D FFT passes (see poisson.cpp).
// Periodic: spectral solve -|k|^2 V = -rho / eps0, k = 0 mode set to zero (a neutralising
// uniform background). Dirichlet: V = 0 one spacing outside the grid on every face, sine
// transforms (RODFT00), -|k|^2 V = -rho / eps0 on the sine modes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "core/data_types.hpp"
#include "core/derived_store.hpp"
#include "kernels/common/progress.hpp"
#include "kernels/fft/fft.hpp"

namespace pf::poisson {

inline constexpr double kCoulomb = 8.9875517873681764e9;  // 1 / (4 pi eps0), V m / C
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kEps0 = 1.0 / (4.0 * kPi * kCoulomb);  // F / m

enum class Boundary { Free, Periodic, Dirichlet };
enum class Kernel { Point, Integrated };
enum class Method { Fft, Direct };

struct Options {
    Boundary boundary = Boundary::Free;
    Kernel kernel = Kernel::Point;
    Precision precision = Precision::Float32;
    Method method = Method::Fft;  // Direct: free boundary only
    fft::Effort effort = fft::Effort::Estimate;
    // Where the free-space kernel spectrum is kept between calls (the run's cache, under
    // --cache-mb: core/derived_store.hpp); nullptr: computed (or read from the kept file) each call.
    DerivedStore* store = nullptr;
};

// The result does not fit the output precision (float32 overflow): use float64.
struct NotRepresentable : std::overflow_error {
    using std::overflow_error::overflow_error;
};

// V in volts on rho's grid (name "V", unit "V", storage in opt.precision). Non-finite samples
// of rho count as zero (callers check them first). Throws pf::Cancelled when hooks say so,
// std::invalid_argument for Direct with a non-free boundary, NotRepresentable on overflow.
ScalarField3D potential(const ScalarField3D& rho, const Options& opt, const kernels::Progress& hooks = {});

// What potential() allocates besides its result, in bytes, for the memory plan: the transform's
// work array, the kernel spectrum (kept in a small process-wide cache afterwards) and the
// per-thread columns; `what` names the largest part.
std::uint64_t working_bytes(const Dims3& n, const Options& opt, int threads, std::string* what = nullptr);

// Free-space padded sizes: per axis the smallest even 7-smooth size >= 2N - 1 (1 when N = 1).
Dims3 free_padded_dims(const Dims3& n);

// Seconds of one forward r2c + inverse c2r 3D transform of a padded grid (FFTW, all threads),
// plans made (and cached) before the clock starts: the floor the free solve is compared to.
double bare_transforms_seconds(const Dims3& padded, Precision p, fft::Effort effort);

// Exact integral of 1/|r| over the box [lo, hi] (m^2), from the closed-form antiderivative.
double box_integral_inv_r(const Vec3& lo, const Vec3& hi);
// Mean of 1/|r| over the cell of size h centred at d: exact (integrated) near the origin,
// the multipole-corrected point value 1/r + sum_a h_a^2 (3 d_a^2 - r^2) / (24 r^5) far away.
double cell_average_inv_r(const Vec3& d, const Vec3& h);
// The self term: mean of 1/|r| over the cell centred at the origin (2.38008 / h for a cube).
double self_average_inv_r(const Vec3& h);

// Non-finite samples: how many and the first in storage order; max |finite sample|.
struct SampleScan {
    double max_abs = 0;
    std::size_t bad = 0;
    std::size_t first_bad = 0;  // linear index, valid when bad > 0
};
SampleScan scan_samples(const ScalarField3D& f);

}  // namespace pf::poisson
