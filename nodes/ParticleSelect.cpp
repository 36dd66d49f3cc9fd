// ParticleSelect: keeps the particles inside a box, within a range of one attribute, of one
// species, and then every k-th of those. Why: to build a surface or a histogram of, say, the
// accelerated bunch only. The output keeps species, charge, mass and every attribute (same units).
// Knobs: use_box with box_min/box_max (m, inclusive); attribute with min/max (inclusive, in the
// attribute's unit): a stored attribute, x/y/z (m), or the derived "gamma" (Lorentz factor) and
// "energy" (kinetic energy (gamma - 1) m c^2 in J, from px, py, pz in kg m/s and the mass; computed
// as u^2 / (gamma + 1) m c^2 with u = p / (m c), accurate for slow particles too); every (keep the
// 1st, (k+1)-th, ... of the particles that pass the other filters); species (empty = any; another
// species keeps none, with a warning). NaN values never pass a range.
// Limits: sequential (one pass, memory bandwidth bound); one attribute range per node (chain nodes).
#include <cmath>

#include "core/node_type.hpp"

namespace pf {
namespace {

constexpr const char* kParticles = "particles";
constexpr const char* kCount = "count";
constexpr const char* kUseBox = "use_box";
constexpr const char* kBoxMin = "box_min";
constexpr const char* kBoxMax = "box_max";
constexpr const char* kAttribute = "attribute";
constexpr const char* kMin = "min";
constexpr const char* kMax = "max";
constexpr const char* kEvery = "every";
constexpr const char* kSpecies = "species";
constexpr double kUnbounded = 1e300;

NodeDecl declare() {
    NodeDecl d;
    d.type = "ParticleSelect";
    d.label = "Particle select";
    d.category = "Filters";
    d.doc = "Keeps particles by box, attribute range (energy and gamma derived from momentum), species, every k-th.";
    d.inputs = {port(kParticles, ValueType::Particles, "particles to filter")};
    d.outputs = {port(kParticles, ValueType::Particles, "the kept particles, with all their attributes"),
                 port(kCount, ValueType::Integer, "number of particles kept")};
    d.params = {
        bool_param(kUseBox, false, "keep only particles inside [box_min, box_max]"),
        vec3_param(kBoxMin, {-1, -1, -1}, std::nullopt, std::nullopt, "m", "box corner with the lowest x, y, z (if use_box)"),
        vec3_param(kBoxMax, {1, 1, 1}, std::nullopt, std::nullopt, "m", "box corner with the highest x, y, z (if use_box)"),
        string_param(kAttribute, "",
                     "attribute to range-filter: a stored one (px, weight, ...), x/y/z, gamma, or energy (J); "
                     "empty = none"),
        number_param(kMin, -kUnbounded, std::nullopt, std::nullopt, "", "lowest kept value, in the attribute's unit"),
        number_param(kMax, kUnbounded, std::nullopt, std::nullopt, "", "highest kept value, in the attribute's unit"),
        integer_param(kEvery, 1, 1, std::nullopt, "keep every k-th of the particles passing the other filters"),
        string_param(kSpecies, "", "keep only this species; empty = any"),
    };
    return d;
}

}  // namespace

namespace {  // the kernel, file-local: nothing outside this node uses it

constexpr double kSpeedOfLight = 299792458.0;  // m/s

// Lorentz factor, or kinetic energy (J), per particle from momenta (kg m/s) and the mass (kg).
std::vector<double> from_momentum(const Particles& p, bool energy) {
    const auto& px = p.attributes.at("px").values;
    const auto& py = p.attributes.at("py").values;
    const auto& pz = p.attributes.at("pz").values;
    const double mc = p.mass * kSpeedOfLight;
    const double mc2 = mc * kSpeedOfLight;
    std::vector<double> out(p.count());
    for (std::size_t i = 0; i < out.size(); ++i) {
        const double ux = px[i] / mc, uy = py[i] / mc, uz = pz[i] / mc;
        const double u2 = ux * ux + uy * uy + uz * uz;
        const double gamma = std::sqrt(1.0 + u2);
        out[i] = energy ? u2 / (gamma + 1.0) * mc2 : gamma;
    }
    return out;
}

// The particles whose index is in `keep`, with every attribute.
Particles select(const Particles& in, const std::vector<std::size_t>& keep) {
    Particles out;
    out.species = in.species;
    out.charge = in.charge;
    out.mass = in.mass;
    const auto gather = [&](const std::vector<double>& src) {
        std::vector<double> dst(keep.size());
        for (std::size_t i = 0; i < keep.size(); ++i) dst[i] = src[keep[i]];
        return dst;
    };
    for (std::size_t a = 0; a < 3; ++a) out.position[a] = gather(in.position[a]);
    for (const auto& [name, attr] : in.attributes) out.attributes[name] = {gather(attr.values), attr.unit};
    return out;
}

}  // namespace

namespace {

// The names `attribute` may take for these particles.
std::string available(const Particles& p) {
    std::string s = "x, y, z";
    for (const auto& [name, attr] : p.attributes) s += ", " + name;
    if (p.attributes.count("px") && p.attributes.count("py") && p.attributes.count("pz") && p.mass > 0)
        s += ", gamma, energy";
    return s;
}

// The values of the range-filtered attribute, computed when derived.
std::vector<double> attribute_values(const ComputeContext& ctx, const Particles& p, const std::string& name) {
    if (name == "x" || name == "y" || name == "z") return p.position[static_cast<std::size_t>(name[0] - 'x')];
    if (auto it = p.attributes.find(name); it != p.attributes.end()) return it->second.values;
    if (name == "gamma" || name == "energy") {
        std::string missing;
        for (const char* c : {"px", "py", "pz"})
            if (!p.attributes.count(c)) missing += (missing.empty() ? "" : ", ") + std::string(c);
        if (!missing.empty())
            throw ctx.error(ErrorCode::BadParameter, kAttribute,
                            name + " needs the momenta px, py, pz (kg m/s); missing: " + missing);
        if (!(p.mass > 0))
            throw ctx.error(ErrorCode::BadParameter, kAttribute,
                            name + " needs the particle mass, but species '" + p.species + "' has mass " +
                                plain_to_string(p.mass) + " kg");
        return from_momentum(p, name == "energy");
    }
    throw ctx.error(ErrorCode::BadParameter, kAttribute,
                    "no attribute '" + name + "' in species '" + p.species + "'; available: " + available(p));
}

void check_consistent(const ComputeContext& ctx, const Particles& p) {
    const std::size_t n = p.count();
    if (p.position[1].size() != n || p.position[2].size() != n)
        throw ctx.error(ErrorCode::BadInput, kParticles, "position arrays differ in length");
    for (const auto& [name, attr] : p.attributes)
        if (attr.values.size() != n)
            throw ctx.error(ErrorCode::BadInput, kParticles,
                            "attribute '" + name + "' has " + std::to_string(attr.values.size()) + " values for " +
                                std::to_string(n) + " particles");
}

void compute(ComputeContext& ctx) {
    auto in = ctx.input<Particles>(kParticles);
    check_consistent(ctx, *in);
    const std::size_t n = in->count();
    const std::string& attribute = ctx.string(kAttribute);
    const double lo = ctx.number(kMin), hi = ctx.number(kMax);
    if (lo > hi) throw ctx.error(ErrorCode::BadParameter, kMin, "min is above max");
    const bool use_box = ctx.boolean(kUseBox);
    const Vec3 bmin = ctx.vec3(kBoxMin), bmax = ctx.vec3(kBoxMax);
    if (use_box)
        for (std::size_t a = 0; a < 3; ++a)
            if (bmin[a] > bmax[a])
                throw ctx.error(ErrorCode::BadParameter, kBoxMin, "box_min is above box_max on axis " + std::to_string(a));
    if (attribute.empty() && (lo != -kUnbounded || hi != kUnbounded))
        ctx.warn("min/max are set but attribute is empty: no range filter applied");
    const auto every = static_cast<std::size_t>(ctx.integer(kEvery));
    const std::string& species = ctx.string(kSpecies);
    const bool species_ok = species.empty() || species == in->species;
    if (!species_ok) ctx.warn("species '" + species + "' asked, the input is '" + in->species + "': nothing kept");

    std::vector<double> values;
    const bool ranged = !attribute.empty();
    if (ranged) values = attribute_values(ctx, *in, attribute);
    std::vector<std::size_t> keep;
    std::size_t passed = 0;
    for (std::size_t i = 0; i < n && species_ok; ++i) {
        if (use_box) {
            bool inside = true;
            for (std::size_t a = 0; a < 3; ++a) {
                const double x = in->position[a][i];
                inside = inside && x >= bmin[a] && x <= bmax[a];
            }
            if (!inside) continue;
        }
        if (ranged && !(values[i] >= lo && values[i] <= hi)) continue;
        if (passed++ % every == 0) keep.push_back(i);
    }
    ctx.set_output(kCount, static_cast<std::int64_t>(keep.size()));
    ctx.set_output(kParticles, std::make_shared<const Particles>(select(*in, keep)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(ParticleSelect, pf::declare, pf::compute)
