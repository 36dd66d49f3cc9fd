// Deterministic generator of laser-wakefield-like data (SI units): charge density of a plasma
// with an evacuated ellipsoidal bubble, a dense electron sheath on its boundary and an injected
// bunch at its back, plus matching electron and proton particle sets. Shared by the
// SyntheticWakefield node and any node that wants the same picture.
//
// Geometry: the box is [0, Lx] x [-Ly/2, Ly/2] x [-Lz/2, Lz/2] with L = dims * cell_size;
// samples sit at cell centres; x (axis 0) is the laser axis, the laser moves towards +x.
// The bubble is centred in the box. Every random number comes from a counter-based generator
// keyed by (seed, stream, index), so results do not depend on threads or scheduling.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "core/data_request.hpp"
#include "core/data_types.hpp"

namespace pf::kernels {

namespace wake {
inline constexpr double elementary_charge = 1.602176634e-19;  // C
inline constexpr double electron_mass = 9.1093837015e-31;     // kg
inline constexpr double proton_mass = 1.67262192369e-27;      // kg
inline constexpr double speed_of_light = 299792458.0;         // m/s
inline constexpr double vacuum_permittivity = 8.8541878128e-12;  // F/m
inline constexpr double electron_volt = 1.602176634e-19;      // J
inline constexpr double sheath_cutoff = 5.0;  // sheath profile is cut at this many thicknesses
}  // namespace wake

struct WakefieldParams {
    Dims3 dims{241, 401, 401};
    Vec3 cell_size{1e-7, 1e-7, 1e-7};         // m
    double density = 5e24;                     // background n0, m^-3
    Vec3 bubble_radius{7e-6, 6e-6, 6e-6};     // semi-axes, m
    double sheath_density_factor = 4.0;        // peak sheath density / n0 (0: no sheath)
    bool neutral_sheath = true;                // scale the sheath to hold the bubble's electrons
    double sheath_thickness = 3e-7;            // rms width of the sheath, m
    double bunch_charge = 50e-12;              // |Q| of the injected bunch, C
    Vec3 bunch_size{8e-7, 5e-7, 5e-7};         // rms sizes, m
    double bunch_position = -0.7;              // bunch centre - bubble centre, in bubble_radius[0]
    double bunch_gamma = 100.0;                // mean Lorentz factor
    double bunch_energy_spread = 0.05;         // relative rms spread of gamma
    double bunch_divergence = 2e-3;            // rms angle, rad
    double bunch_fraction = 0.5;               // share of electron macro-particles in the bunch
    double sheath_momentum = 0.3;              // rms momentum per component, units of m_e c
    double ion_temperature = 10.0;             // eV
    double noise = 0.02;                       // relative rms of the electron density noise
    std::uint64_t seed = 1;
};

// Positions derived from the parameters.
struct WakefieldGeometry {
    Grid3 grid;
    Vec3 box_lo{};
    Vec3 box_hi{};
    Vec3 bubble_center{};
    Vec3 bunch_center{};
};
WakefieldGeometry wakefield_geometry(const WakefieldParams& p);

// A combination of parameters the generator cannot use: which parameter and why.
struct WakefieldProblem {
    std::string param;  // the WakefieldParams member name (= the node's parameter key)
    std::string message;
};
std::optional<WakefieldProblem> check_wakefield(const WakefieldParams& p);

// Called on the calling thread between chunks of work with the fraction done; may throw to stop.
using ProgressFn = std::function<void(double)>;

// rho = e (n_ion - n_e) in C/m^3, named "rho". With a selection, only those samples of the grid
// (a box and strides: what a request asks, an MPI rank's rows), each the value it has in the whole
// grid, on selected_grid's lattice.
ScalarField3D wakefield_rho(const WakefieldParams& p, Precision precision, const ProgressFn& progress = {},
                            const SampleSelection* selection = nullptr);

// Real electrons in the box of each sampled population (what the particle weights add up to).
double wakefield_bunch_electrons(const WakefieldParams& p);
double wakefield_sheath_electrons(const WakefieldParams& p);
// The peak sheath density / n0 in use: 0 without a sheath; with neutral_sheath, the value that
// puts exactly the electrons expelled from the bubble (n0 x its volume) into the sheath, so the
// wake is charge-neutral apart from the injected bunch; else sheath_density_factor.
double wakefield_sheath_factor(const WakefieldParams& p);
// How many of `count` electron macro-particles are bunch electrons (they come first).
std::size_t wakefield_bunch_count(const WakefieldParams& p, std::size_t count);

// `count` electron macro-particles (bunch first, then sheath; none if both are empty) and
// `count` protons uniform in the box. Attributes px, py, pz (kg m/s) and weight.
Particles wakefield_electrons(const WakefieldParams& p, std::size_t count, const ProgressFn& progress = {});
Particles wakefield_protons(const WakefieldParams& p, std::size_t count, const ProgressFn& progress = {});

// 2 pi c / omega_p for an electron density n (m^-3).
double plasma_wavelength(double density);

}  // namespace pf::kernels
