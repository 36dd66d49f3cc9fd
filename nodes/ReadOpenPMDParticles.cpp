// ReadOpenPMDParticles: one particle species of one iteration of an openPMD series as Particles.
// Why: tracked or dumped macro-particles (e.g. Smilei's TrackParticles) next to the fields.
// Positions are position + positionOffset in metres (unitSI applied); px, py, pz in kg m/s,
// `weight` (real particles per macro-particle; read from `weighting` or Smilei's `weight`),
// charge and mass per real particle: a constant record or a uniform per-particle one sets
// Particles::charge/mass, a varying one becomes the attribute "charge"/"mass". Records with
// macroWeighted = 1 and weightingPower p are divided by weight^p (openPMD's recipe, inverted).
// Other records (id, ...) become attributes. Selections: every k-th (an HDF5 stride, the rest is
// never read), a random subset of a stated size with a seed (std::mt19937_64 + std::sample, so
// the same seed gives the same particles), a box (particle patches, when present, limit the
// read to the patches the box touches) and a momentum range; box/momentum read positions and
// momenta of the candidates first and the other records only for the particles kept.
#include "core/node_type.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "nodes/common/openpmd_node.hpp"

namespace pf {
namespace {

namespace on = opmd::node;

constexpr const char* kSpecies = "species";
constexpr const char* kStride = "stride";
constexpr const char* kRandomCount = "random_count";
constexpr const char* kSeed = "seed";
constexpr const char* kUseBox = "use_box";
constexpr const char* kBoxMin = "box_min";
constexpr const char* kBoxMax = "box_max";
constexpr const char* kUseMomentum = "use_momentum";
constexpr const char* kMomentumMin = "momentum_min";
constexpr const char* kMomentumMax = "momentum_max";
constexpr const char* kMaxMemory = "max_memory_mb";
constexpr const char* kParticles = "particles";
constexpr const char* kTotal = "total";

void describe(ComputeContext& ctx);

NodeDecl declare() {
    NodeDecl d;
    d.type = "ReadOpenPMDParticles";
    d.label = "Read openPMD particles";
    d.category = "Readers";
    d.doc = "Reads a particle species of one iteration of an openPMD series (SI; every k-th, a seeded random subset, "
            "a box or a momentum range).";
    d.outputs = {port(kParticles, ValueType::Particles,
                      "positions (m), px/py/pz (kg m/s), weight, charge and mass per real particle"),
                 port(kTotal, ValueType::Integer, "number of particles of the species in the file")};
    for (auto& p : on::iteration_outputs()) d.outputs.push_back(p);
    d.params = on::series_params();
    d.params.push_back(string_param(kSpecies, "", "species name, e.g. electron; empty = the iteration's only species"));
    d.params.push_back(integer_param(kStride, 1, 1, std::nullopt, "read every k-th particle"));
    d.params.push_back(integer_param(kRandomCount, 0, 0, std::nullopt,
                                     "keep a random subset of this many particles (after the stride); 0 = all"));
    d.params.push_back(integer_param(kSeed, 0, 0, std::nullopt, "seed of the random subset (std::mt19937_64)"));
    d.params.push_back(bool_param(kUseBox, false, "keep only particles inside [box_min, box_max]"));
    d.params.push_back(vec3_param(kBoxMin, {0, 0, 0}, std::nullopt, std::nullopt, "m", "lower corner of the box"));
    d.params.push_back(vec3_param(kBoxMax, {0, 0, 0}, std::nullopt, std::nullopt, "m", "upper corner of the box"));
    d.params.push_back(bool_param(kUseMomentum, false, "keep only particles with momentum in [momentum_min, momentum_max]"));
    d.params.push_back(vec3_param(kMomentumMin, {0, 0, 0}, std::nullopt, std::nullopt, "kg m/s",
                                  "lowest px, py, pz kept (per real particle)"));
    d.params.push_back(vec3_param(kMomentumMax, {0, 0, 0}, std::nullopt, std::nullopt, "kg m/s",
                                  "highest px, py, pz kept (per real particle)"));
    d.params.push_back(number_param(kMaxMemory, 8192, 1, std::nullopt, "MiB",
                                    "largest read; larger ones are refused before reading"));
    d.cache_identity = on::selected_identity;
    d.describe = describe;
    return d;
}

// The species named by the parameter, or the iteration's only one.
const opmd::SpeciesInfo& choose_species(const ComputeContext& ctx, const std::vector<opmd::SpeciesInfo>& species,
                                        const on::Selected& sel) {
    std::string names;
    for (const auto& s : species) names += (names.empty() ? "" : ", ") + s.name;
    const std::string& want = ctx.string(kSpecies);
    const opmd::SpeciesInfo* chosen = nullptr;
    for (const auto& s : species)
        if (s.name == want || (want.empty() && species.size() == 1)) chosen = &s;
    if (!chosen)
        throw ctx.error(ErrorCode::BadParameter, kSpecies,
                        (want.empty() ? std::string("set species: iteration ") + std::to_string(sel.iteration->number) +
                                            " has " + std::to_string(species.size()) + " species"
                                      : "no species '" + want + "' in iteration " + std::to_string(sel.iteration->number)) +
                            " (species: " + (names.empty() ? "none" : names) + ")",
                        sel.series.source);
    return *chosen;
}

// From the metadata: at most the species' count after the stride and the random subset (the box
// and momentum ranges may keep fewer), within the box when one is set.
void describe(ComputeContext& ctx) {
    h5::Silence silence;
    auto sel = on::open_selected(ctx);
    std::vector<std::string> warnings;
    const auto species = opmd::list_species(sel.series, *sel.iteration, warnings);
    const opmd::SpeciesInfo& chosen = choose_species(ctx, species, sel);
    const auto stride = static_cast<std::uint64_t>(ctx.integer(kStride));
    ParticleInfo info;
    info.count = (chosen.count + stride - 1) / stride;
    if (ctx.integer(kRandomCount) > 0) info.count = std::min<std::uint64_t>(info.count, static_cast<std::uint64_t>(ctx.integer(kRandomCount)));
    if (ctx.boolean(kUseBox)) info.bounds = Box3{ctx.vec3(kBoxMin), ctx.vec3(kBoxMax)};
    ctx.set_output_info(kParticles, info);
}

void compute(ComputeContext& ctx) {
    h5::Silence silence;
    ctx.progress(0.0);
    auto sel = on::open_selected(ctx);
    std::vector<std::string> warnings;
    const auto species = on::for_key(ctx, kSpecies, [&] { return opmd::list_species(sel.series, *sel.iteration, warnings); });
    const opmd::SpeciesInfo* chosen = &choose_species(ctx, species, sel);
    opmd::ParticleRequest q;
    q.stride = static_cast<std::uint64_t>(ctx.integer(kStride));
    q.random_count = ctx.integer(kRandomCount);
    q.seed = static_cast<std::uint64_t>(ctx.integer(kSeed));
    q.use_box = ctx.boolean(kUseBox);
    q.box_min = ctx.vec3(kBoxMin);
    q.box_max = ctx.vec3(kBoxMax);
    q.use_momentum = ctx.boolean(kUseMomentum);
    q.momentum_min = ctx.vec3(kMomentumMin);
    q.momentum_max = ctx.vec3(kMomentumMax);
    q.max_bytes = ctx.number(kMaxMemory) * 1048576.0;
    for (std::size_t a = 0; a < 3; ++a) {
        if (q.use_box && q.box_min[a] > q.box_max[a])
            throw ctx.error(ErrorCode::BadParameter, kBoxMin, "box_min is above box_max on axis " + std::string(1, "xyz"[a]));
        if (q.use_momentum && q.momentum_min[a] > q.momentum_max[a])
            throw ctx.error(ErrorCode::BadParameter, kMomentumMin,
                            "momentum_min is above momentum_max on axis " + std::string(1, "xyz"[a]));
    }
    auto read = on::for_key(ctx, kSpecies, [&] { return opmd::read_particles(sel.series, *chosen, q, warnings); });
    on::warn_unique(ctx, warnings);
    ctx.set_output(kParticles, std::make_shared<const Particles>(std::move(read.particles)));
    ctx.set_output(kTotal, static_cast<std::int64_t>(read.total));
    on::set_iteration_outputs(ctx, *sel.iteration);
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(ReadOpenPMDParticles, pf::declare, pf::compute)
