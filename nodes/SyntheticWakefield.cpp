// SyntheticWakefield: a deterministic laser-wakefield-like data set, so that a graph runs without
// any download: charge density rho = e (n_ion - n_e) on a grid plus electron and proton particles.
// Picture: uniform ions and electrons (n0), an ellipsoidal electron-free bubble centred in the box
// (x is the laser axis, laser towards +x), a Gaussian electron sheath on its boundary and an
// injected relativistic bunch inside its back. Box [0,Lx] x [-Ly/2,Ly/2] x [-Lz/2,Lz/2], samples
// at cell centres, SI units. Same parameters and seed give bit-identical output on any thread count.
// Knobs: resolution (dims; the box stays box_size, so fewer cells give a coarser preview of the
// same wake), density, bubble and sheath shape, bunch charge, size and energy, PIC-like noise,
// seed, precision, particles_per_species.
// Limits: electrons are the sheath and bunch only (the uniform background would dominate the count);
// no laser field or density ripple in front; the bubble surface distance is first-order (exact for a
// sphere). At most 50M particles in all; the grid at most 16 GiB. Generator: kernels/synthetic/synthetic_wakefield.
#include <algorithm>
#include <cmath>
#include <string>

#include "core/node_type.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "nodes/common/sample_precision.hpp"

namespace pf {
namespace {

constexpr const char* kRho = "rho";
constexpr const char* kElectrons = "electrons";
constexpr const char* kProtons = "protons";
constexpr const char* kPlasmaWavelength = "plasma_wavelength";
constexpr const char* kBunchParticles = "bunch_particles";

constexpr const char* kDims = "dims";
constexpr const char* kBoxSize = "box_size";
constexpr const char* kDensity = "density";
constexpr const char* kBubbleRadius = "bubble_radius";
constexpr const char* kSheathDensityFactor = "sheath_density_factor";
constexpr const char* kNeutralSheath = "neutral_sheath";
constexpr const char* kSheathThickness = "sheath_thickness";
constexpr const char* kBunchCharge = "bunch_charge";
constexpr const char* kBunchSize = "bunch_size";
constexpr const char* kBunchPosition = "bunch_position";
constexpr const char* kBunchGamma = "bunch_gamma";
constexpr const char* kBunchEnergySpread = "bunch_energy_spread";
constexpr const char* kBunchDivergence = "bunch_divergence";
constexpr const char* kBunchFraction = "bunch_fraction";
constexpr const char* kSheathMomentum = "sheath_momentum";
constexpr const char* kIonTemperature = "ion_temperature";
constexpr const char* kNoise = "noise";
constexpr const char* kSeed = "seed";
constexpr const char* kPrecision = "precision";
constexpr const char* kParticlesPerSpecies = "particles_per_species";

constexpr double kMaxParticles = 50e6;            // electrons + protons
constexpr double kMaxGridBytes = 16.0 * (1ull << 30);

void describe(ComputeContext& ctx);

NodeDecl declare() {
    NodeDecl d;
    d.type = "SyntheticWakefield";
    d.label = "Synthetic wakefield";
    d.category = "Sources";
    d.doc = "Deterministic laser-wakefield-like charge density (bubble, sheath, injected bunch) and particles, SI units.";
    d.outputs = {
        with_dimension(port(kRho, ValueType::ScalarField3D, "charge density e (n_ion - n_e), named rho", "C/m^3"),
                       dimension::charge_density()),
        port(kElectrons, ValueType::Particles, "sheath and bunch electrons (bunch first); weight = real electrons"),
        port(kProtons, ValueType::Particles, "background ions, uniform in the box, thermal momenta"),
        port(kPlasmaWavelength, ValueType::Number, "plasma wavelength 2 pi c / omega_p of the background", "m"),
        port(kBunchParticles, ValueType::Integer, "how many of the first electrons belong to the injected bunch"),
    };
    const kernels::WakefieldParams def;
    d.params = {
        int3_param(kDims, {241, 401, 401}, 2, 2048, "grid cells per axis (x = laser axis, y, z)"),
        vec3_param(kBoxSize, {241e-7, 401e-7, 401e-7}, 2e-9, 1.0, "m",
                   "size of the box (x, y, z); cell size = box_size / dims, so dims alone sets the resolution"),
        number_param(kDensity, def.density, 1e18, 1e30, "m^-3", "background electron (and ion) density n0"),
        vec3_param(kBubbleRadius, def.bubble_radius, 1e-8, 1.0, "m",
                   "semi-axes of the ellipsoidal bubble (longitudinal x, transverse y, z); about half a plasma wavelength"),
        number_param(kSheathDensityFactor, def.sheath_density_factor, 0.0, 1000.0, "",
                     "peak electron density of the sheath / n0 (0: no sheath); ignored, but for 0, with neutral_sheath"),
        bool_param(kNeutralSheath, def.neutral_sheath,
                   "scale the sheath to hold exactly the electrons expelled from the bubble, so the wake is "
                   "charge-neutral apart from the bunch (as in a real wake)"),
        number_param(kSheathThickness, def.sheath_thickness, 1e-9, 1e-2, "m",
                     "rms thickness of the sheath; also the width of the bubble's soft edge"),
        number_param(kBunchCharge, def.bunch_charge, 0.0, 1e-6, "C", "charge magnitude of the injected bunch (0: none)"),
        vec3_param(kBunchSize, def.bunch_size, 1e-9, 1e-2, "m", "rms sizes of the bunch (x, y, z)"),
        number_param(kBunchPosition, def.bunch_position, -1.0, 1.0, "",
                     "bunch centre relative to the bubble centre along x, in units of bubble_radius x (-1: back)"),
        number_param(kBunchGamma, def.bunch_gamma, 1.0, 1e5, "", "mean Lorentz factor of the bunch electrons"),
        number_param(kBunchEnergySpread, def.bunch_energy_spread, 0.0, 0.5, "",
                     "relative rms spread of the bunch kinetic energy (log-normal)"),
        number_param(kBunchDivergence, def.bunch_divergence, 0.0, 0.5, "rad", "rms angle of the bunch electrons to +x"),
        number_param(kBunchFraction, def.bunch_fraction, 0.0, 1.0, "",
                     "share of the electron macro-particles given to the bunch when there is a sheath too"),
        number_param(kSheathMomentum, def.sheath_momentum, 0.0, 1.0, "",
                     "rms momentum per component of sheath electrons, in units of m_e c (sub-relativistic)"),
        number_param(kIonTemperature, def.ion_temperature, 0.0, 1e6, "eV", "proton temperature (1 eV = 11604.5 K)"),
        number_param(kNoise, def.noise, 0.0, 0.5, "",
                     "relative rms of the seeded PIC-like noise on the electron density (0: none)"),
        integer_param(kSeed, 1, 0, 9007199254740992.0, "seed of every random number (noise and particles)"),
        enum_param(kPrecision, "float32", node::kSamplePrecisions, "sample type of rho"),
        integer_param(kParticlesPerSpecies, 200000, 0, 1e9,
                      "macro-particles per species (electrons, protons); 0 gives empty particle sets"),
    };
    d.describe = describe;
    // Makes only the samples asked for (each rho sample and particle is a function of its index
    // and the seed): a crop or a preview downstream costs what it shows, and on MPI ranks each
    // rank makes its own rows. The particles are the same on every rank.
    d.reads_request = true;
    d.distribution = Distribution::Slabs;
    return d;
}

// The defaults with the grid of the parameters dims and box_size.
kernels::WakefieldParams grid_params(const ComputeContext& ctx) {
    kernels::WakefieldParams p;
    const Int3 dims = ctx.int3(kDims);
    for (std::size_t a = 0; a < 3; ++a) p.dims[a] = static_cast<std::size_t>(dims[a]);
    const Vec3 box = ctx.vec3(kBoxSize);
    for (std::size_t a = 0; a < 3; ++a) p.cell_size[a] = box[a] / static_cast<double>(p.dims[a]);
    return p;
}

// The grid from dims and box_size alone; particle_per_species particles of each species in the box.
void describe(ComputeContext& ctx) {
    const kernels::WakefieldParams p = grid_params(ctx);
    const Precision precision = ctx.choice(kPrecision, node::kSamplePrecisions);
    const kernels::WakefieldGeometry geo = kernels::wakefield_geometry(p);
    ctx.set_output_info(kRho, FieldInfo{geo.grid, precision, "rho", "C/m^3", dimension::charge_density(), false});
    const auto count = static_cast<std::uint64_t>(ctx.integer(kParticlesPerSpecies));
    for (const char* species : {kElectrons, kProtons}) ctx.set_output_info(species, ParticleInfo{count, Box3{geo.box_lo, geo.box_hi}});
}

void compute(ComputeContext& ctx) {
    kernels::WakefieldParams p = grid_params(ctx);
    p.density = ctx.number(kDensity);
    p.bubble_radius = ctx.vec3(kBubbleRadius);
    p.sheath_density_factor = ctx.number(kSheathDensityFactor);
    p.neutral_sheath = ctx.boolean(kNeutralSheath);
    p.sheath_thickness = ctx.number(kSheathThickness);
    p.bunch_charge = ctx.number(kBunchCharge);
    p.bunch_size = ctx.vec3(kBunchSize);
    p.bunch_position = ctx.number(kBunchPosition);
    p.bunch_gamma = ctx.number(kBunchGamma);
    p.bunch_energy_spread = ctx.number(kBunchEnergySpread);
    p.bunch_divergence = ctx.number(kBunchDivergence);
    p.bunch_fraction = ctx.number(kBunchFraction);
    p.sheath_momentum = ctx.number(kSheathMomentum);
    p.ion_temperature = ctx.number(kIonTemperature);
    p.noise = ctx.number(kNoise);
    p.seed = static_cast<std::uint64_t>(ctx.integer(kSeed));
    const Precision precision = ctx.choice(kPrecision, node::kSamplePrecisions);
    const auto count = static_cast<std::size_t>(ctx.integer(kParticlesPerSpecies));

    if (auto problem = kernels::check_wakefield(p)) throw ctx.error(ErrorCode::BadParameter, problem->param, problem->message);
    const double bytes = static_cast<double>(p.dims[0] * p.dims[1] * p.dims[2]) * (precision == Precision::Float32 ? 4 : 8);
    if (bytes > kMaxGridBytes)
        throw ctx.error(ErrorCode::BadParameter, kDims, "the grid would take " + std::to_string(std::llround(bytes / (1ull << 30))) +
                                                            " GiB; the limit is 16 GiB", {}, "use fewer cells or float32");
    if (2.0 * static_cast<double>(count) > kMaxParticles)
        throw ctx.error(ErrorCode::BadParameter, kParticlesPerSpecies,
                        std::to_string(count) + " per species makes " + std::to_string(2 * count) +
                            " particles; the limit is 50000000 in all (about 56 bytes each)");
    if (p.sheath_thickness < std::max({p.cell_size[0], p.cell_size[1], p.cell_size[2]}))
        ctx.warn("sheath_thickness is below the cell size: the sheath is under-resolved on the grid");

    auto stage = [&](double from, double to) {
        return [&ctx, from, to](double f) { ctx.progress(from + (to - from) * f); };
    };
    const FieldRequest& request = ctx.request();
    const SampleSelection selection = select_samples(kernels::wakefield_geometry(p).grid, request);
    auto rho = kernels::wakefield_rho(p, precision, stage(0.0, 0.8), request.is_full() ? nullptr : &selection);
    auto electrons = kernels::wakefield_electrons(p, count, stage(0.8, 0.9));
    auto protons = kernels::wakefield_protons(p, count, stage(0.9, 1.0));
    rho.set_dimension(dimension::charge_density());  // as the port declares
    ctx.set_output(kRho, std::make_shared<const ScalarField3D>(std::move(rho)));
    ctx.set_output(kElectrons, std::make_shared<const Particles>(std::move(electrons)));
    ctx.set_output(kProtons, std::make_shared<const Particles>(std::move(protons)));
    ctx.set_output(kPlasmaWavelength, kernels::plasma_wavelength(p.density));
    ctx.set_output(kBunchParticles, static_cast<std::int64_t>(kernels::wakefield_bunch_count(p, count)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(SyntheticWakefield, pf::declare, pf::compute)
