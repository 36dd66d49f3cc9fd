// Generator behind SyntheticWakefield; see synthetic_wakefield.hpp for the picture and geometry.
// Cost model: per-axis factors are precomputed, whole rows outside the bubble skip the
// distance computation, and exp() runs only in the thin sheath shell.
#include "kernels/synthetic/synthetic_wakefield.hpp"

#include "core/sample_memory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>

namespace pf::kernels {
namespace {

using namespace wake;

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;
enum Stream : std::uint64_t { kNoiseStream = 1, kProtonStream = 2, kBunchStream = 3, kSheathStream = 4 };

constexpr std::uint64_t mix64(std::uint64_t z) {  // splitmix64 finaliser
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
std::uint64_t stream_key(std::uint64_t seed, Stream s) { return mix64(mix64(seed) + mix64(s * kGolden)); }
// The counter-th output of a splitmix64 sequence started at `key`.
inline std::uint64_t draw(std::uint64_t key, std::uint64_t counter) { return mix64(key + (counter + 1) * kGolden); }
inline double to_unit(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }  // [0, 1)

// A small per-item generator: splitmix64 seeded by (stream key, item index).
class ItemRng {
public:
    ItemRng(std::uint64_t key, std::uint64_t item) : state_(draw(key, item)) {}
    double uniform() {  // [0, 1)
        state_ += kGolden;
        return to_unit(mix64(state_));
    }
    double gauss() {  // Box-Muller, one value per call
        const double u1 = 1.0 - uniform();  // (0, 1]
        const double u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    }

private:
    std::uint64_t state_;
};

// Splits [0, n) into chunks run in parallel one after the other, reporting progress in between.
template <class Body>
void run_chunked(std::size_t n, const ProgressFn& progress, Body&& body) {
    const std::size_t chunks = std::clamp<std::size_t>(n / 4, 1, 32);
    for (std::size_t c = 0; c < chunks; ++c) {
        body(n * c / chunks, n * (c + 1) / chunks);
        if (progress) progress(static_cast<double>(c + 1) / static_cast<double>(chunks));
    }
}

const char* axis_name(std::size_t a) { return a == 0 ? "x" : a == 1 ? "y" : "z"; }

std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

// Fraction of a Gaussian (centre c, rms s) inside [lo, hi].
double gauss_fraction(double c, double s, double lo, double hi) {
    return 0.5 * (std::erf((hi - c) / (s * std::numbers::sqrt2)) - std::erf((lo - c) / (s * std::numbers::sqrt2)));
}

// Surface area of the ellipsoid with semi-axes r: the integral over the unit sphere of the
// area element |det R| |R^-1 u| (midpoint rule in cos(theta) and phi; smooth integrand).
double ellipsoid_area(const Vec3& r) {
    constexpr int nz = 400, nphi = 800;
    double sum = 0.0;
    for (int iz = 0; iz < nz; ++iz) {
        const double z = -1.0 + (iz + 0.5) * 2.0 / nz;
        const double rho = std::sqrt(1.0 - z * z);
        for (int ip = 0; ip < nphi; ++ip) {
            const double phi = (ip + 0.5) * 2.0 * std::numbers::pi / nphi;
            const double ux = rho * std::cos(phi), uy = rho * std::sin(phi);
            sum += std::sqrt(std::pow(r[1] * r[2] * ux, 2) + std::pow(r[0] * r[2] * uy, 2) + std::pow(r[0] * r[1] * z, 2));
        }
    }
    return sum * (2.0 / nz) * (2.0 * std::numbers::pi / nphi);
}

double min_radius(const Vec3& r) { return std::min({r[0], r[1], r[2]}); }

}  // namespace

double plasma_wavelength(double density) {
    const double omega_p = std::sqrt(density * elementary_charge * elementary_charge / (vacuum_permittivity * electron_mass));
    return 2.0 * std::numbers::pi * speed_of_light / omega_p;
}

WakefieldGeometry wakefield_geometry(const WakefieldParams& p) {
    WakefieldGeometry g;
    g.grid.dims = p.dims;
    g.grid.spacing = p.cell_size;
    for (std::size_t a = 0; a < 3; ++a) {
        const double len = static_cast<double>(p.dims[a]) * p.cell_size[a];
        g.box_lo[a] = a == 0 ? 0.0 : -0.5 * len;
        g.box_hi[a] = g.box_lo[a] + len;
        g.grid.origin[a] = g.box_lo[a] + 0.5 * p.cell_size[a];
    }
    g.bubble_center = {0.5 * (g.box_lo[0] + g.box_hi[0]), 0.0, 0.0};
    g.bunch_center = g.bubble_center;
    g.bunch_center[0] += p.bunch_position * p.bubble_radius[0];
    return g;
}

std::optional<WakefieldProblem> check_wakefield(const WakefieldParams& p) {
    for (std::size_t a = 0; a < 3; ++a)
        if (p.dims[a] < 2) return WakefieldProblem{"dims", "needs at least 2 cells on every axis"};
    if (p.sheath_thickness > 0.25 * min_radius(p.bubble_radius))
        return WakefieldProblem{"sheath_thickness", "sheath_thickness " + fmt(p.sheath_thickness) +
                                                        " m is more than a quarter of the smallest bubble radius " +
                                                        fmt(min_radius(p.bubble_radius)) + " m"};
    const WakefieldGeometry g = wakefield_geometry(p);
    const double shell = wake::sheath_cutoff * p.sheath_thickness;
    for (std::size_t a = 0; a < 3; ++a) {
        const double half = 0.5 * (g.box_hi[a] - g.box_lo[a]);
        if (p.bubble_radius[a] + shell > half)
            return WakefieldProblem{
                "bubble_radius",
                std::string("the bubble and its sheath do not fit the box along ") + axis_name(a) + ": radius + " +
                    fmt(wake::sheath_cutoff) + " x sheath_thickness = " + fmt(p.bubble_radius[a] + shell) +
                    " m, but the box half-width (dims x cell_size / 2) is " + fmt(half) + " m"};
    }
    if (!(p.density > 0.0)) return WakefieldProblem{"density", "density must be positive"};
    return std::nullopt;
}

double wakefield_bunch_electrons(const WakefieldParams& p) {
    const WakefieldGeometry g = wakefield_geometry(p);
    double n = p.bunch_charge / elementary_charge;
    for (std::size_t a = 0; a < 3; ++a) n *= gauss_fraction(g.bunch_center[a], p.bunch_size[a], g.box_lo[a], g.box_hi[a]);
    return n;
}

namespace {
// Electrons in a sheath of peak density n0 (factor 1). A Gaussian shell of rms s around a convex
// surface: by Steiner's formula the parallel surface at distance d has area A + 2 M d + 4 pi d^2,
// so the integral is n sqrt(2 pi) s (A + 4 pi s^2), times the fraction inside the cut-off.
double unit_sheath_electrons(const WakefieldParams& p) {
    const double s = p.sheath_thickness;
    const double cut = std::erf(wake::sheath_cutoff / std::numbers::sqrt2);
    return p.density * std::sqrt(2.0 * std::numbers::pi) * s * cut *
           (ellipsoid_area(p.bubble_radius) + 4.0 * std::numbers::pi * s * s);
}
}  // namespace

double wakefield_sheath_factor(const WakefieldParams& p) {
    if (p.sheath_density_factor <= 0.0) return 0.0;
    if (!p.neutral_sheath) return p.sheath_density_factor;
    // The bubble's soft edge is symmetric about the surface, so to first order in the edge width
    // the bubble is missing n0 times the ellipsoid's volume.
    const Vec3& r = p.bubble_radius;
    const double expelled = p.density * 4.0 / 3.0 * std::numbers::pi * r[0] * r[1] * r[2];
    return expelled / unit_sheath_electrons(p);
}

double wakefield_sheath_electrons(const WakefieldParams& p) { return wakefield_sheath_factor(p) * unit_sheath_electrons(p); }

std::size_t wakefield_bunch_count(const WakefieldParams& p, std::size_t count) {
    const bool bunch = p.bunch_charge > 0.0, sheath = p.sheath_density_factor > 0.0;
    if (!bunch) return 0;
    if (!sheath) return count;
    return std::min(count, static_cast<std::size_t>(std::llround(p.bunch_fraction * static_cast<double>(count))));
}

ScalarField3D wakefield_rho(const WakefieldParams& p, Precision precision, const ProgressFn& progress,
                            const SampleSelection* selection) {
    const WakefieldGeometry geo = wakefield_geometry(p);
    const Grid3& grid = geo.grid;
    const Dims3 n = grid.dims;
    const Vec3& r = p.bubble_radius;
    const double n0 = p.density;
    const double sigma = p.sheath_thickness;
    const double sheath_peak = n0 * wakefield_sheath_factor(p);
    const double inv_2s2 = 1.0 / (2.0 * sigma * sigma);
    const double shell = std::max(wake::sheath_cutoff * sigma, sigma);  // where anything but n0 or 0 happens
    const double r_min = min_radius(r);
    const double s_out = 1.0 + shell / r_min, s_in = std::max(0.0, 1.0 - shell / r_min);
    const double s_out2 = s_out * s_out, s_in2 = s_in * s_in;
    const double noise_amp = p.noise * std::numbers::sqrt3;  // uniform in [-sqrt3, sqrt3] has unit rms
    const std::uint64_t noise_key = stream_key(p.seed, kNoiseStream);
    const double bunch_total = p.bunch_charge / elementary_charge;

    // Per-axis factors: (c/r)^2 and c^2/r^4 for the ellipsoid, and the bunch profile normalised so
    // that the grid sum times the cell volume is the bunch's in-box electron count.
    std::array<std::vector<double>, 3> q, gq, bunch;
    for (std::size_t a = 0; a < 3; ++a) {
        q[a].resize(n[a]);
        gq[a].resize(n[a]);
        bunch[a].resize(n[a]);
        double sum = 0.0;
        for (std::size_t i = 0; i < n[a]; ++i) {
            const double x = grid.origin[a] + static_cast<double>(i) * grid.spacing[a];
            const double c = x - geo.bubble_center[a];
            q[a][i] = c * c / (r[a] * r[a]);
            gq[a][i] = q[a][i] / (r[a] * r[a]);
            const double t = std::pow((x - geo.bunch_center[a]) / p.bunch_size[a], 2) * 0.5;
            bunch[a][i] = t > 200.0 ? 0.0 : std::exp(-t);  // keeps products of three factors normal
            sum += bunch[a][i];
        }
        const double frac = gauss_fraction(geo.bunch_center[a], p.bunch_size[a], geo.box_lo[a], geo.box_hi[a]);
        const double scale = sum > 0.0 ? frac / (sum * grid.spacing[a]) : 0.0;
        for (double& b : bunch[a]) b *= scale * (a == 0 ? bunch_total : 1.0);
    }

    // One row (i, j) of electron density in double; both precisions store the same values rounded.
    auto row = [&](std::size_t i, std::size_t j, double* out) {
        const double qij = q[0][i] + q[1][j];
        const double gij = gq[0][i] + gq[1][j];
        const double bij = bunch[0][i] * bunch[1][j];
        const std::size_t nz = n[2];
        if (qij > s_out2) {  // the whole row lies outside the bubble's shell
            std::fill(out, out + nz, n0);
        } else {
            for (std::size_t k = 0; k < nz; ++k) {
                const double s2 = qij + q[2][k];
                double ne;
                if (s2 >= s_out2) {
                    ne = n0;
                } else if (s2 <= s_in2) {
                    ne = 0.0;
                } else {
                    const double s = std::sqrt(s2);
                    const double g = gij + gq[2][k];
                    // First-order distance to the surface s = 1 (exact for a sphere).
                    const double d = g > 0.0 ? (s - 1.0) * s / std::sqrt(g) : -r_min;
                    const double t = std::clamp((d + sigma) / (2.0 * sigma), 0.0, 1.0);
                    ne = n0 * t * t * (3.0 - 2.0 * t);  // smooth bubble edge over [-sigma, sigma]
                    if (std::abs(d) < wake::sheath_cutoff * sigma) ne += sheath_peak * std::exp(-d * d * inv_2s2);
                }
                out[k] = ne;
            }
        }
        if (bij > 0.0)
            for (std::size_t k = 0; k < nz; ++k) out[k] += bij * bunch[2][k];
        const std::size_t base = grid.index(i, j, 0);
        for (std::size_t k = 0; k < nz; ++k) {
            const double u = 2.0 * to_unit(draw(noise_key, base + k)) - 1.0;
            out[k] = elementary_charge * (n0 - out[k] * (1.0 + noise_amp * u));
        }
    };

    // The samples made: all, or the selection's (each row computed whole, the selected k kept).
    const SampleSelection sel = selection ? *selection : SampleSelection{{0, 0, 0}, n, {1, 1, 1}};
    const Grid3 out_grid = selection ? selected_grid(grid, sel) : grid;
    auto fill = [&](auto& samples) {
        using T = typename std::remove_reference_t<decltype(samples)>::value_type;
        samples = uninitialised_samples<T>(out_grid.size());  // every sample is written below, in parallel
        const Dims3& m = sel.count;
        run_chunked(m[0], progress, [&](std::size_t i0, std::size_t i1) {
            tbb::parallel_for(tbb::blocked_range2d<std::size_t>(i0, i1, 1, 0, m[1], 16),
                              [&](const tbb::blocked_range2d<std::size_t>& br) {
                                  std::vector<double> buf(n[2]);
                                  for (std::size_t a = br.rows().begin(); a < br.rows().end(); ++a)
                                      for (std::size_t b = br.cols().begin(); b < br.cols().end(); ++b) {
                                          row(sel.begin[0] + a * sel.stride[0], sel.begin[1] + b * sel.stride[1], buf.data());
                                          T* dst = &samples[out_grid.index(a, b, 0)];
                                          for (std::size_t c = 0; c < m[2]; ++c)
                                              dst[c] = static_cast<T>(buf[sel.begin[2] + c * sel.stride[2]]);
                                      }
                              });
        });
    };
    SampleBuffer samples;
    if (precision == Precision::Float32) {
        SampleArray<float> v;
        fill(v);
        samples = std::move(v);
    } else {
        SampleArray<double> v;
        fill(v);
        samples = std::move(v);
    }
    return ScalarField3D(out_grid, std::move(samples), "rho", "C/m^3");
}

namespace {

Particles empty_particles(std::string species, double charge, double mass, std::size_t count) {
    Particles out;
    out.species = std::move(species);
    out.charge = charge;
    out.mass = mass;
    for (auto& x : out.position) x.resize(count);
    for (const char* name : {"px", "py", "pz"}) out.attributes[name] = ParticleAttribute{std::vector<double>(count), "kg m/s"};
    out.attributes["weight"] = ParticleAttribute{std::vector<double>(count), ""};
    return out;
}

struct ParticleRefs {
    std::array<double*, 3> x;
    std::array<double*, 3> p;
    double* w;
};
ParticleRefs refs(Particles& out) {
    return {{out.position[0].data(), out.position[1].data(), out.position[2].data()},
            {out.attributes["px"].values.data(), out.attributes["py"].values.data(), out.attributes["pz"].values.data()},
            out.attributes["weight"].values.data()};
}

// Runs body(index) for [0, n) in parallel chunks with progress in between.
template <class Body>
void for_particles(std::size_t n, const ProgressFn& progress, Body&& body) {
    run_chunked(n, progress, [&](std::size_t b, std::size_t e) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(b, e, 1024), [&](const tbb::blocked_range<std::size_t>& br) {
            for (std::size_t i = br.begin(); i < br.end(); ++i) body(i);
        });
    });
}

}  // namespace

Particles wakefield_electrons(const WakefieldParams& p, std::size_t count, const ProgressFn& progress) {
    const WakefieldGeometry g = wakefield_geometry(p);
    const std::size_t nb = wakefield_bunch_count(p, count);
    const std::size_t ns = p.sheath_density_factor > 0.0 ? count - nb : 0;
    Particles out = empty_particles("electron", -elementary_charge, electron_mass, nb + ns);
    const ParticleRefs o = refs(out);
    const double mc = electron_mass * speed_of_light;
    const double wb = nb ? wakefield_bunch_electrons(p) / static_cast<double>(nb) : 0.0;
    const double ws = ns ? wakefield_sheath_electrons(p) / static_cast<double>(ns) : 0.0;
    const std::uint64_t bunch_key = stream_key(p.seed, kBunchStream), sheath_key = stream_key(p.seed, kSheathStream);
    const Vec3& r = p.bubble_radius;
    const double fmax = std::max({r[1] * r[2], r[0] * r[2], r[0] * r[1]});
    const double cut = wake::sheath_cutoff * p.sheath_thickness;

    for_particles(nb + ns, progress, [&](std::size_t i) {
        if (i < nb) {  // bunch: truncated Gaussian in the box, log-normal kinetic energy along +x
            ItemRng rng(bunch_key, i);
            for (std::size_t a = 0; a < 3; ++a) {
                double x = g.bunch_center[a];
                for (int tries = 0; tries < 64; ++tries) {
                    x = g.bunch_center[a] + p.bunch_size[a] * rng.gauss();
                    if (x > g.box_lo[a] && x < g.box_hi[a]) break;
                }
                o.x[a][i] = std::clamp(x, g.box_lo[a], g.box_hi[a]);
            }
            const double sp = p.bunch_energy_spread;
            const double gamma = 1.0 + (p.bunch_gamma - 1.0) * std::exp(sp * rng.gauss() - 0.5 * sp * sp);
            const double pabs = mc * std::sqrt(gamma * gamma - 1.0);
            const double ty = p.bunch_divergence * rng.gauss(), tz = p.bunch_divergence * rng.gauss();
            const double px = pabs / std::sqrt(1.0 + ty * ty + tz * tz);
            o.p[0][i] = px;
            o.p[1][i] = px * ty;
            o.p[2][i] = px * tz;
            o.w[i] = wb;
        } else {  // sheath: area-uniform point on the ellipsoid, Gaussian offset along the normal
            ItemRng rng(sheath_key, i - nb);
            Vec3 u{1.0, 0.0, 0.0};
            for (int tries = 0; tries < 64; ++tries) {
                const double z = 2.0 * rng.uniform() - 1.0, phi = 2.0 * std::numbers::pi * rng.uniform();
                const double rho = std::sqrt(1.0 - z * z);
                u = {rho * std::cos(phi), rho * std::sin(phi), z};
                const double f = std::sqrt(std::pow(r[1] * r[2] * u[0], 2) + std::pow(r[0] * r[2] * u[1], 2) +
                                           std::pow(r[0] * r[1] * u[2], 2));
                if (rng.uniform() * fmax <= f) break;
            }
            Vec3 nrm{u[0] / r[0], u[1] / r[1], u[2] / r[2]};
            const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
            double d = 0.0;
            for (int tries = 0; tries < 64; ++tries) {
                d = p.sheath_thickness * rng.gauss();
                if (std::abs(d) < cut) break;
                d = 0.0;
            }
            for (std::size_t a = 0; a < 3; ++a) {
                const double x = g.bubble_center[a] + r[a] * u[a] + d * nrm[a] / len;
                o.x[a][i] = std::clamp(x, g.box_lo[a], g.box_hi[a]);
                o.p[a][i] = p.sheath_momentum * mc * rng.gauss();
            }
            o.w[i] = ws;
        }
    });
    return out;
}

Particles wakefield_protons(const WakefieldParams& p, std::size_t count, const ProgressFn& progress) {
    const WakefieldGeometry g = wakefield_geometry(p);
    Particles out = empty_particles("proton", elementary_charge, proton_mass, count);
    const ParticleRefs o = refs(out);
    double volume = 1.0;
    for (std::size_t a = 0; a < 3; ++a) volume *= g.box_hi[a] - g.box_lo[a];
    const double w = count ? p.density * volume / static_cast<double>(count) : 0.0;
    const double p_th = std::sqrt(proton_mass * p.ion_temperature * electron_volt);  // rms per component
    const std::uint64_t key = stream_key(p.seed, kProtonStream);
    for_particles(count, progress, [&](std::size_t i) {
        ItemRng rng(key, i);
        for (std::size_t a = 0; a < 3; ++a) {
            o.x[a][i] = g.box_lo[a] + (g.box_hi[a] - g.box_lo[a]) * rng.uniform();
            o.p[a][i] = p_th * rng.gauss();
        }
        o.w[i] = w;
    });
    return out;
}

}  // namespace pf::kernels
