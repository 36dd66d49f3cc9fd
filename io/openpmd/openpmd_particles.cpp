// openPMD particle species into pf::Particles: position + positionOffset in metres, momentum in
// kg m/s, weighting (or Smilei's `weight`), charge and mass (constant or per particle),
// macroWeighted/weightingPower honoured; selection by stride, seeded random subset, box (with
// particle patches when present) and momentum range. See openpmd.hpp.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/value.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "io/openpmd/openpmd_internal.hpp"

namespace pf::opmd {

namespace {

// Which particles to read: a strided range, or an explicit sorted list of indices.
struct Selection {
    bool listed = false;
    hsize_t start = 0, stride = 1, count = 0;
    std::vector<hsize_t> indices;

    std::size_t size() const { return listed ? indices.size() : static_cast<std::size_t>(count); }
    hsize_t at(std::size_t i) const { return listed ? indices[i] : start + i * stride; }
};

Selection list_of(std::vector<hsize_t> v) {
    Selection s;
    s.listed = true;
    s.indices = std::move(v);
    return s;
}

struct Reader {
    hid_t file;
    const fs::path& path;
    std::uint64_t total;

    bool exists(const std::string& p) const { return detail::path_exists(file, p); }

    bool is_constant(const std::string& p) const {
        h5::Handle<H5Oclose> o(H5Oopen(file, p.c_str(), H5P_DEFAULT));
        return o.valid() && h5::has_attribute(o, "value");
    }

    double unit_si(const std::string& p) const {
        h5::Handle<H5Oclose> o(H5Oopen(file, p.c_str(), H5P_DEFAULT));
        return h5::read_double_attribute(o, "unitSI", path).value_or(1.0);
    }

    // Values of a component (dataset or constant) at the selection, times unitSI.
    std::vector<double> read(const std::string& p, const Selection& sel) const {
        const double u = unit_si(p);
        h5::Handle<H5Oclose> o(H5Oopen(file, p.c_str(), H5P_DEFAULT));
        if (!o.valid()) throw h5::file_error(ErrorCode::BadFile, h5::failure("cannot open " + p), path);
        if (h5::has_attribute(o, "value")) {
            const double v = h5::read_double_attribute(o, "value", path).value_or(0.0);
            return std::vector<double>(sel.size(), v * u);
        }
        h5::Dataset d = h5::open_dataset(file, p, path);
        const auto shape = h5::shape_of(d);
        if (shape.size() != 1 || shape[0] != total)
            throw h5::file_error(ErrorCode::BadFile,
                                 p + " has shape " + h5::shape_text(shape) + "; the species has " +
                                     std::to_string(total) + " particles",
                                 path);
        std::vector<double> out(sel.size());
        if (!out.empty()) {
            if (!sel.listed) {
                h5::read_hyperslab(d, H5T_NATIVE_DOUBLE, {sel.start}, {sel.stride}, {sel.count}, out.data(), path);
            } else {
                h5::Dataspace fs_(H5Dget_space(d));
                h5::Dataspace ms(H5Screate_simple(1, std::array<hsize_t, 1>{out.size()}.data(), nullptr));
                if (H5Sselect_elements(fs_, H5S_SELECT_SET, out.size(), sel.indices.data()) < 0 ||
                    H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs_, H5P_DEFAULT, out.data()) < 0)
                    throw h5::file_error(ErrorCode::BadFile, h5::failure("reading " + p + " failed"), path);
            }
        }
        if (u != 1.0)
            for (auto& v : out) v *= u;
        return out;
    }

    // macroWeighted (default 0) and weightingPower (default 0) of a record.
    std::pair<double, double> weighting_of(const std::string& record) const {
        h5::Handle<H5Oclose> o(H5Oopen(file, record.c_str(), H5P_DEFAULT));
        return {h5::read_double_attribute(o, "macroWeighted", path).value_or(0.0),
                h5::read_double_attribute(o, "weightingPower", path).value_or(0.0)};
    }
};

// Turns per-macroparticle values into per-real-particle ones: v / w^p when macroWeighted = 1.
void per_real_particle(std::vector<double>& v, const std::vector<double>& w, std::pair<double, double> mw) {
    if (mw.first != 1.0 || mw.second == 0.0 || w.empty()) return;
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = w[i] != 0 ? v[i] / std::pow(w[i], mw.second) : 0.0;
}

// Particle patches overlapping the box: their index ranges. Empty optional = no usable patches.
std::optional<std::vector<hsize_t>> patch_candidates(const Reader& r, const std::string& species,
                                                     const ParticleRequest& q, std::vector<std::string>& warnings) {
    const std::string pp = species + "/particlePatches";
    if (!r.exists(pp + "/numParticles") || !r.exists(pp + "/numParticlesOffset")) return std::nullopt;
    h5::Dataset nd = h5::open_dataset(r.file, pp + "/numParticles", r.path);
    const auto shape = h5::shape_of(nd);
    if (shape.size() != 1) return std::nullopt;
    Reader pr{r.file, r.path, shape[0]};
    Selection all;
    all.count = shape[0];
    const auto num = pr.read(pp + "/numParticles", all);
    const auto off = pr.read(pp + "/numParticlesOffset", all);
    std::array<std::vector<double>, 3> o, e;
    const char* names[3] = {"x", "y", "z"};
    for (std::size_t a = 0; a < 3; ++a) {
        if (!r.exists(pp + "/offset/" + names[a])) continue;
        o[a] = pr.read(pp + "/offset/" + names[a], all);
        e[a] = pr.read(pp + "/extent/" + names[a], all);
    }
    std::vector<hsize_t> idx;
    std::size_t used = 0;
    for (std::size_t p = 0; p < num.size(); ++p) {
        bool hit = true;
        for (std::size_t a = 0; a < 3 && hit; ++a)
            if (!o[a].empty()) hit = o[a][p] < q.box_max[a] && o[a][p] + e[a][p] >= q.box_min[a];
        if (!hit) continue;
        ++used;
        const auto first = static_cast<hsize_t>(off[p]);
        for (hsize_t i = 0; i < static_cast<hsize_t>(num[p]); ++i) idx.push_back(first + i);
    }
    std::sort(idx.begin(), idx.end());
    warnings.push_back(species + ": box read " + std::to_string(used) + " of " + std::to_string(num.size()) +
                       " particle patches");
    return idx;
}

}  // namespace

ParticleRead read_particles(const Series& series, const SpeciesInfo& sp, const ParticleRequest& q,
                            std::vector<std::string>& warnings) {
    h5::Silence silence;
    h5::File f = h5::open_file(sp.file);
    Reader r{f, sp.file, sp.count};
    const std::string& base = sp.path;
    const FileHeader* header = series.header(sp.file);
    const bool ed_pic = header && header->ed_pic;

    // 1. Candidates: all (strided) or the patches the box touches.
    Selection sel;
    std::optional<std::vector<hsize_t>> patches;
    if (q.use_box && sp.has_patches) patches = patch_candidates(r, base, q, warnings);
    if (patches) {
        std::vector<hsize_t> v;
        for (std::size_t i = 0; i < patches->size(); i += q.stride) v.push_back((*patches)[i]);
        sel = list_of(std::move(v));
    } else {
        sel.stride = std::max<std::uint64_t>(1, q.stride);
        sel.count = sp.count == 0 ? 0 : (sp.count - 1) / sel.stride + 1;
    }
    if (q.random_count > 0 && static_cast<std::size_t>(q.random_count) < sel.size()) {
        std::vector<hsize_t> all(sel.size()), pick;
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = sel.at(i);
        std::mt19937_64 rng(q.seed);
        std::sample(all.begin(), all.end(), std::back_inserter(pick), static_cast<std::size_t>(q.random_count), rng);
        sel = list_of(std::move(pick));  // std::sample keeps the order: still sorted
    }
    const double bytes = static_cast<double>(sel.size()) * 8.0 * static_cast<double>(sp.records.size() + 6);
    if (bytes > q.max_bytes)
        throw UserError(ErrorCode::TooLarge,
                        "reading " + std::to_string(sel.size()) + " particles of " + sp.name + " needs about " +
                            plain_to_string(Value{std::ceil(bytes / 1048576.0)}) + " MiB, over max_memory_mb",
                        ErrorContext{{}, {}, "max_memory_mb", sp.file.string(), "read every k-th or a random subset"});

    ParticleRead out;
    out.total = sp.count;
    out.considered = sel.size();
    Particles& p = out.particles;
    p.species = sp.name;
    const char* axes[3] = {"x", "y", "z"};
    const bool has_offset = r.exists(base + "/positionOffset");
    if (!has_offset) warnings.push_back(base + ": no positionOffset record (required); assumed 0");
    auto positions = [&](const Selection& s) {
        std::array<std::vector<double>, 3> pos;
        for (std::size_t a = 0; a < 3; ++a) {
            const std::string c = base + "/position/" + axes[a];
            if (!r.exists(c)) {  // 1D / 2D species: the missing axes sit at 0
                pos[a].assign(s.size(), 0.0);
                continue;
            }
            pos[a] = r.read(c, s);
            const std::string oc = base + "/positionOffset/" + axes[a];
            if (has_offset && r.exists(oc)) {
                const auto off = r.read(oc, s);
                for (std::size_t i = 0; i < off.size(); ++i) pos[a][i] += off[i];
            }
        }
        return pos;
    };
    const std::string weight_record = r.exists(base + "/weighting") ? "weighting" : r.exists(base + "/weight") ? "weight" : "";
    if (weight_record == "weight")
        warnings.push_back(base + ": weighting read from the record 'weight' (the standard name is 'weighting')");
    auto weights = [&](const Selection& s) {
        return weight_record.empty() ? std::vector<double>() : r.read(base + "/" + weight_record, s);
    };
    auto momenta = [&](const Selection& s, const std::vector<double>& w) {
        std::array<std::vector<double>, 3> m;
        const auto mw = r.weighting_of(base + "/momentum");
        for (std::size_t a = 0; a < 3; ++a) {
            const std::string c = base + "/momentum/" + axes[a];
            m[a] = r.exists(c) ? r.read(c, s) : std::vector<double>(s.size(), 0.0);
            per_real_particle(m[a], w, mw);
        }
        return m;
    };
    const bool has_momentum = r.exists(base + "/momentum");
    if (ed_pic && has_momentum) {
        h5::Handle<H5Oclose> o(H5Oopen(f, (base + "/momentum").c_str(), H5P_DEFAULT));
        if (!h5::has_attribute(o, "macroWeighted"))
            warnings.push_back(base + "/momentum: no macroWeighted (ED-PIC requires it); assumed 0 (per real particle)");
    }

    // 2. Position (and momentum) of the candidates; filter by box and momentum range.
    auto pos = positions(sel);
    auto w = weights(sel);
    std::array<std::vector<double>, 3> mom;
    if (has_momentum) mom = momenta(sel, w);
    std::vector<std::size_t> keep;
    for (std::size_t i = 0; i < sel.size(); ++i) {
        bool ok = true;
        for (std::size_t a = 0; a < 3 && ok; ++a) {
            if (q.use_box) ok = pos[a][i] >= q.box_min[a] && pos[a][i] <= q.box_max[a];
            if (ok && q.use_momentum)
                ok = has_momentum && mom[a][i] >= q.momentum_min[a] && mom[a][i] <= q.momentum_max[a];
        }
        if (ok) keep.push_back(i);
    }
    auto compact = [&](std::vector<double>& v) {
        if (v.empty() || keep.size() == v.size()) return;
        std::vector<double> c(keep.size());
        for (std::size_t i = 0; i < keep.size(); ++i) c[i] = v[keep[i]];
        v = std::move(c);
    };
    Selection kept = sel;
    if (keep.size() != sel.size()) {
        std::vector<hsize_t> v(keep.size());
        for (std::size_t i = 0; i < keep.size(); ++i) v[i] = sel.at(keep[i]);
        kept = list_of(std::move(v));
    }
    for (std::size_t a = 0; a < 3; ++a) {
        compact(pos[a]);
        compact(mom[a]);
    }
    compact(w);
    p.position = std::move(pos);
    if (has_momentum) {
        p.attributes["px"] = {std::move(mom[0]), "kg m/s"};
        p.attributes["py"] = {std::move(mom[1]), "kg m/s"};
        p.attributes["pz"] = {std::move(mom[2]), "kg m/s"};
    }
    if (!weight_record.empty()) {
        p.attributes["weight"] = {w, ""};
    } else {
        warnings.push_back(base + ": no weighting record; weight 1 assumed");
        p.attributes["weight"] = {std::vector<double>(kept.size(), 1.0), ""};
    }

    // 3. Charge, mass and any other scalar record, at the kept particles only.
    auto scalar_quantity = [&](const std::string& name, const char* unit, double& common) {
        const std::string rec = base + "/" + name;
        if (!r.exists(rec)) {
            warnings.push_back(base + ": no '" + name + "' record; " + name + " set to 0");
            common = 0.0;
            return;
        }
        std::vector<double> v = r.read(rec, kept);
        per_real_particle(v, w, r.weighting_of(rec));
        const bool uniform = std::all_of(v.begin(), v.end(), [&](double x) { return x == v.front(); });
        common = v.empty() ? (r.is_constant(rec) ? r.read(rec, list_of({0})).front() : 0.0) : v.front();
        if (!uniform) {
            warnings.push_back(base + ": " + name + " varies per particle; see attribute '" + name + "'");
            common = 0.0;
        }
        if (!r.is_constant(rec)) p.attributes[name] = {std::move(v), unit};
    };
    scalar_quantity("charge", "C", p.charge);
    scalar_quantity("mass", "kg", p.mass);
    for (const auto& rec : sp.records) {
        if (rec == "position" || rec == "positionOffset" || rec == "momentum" || rec == "charge" || rec == "mass" ||
            rec == weight_record)
            continue;
        const std::string path = base + "/" + rec;
        h5::Handle<H5Oclose> o(H5Oopen(f, path.c_str(), H5P_DEFAULT));
        H5O_info_t info{};
        H5Oget_info_by_name2(f, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT);
        if (info.type == H5O_TYPE_DATASET || h5::has_attribute(o, "value")) {
            p.attributes[rec] = {r.read(path, kept), ""};
        } else {  // vector records other than position/momentum: one attribute per component
            h5::Group g(H5Gopen2(f, path.c_str(), H5P_DEFAULT));
            for (const auto& c : h5::children(g)) p.attributes[rec + "_" + c.name] = {r.read(path + "/" + c.name, kept), ""};
        }
    }
    return out;
}

}  // namespace pf::opmd
