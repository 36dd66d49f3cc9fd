// openPMD series: root attributes, iterations (groupBased, fileBased files, folders), record
// listing. See openpmd.hpp.
#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "io/openpmd/openpmd_internal.hpp"

namespace pf::opmd {

const FileHeader* Series::header(const fs::path& file) const {
    for (const auto& h : files)
        if (h.file == file) return &h;
    return nullptr;
}

const ComponentInfo* MeshInfo::find(const std::string& component) const {
    for (const auto& c : components)
        if (c.name == component) return &c;
    return nullptr;
}

namespace detail {

std::optional<std::string> text(hid_t obj, const std::string& name, const fs::path& file, Notes& notes) {
    bool unterminated = false;
    auto v = h5::read_text_attribute(obj, name, file, &unterminated);
    if (unterminated) notes.unterminated.insert(name);
    return v;
}

std::optional<std::vector<std::string>> texts(hid_t obj, const std::string& name, const fs::path& file, Notes& notes) {
    bool unterminated = false;
    auto v = h5::read_string_array_attribute(obj, name, file, &unterminated);
    if (unterminated) notes.unterminated.insert(name);
    return v;
}

void flush_notes(const Notes& notes, const fs::path& file, std::vector<std::string>& warnings) {
    if (notes.unterminated.empty()) return;
    std::string names;
    for (const auto& n : notes.unterminated) names += (names.empty() ? "" : ", ") + n;
    warnings.push_back(file.filename().string() + ": string attribute(s) " + names +
                       " fill their fixed size without the NUL terminator their type declares; read all bytes as "
                       "the text");
}

std::string join_path(const std::string& group, const std::string& relative) {
    std::string r = relative;
    while (r.size() >= 2 && r.compare(0, 2, "./") == 0) r.erase(0, 2);
    if (r == "." || r.empty()) return group;
    while (!r.empty() && r.back() == '/') r.pop_back();
    return group + "/" + r;
}

bool is_group(hid_t file, const std::string& path) {
    H5O_info_t info{};
    return path_exists(file, path) &&
           H5Oget_info_by_name2(file, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) >= 0 &&
           info.type == H5O_TYPE_GROUP;
}

bool path_exists(hid_t file, const std::string& path) {
    // H5Lexists needs every intermediate link to exist: check them one by one.
    std::string so_far;
    std::stringstream ss(path);
    std::string part;
    while (std::getline(ss, part, '/')) {
        if (part.empty()) continue;
        so_far += "/" + part;
        if (H5Lexists(file, so_far.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    return true;
}

}  // namespace detail

using detail::Notes;

namespace {

// Reads and checks the root attributes of one file.
FileHeader read_header(hid_t f, const fs::path& file, std::vector<std::string>& warnings) {
    Notes notes;
    FileHeader h;
    h.file = file;
    auto version = detail::text(f, "openPMD", file, notes);
    if (!version)
        throw h5::file_error(ErrorCode::BadFile, "not an openPMD file: the root group has no 'openPMD' attribute",
                             file);
    h.version = *version;
    const std::string major = h.version.substr(0, h.version.find('.'));
    if (major != "1" && major != "2")
        throw h5::file_error(ErrorCode::BadFile,
                             "unknown openPMD major version '" + h.version + "' (this reader knows 1.x and the 2.0 "
                             "draft)",
                             file);
    if (major == "2")
        warnings.push_back(file.filename().string() + ": openPMD " + h.version +
                           " (unreleased 2.0 draft) read with the 1.1.0 rules plus the draft's defaults");
    if (h5::has_attribute(f, "openPMDextension")) {
        h5::Attribute a(H5Aopen(f, "openPMDextension", H5P_DEFAULT));
        h5::Datatype t(H5Aget_type(a));
        if (H5Tget_class(t) == H5T_STRING) {
            h.extension = detail::text(f, "openPMDextension", file, notes).value_or("");
            h.ed_pic = h.extension.find("ED-PIC") != std::string::npos;
        } else {
            const double mask = h5::read_double_attribute(f, "openPMDextension", file).value_or(0);
            h.extension = std::to_string(static_cast<std::uint64_t>(mask));
            h.ed_pic = (static_cast<std::uint64_t>(mask) & 1u) != 0;
            if (h.ed_pic) h.extension += " (ED-PIC)";
        }
    } else if (major == "1") {
        warnings.push_back(file.filename().string() + ": no 'openPMDextension' attribute (required in 1.x); assumed 0 "
                                                      "(base standard only)");
        h.extension = "0";
    }
    h.base_path = detail::text(f, "basePath", file, notes).value_or("");
    if (h.base_path.empty()) {
        warnings.push_back(file.filename().string() + ": no 'basePath' attribute; assumed \"/data/%T/\"");
        h.base_path = "/data/%T/";
    }
    if (h.base_path.find("%T") == std::string::npos)
        throw h5::file_error(ErrorCode::BadFile, "basePath '" + h.base_path + "' has no %T", file);
    h.meshes_path = detail::text(f, "meshesPath", file, notes);
    h.particles_path = detail::text(f, "particlesPath", file, notes);
    if (major == "1" && h.version < "1.1" && !h.meshes_path)
        warnings.push_back(file.filename().string() + ": openPMD " + h.version +
                           " requires 'meshesPath'; absent, so no meshes are assumed");
    h.encoding = detail::text(f, "iterationEncoding", file, notes).value_or("");
    h.format = detail::text(f, "iterationFormat", file, notes).value_or("");
    if (h.encoding.empty()) {
        h.encoding = h.format.find('/') == std::string::npos && !h.format.empty() ? "fileBased" : "groupBased";
        warnings.push_back(file.filename().string() + ": no 'iterationEncoding' attribute; assumed " + h.encoding);
    } else if (h.encoding != "fileBased" && h.encoding != "groupBased" && h.encoding != "variableBased") {
        throw h5::file_error(ErrorCode::BadFile, "unknown iterationEncoding '" + h.encoding + "'", file);
    }
    h.software = detail::text(f, "software", file, notes).value_or("");
    detail::flush_notes(notes, file, warnings);
    return h;
}

// The iteration groups of a file: children of basePath's parent whose names are numbers
// (zero-padded names like 0000000544 included).
std::vector<Iteration> read_iterations(hid_t f, const FileHeader& h, std::vector<std::string>& warnings) {
    const std::string prefix = h.base_path.substr(0, h.base_path.find("%T"));
    std::string parent = prefix;
    while (parent.size() > 1 && parent.back() == '/') parent.pop_back();
    std::vector<Iteration> out;
    if (!detail::is_group(f, parent)) {
        warnings.push_back(h.file.filename().string() + ": no group " + parent + " (from basePath " + h.base_path +
                           "); the file holds no iterations");
        return out;
    }
    h5::Group g(H5Gopen2(f, parent.c_str(), H5P_DEFAULT));
    static const std::regex digits("[0-9]+");
    for (const auto& c : h5::children(g)) {
        if (!c.is_group || !std::regex_match(c.name, digits)) continue;
        Iteration it;
        it.number = std::stoull(c.name);
        const std::string group = parent + "/" + c.name;
        it.locations.push_back(Location{h.file, group});
        h5::Group ig(H5Gopen2(f, group.c_str(), H5P_DEFAULT));
        it.time = h5::read_double_attribute(ig, "time", h.file).value_or(std::nan(""));
        auto unit = h5::read_double_attribute(ig, "timeUnitSI", h.file);
        if (!unit && !std::isnan(it.time))
            warnings.push_back(h.file.filename().string() + ": iteration " + c.name +
                               " has no 'timeUnitSI'; assumed 1 (time in seconds)");
        it.time_unit_si = unit.value_or(1.0);
        it.time_si = it.time * it.time_unit_si;
        out.push_back(std::move(it));
    }
    return out;
}

bool looks_like_hdf5_name(const fs::path& p) {
    const std::string e = p.extension().string();
    return e == ".h5" || e == ".hdf5" || e == ".he5";
}

// Adds one file's iterations, merging those already present (same number, other file).
void merge(std::vector<Iteration>& all, std::vector<Iteration> more) {
    for (auto& it : more) {
        auto found = std::find_if(all.begin(), all.end(), [&](const Iteration& a) { return a.number == it.number; });
        if (found == all.end()) {
            all.push_back(std::move(it));
            continue;
        }
        found->locations.insert(found->locations.end(), it.locations.begin(), it.locations.end());
        if (std::isnan(found->time_si)) {
            found->time = it.time;
            found->time_unit_si = it.time_unit_si;
            found->time_si = it.time_si;
        }
    }
}

void add_file(Series& s, const fs::path& file, std::optional<std::uint64_t> number_from_name) {
    h5::File f = h5::open_file(file);
    FileHeader h = read_header(f, file, s.warnings);
    auto its = read_iterations(f, h, s.warnings);
    if (number_from_name) {
        if (its.size() != 1 || its[0].number != *number_from_name) {
            std::string found;
            for (const auto& it : its) found += (found.empty() ? "" : ", ") + std::to_string(it.number);
            if (its.size() == 1)
                s.warnings.push_back(file.filename().string() + ": file name says iteration " +
                                     std::to_string(*number_from_name) + " but the file holds " + found +
                                     "; used the file's");
            else
                throw h5::file_error(ErrorCode::BadFile,
                                     "a fileBased file must hold one iteration; found " +
                                         (found.empty() ? std::string("none") : found),
                                     file);
        }
    }
    s.files.push_back(std::move(h));
    merge(s.iterations, std::move(its));
}

}  // namespace

Series open_series(const fs::path& source) {
    Series s;
    s.source = source.string();
    std::error_code ec;
    const std::string name = source.filename().string();
    const auto t = name.find("%T");
    if (t != std::string::npos) {  // a fileBased pattern
        const fs::path dir = source.parent_path().empty() ? fs::path(".") : source.parent_path();
        if (!fs::is_directory(dir, ec))
            throw h5::file_error(ErrorCode::FileNotFound, "no folder " + dir.string() + " for the pattern", source);
        const std::string before = name.substr(0, t), after = name.substr(t + 2);
        std::vector<std::pair<std::uint64_t, fs::path>> matches;
        for (const auto& e : fs::directory_iterator(dir, ec)) {
            const std::string n = e.path().filename().string();
            if (n.size() <= before.size() + after.size() || n.compare(0, before.size(), before) != 0 ||
                n.compare(n.size() - after.size(), after.size(), after) != 0)
                continue;
            const std::string mid = n.substr(before.size(), n.size() - before.size() - after.size());
            if (mid.empty() || !std::all_of(mid.begin(), mid.end(), [](char c) { return c >= '0' && c <= '9'; }))
                continue;
            matches.emplace_back(std::stoull(mid), e.path());
        }
        if (matches.empty())
            throw h5::file_error(ErrorCode::FileNotFound, "no file matches the pattern (%T = iteration number)",
                                 source);
        std::sort(matches.begin(), matches.end());
        for (const auto& [n, p] : matches) add_file(s, p, n);
    } else if (fs::is_directory(source, ec)) {
        std::vector<fs::path> files;
        for (const auto& e : fs::directory_iterator(source, ec))
            if (e.is_regular_file() && looks_like_hdf5_name(e.path())) files.push_back(e.path());
        std::sort(files.begin(), files.end());
        for (const auto& p : files) {
            h5::Silence silence;
            h5::File f;
            try {
                f = h5::open_file(p);
            } catch (const UserError&) {
                s.warnings.push_back(p.filename().string() + ": not readable as HDF5; skipped");
                continue;
            }
            if (!h5::has_attribute(f, "openPMD")) {
                s.warnings.push_back(p.filename().string() + ": not an openPMD file; skipped");
                continue;
            }
            f.reset();
            add_file(s, p, std::nullopt);
        }
        if (s.files.empty())
            throw h5::file_error(ErrorCode::FileNotFound, "the folder holds no openPMD HDF5 file (.h5, .hdf5)", source);
    } else {
        add_file(s, source, std::nullopt);
    }
    std::sort(s.iterations.begin(), s.iterations.end(),
              [](const Iteration& a, const Iteration& b) { return a.number < b.number; });
    if (s.iterations.empty())
        throw h5::file_error(ErrorCode::BadFile, "the series holds no iteration", source);
    return s;
}

const Iteration& select_iteration(const Series& series, SelectBy by, std::int64_t number, std::int64_t index,
                                  double time_s) {
    const auto& its = series.iterations;
    std::string list;
    for (std::size_t i = 0; i < its.size() && i < 30; ++i) list += (i ? ", " : "") + std::to_string(its[i].number);
    if (its.size() > 30) list += ", ...";
    const ErrorContext where{{}, {}, {}, series.source, {}};
    switch (by) {
        case SelectBy::Iteration:
            for (const auto& it : its)
                if (number >= 0 && it.number == static_cast<std::uint64_t>(number)) return it;
            throw UserError(ErrorCode::BadParameter,
                            "no iteration " + std::to_string(number) + " in the series (iterations: " + list + ")",
                            where);
        case SelectBy::Index: {
            const auto n = static_cast<std::int64_t>(its.size());
            const std::int64_t i = index < 0 ? n + index : index;
            if (i < 0 || i >= n)
                throw UserError(ErrorCode::BadParameter,
                                "iteration index " + std::to_string(index) + " is outside the " + std::to_string(n) +
                                    " iteration(s) (" + list + "; negative counts from the end)",
                                where);
            return its[static_cast<std::size_t>(i)];
        }
        case SelectBy::Time: {
            const Iteration* best = nullptr;
            for (const auto& it : its)
                if (!std::isnan(it.time_si) &&
                    (!best || std::abs(it.time_si - time_s) < std::abs(best->time_si - time_s)))
                    best = &it;
            if (!best)
                throw UserError(ErrorCode::BadParameter, "no iteration has a time attribute; select by iteration",
                                where);
            return *best;
        }
    }
    throw UserError(ErrorCode::BadParameter, "unknown selection", where);
}

namespace {

std::optional<UnitDimension> read_dimension(hid_t obj, const fs::path& file) {
    auto v = h5::read_number_array_attribute(obj, "unitDimension", file);
    if (!v) return std::nullopt;
    if (v->size() != 7)
        throw h5::file_error(ErrorCode::BadFile,
                             "unitDimension holds " + std::to_string(v->size()) + " numbers; openPMD has 7", file);
    UnitDimension d;
    std::copy(v->begin(), v->end(), d.exponents.begin());
    return d;
}

// One component: a dataset or a constant group. `spatial` = the number of spatial axes.
ComponentInfo read_component(hid_t f, const std::string& path, const std::string& name, bool reverse,
                             std::vector<std::string>& warnings, const fs::path& file, bool warn_unit) {
    ComponentInfo c;
    c.name = name;
    c.path = path;
    H5O_info_t info{};
    H5Oget_info_by_name2(f, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT);
    h5::Handle<H5Oclose> obj(H5Oopen(f, path.c_str(), H5P_DEFAULT));
    if (!obj.valid()) throw h5::file_error(ErrorCode::BadFile, h5::failure("cannot open " + path), file);
    if (info.type == H5O_TYPE_DATASET) {
        h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
        for (hsize_t x : h5::shape_of(d)) c.shape.push_back(x);
        std::string what;
        auto t = h5::numeric_type(d, &what);
        if (!t) throw h5::file_error(ErrorCode::BadFile, path + " holds " + what + " data, not numbers", file);
        c.dtype = t->name;
        c.bytes = t->bytes;
    } else {
        auto value = h5::read_double_attribute(obj, "value", file);
        auto shape = h5::read_number_array_attribute(obj, "shape", file);
        if (!value || !shape)
            throw h5::file_error(ErrorCode::BadFile,
                                 path + " is a group but not a constant record component (needs attributes 'value' "
                                        "and 'shape')",
                                 file);
        c.constant = true;
        c.value = *value;
        c.dtype = "constant";
        for (double x : *shape) c.shape.push_back(static_cast<std::uint64_t>(x));
        if (reverse) std::reverse(c.shape.begin(), c.shape.end());  // listed in the Fortran order
    }
    auto unit = h5::read_double_attribute(obj, "unitSI", file);
    if (!unit && warn_unit) warnings.push_back(path + ": no 'unitSI'; assumed 1");
    c.unit_si = unit.value_or(1.0);
    if (auto p = h5::read_number_array_attribute(obj, "position", file)) {
        c.position = *p;
        if (reverse) std::reverse(c.position.begin(), c.position.end());
    }
    return c;
}

std::vector<double> numbers_or_throw(hid_t obj, const std::string& name, const std::string& path,
                                     const fs::path& file) {
    auto v = h5::read_number_array_attribute(obj, name, file);
    if (!v) throw h5::file_error(ErrorCode::BadFile, "mesh record " + path + " lacks the required attribute '" + name + "'", file);
    return *v;
}

// A mesh record at `path` (dataset = scalar record, group = vector record or constant scalar).
// draft2: an openPMD 2.0 file, where dataOrder is gone and unitSI may be absent (no warnings).
MeshInfo read_mesh(hid_t f, const std::string& path, const std::string& name, const fs::path& file,
                   std::vector<std::string>& warnings, bool draft2) {
    Notes notes;
    MeshInfo m;
    m.name = name;
    m.file = file;
    m.path = path;
    h5::Handle<H5Oclose> obj(H5Oopen(f, path.c_str(), H5P_DEFAULT));
    H5O_info_t info{};
    H5Oget_info_by_name2(f, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT);
    m.geometry = detail::text(obj, "geometry", file, notes).value_or("");
    if (m.geometry.empty()) {
        warnings.push_back(path + ": no 'geometry'; assumed cartesian");
        m.geometry = "cartesian";
    }
    m.geometry_parameters = detail::text(obj, "geometryParameters", file, notes).value_or("");
    auto order = detail::text(obj, "dataOrder", file, notes);
    if (!order && !draft2)
        warnings.push_back(path + ": no 'dataOrder'; assumed \"C\" (slowest axis first, as in openPMD 2.0)");
    m.data_order = order.value_or("C");
    if (m.data_order != "C" && m.data_order != "F")
        throw h5::file_error(ErrorCode::BadFile, path + ": dataOrder '" + m.data_order + "' is neither C nor F", file);
    const bool reverse = m.data_order == "F";
    auto labels = detail::texts(obj, "axisLabels", file, notes);
    if (!labels)
        throw h5::file_error(ErrorCode::BadFile, "mesh record " + path + " lacks the required attribute 'axisLabels'", file);
    m.file_labels = *labels;
    m.axis_labels = *labels;
    m.grid_spacing = numbers_or_throw(obj, "gridSpacing", path, file);
    m.grid_global_offset = numbers_or_throw(obj, "gridGlobalOffset", path, file);
    if (reverse) {
        std::reverse(m.axis_labels.begin(), m.axis_labels.end());
        std::reverse(m.grid_spacing.begin(), m.grid_spacing.end());
        std::reverse(m.grid_global_offset.begin(), m.grid_global_offset.end());
    }
    auto unit = h5::read_number_array_attribute(obj, "gridUnitSI", file);
    if (!unit) warnings.push_back(path + ": no 'gridUnitSI'; assumed 1 (metres)");
    if (unit && unit->size() > 1) {  // 2.0 draft: one per axis; we need them equal
        for (double u : *unit)
            if (u != (*unit)[0])
                throw h5::file_error(ErrorCode::BadFile, path + ": gridUnitSI differs between axes (not supported)", file);
    }
    m.grid_unit_si = unit && !unit->empty() ? (*unit)[0] : 1.0;
    m.dimension = read_dimension(obj, file);
    if (!m.dimension) warnings.push_back(path + ": no 'unitDimension'; the field's dimension stays unknown");
    const std::size_t n = m.axis_labels.size();
    if (m.grid_spacing.size() != n || m.grid_global_offset.size() != n)
        throw h5::file_error(ErrorCode::BadFile,
                             path + ": axisLabels (" + std::to_string(n) + "), gridSpacing (" +
                                 std::to_string(m.grid_spacing.size()) + ") and gridGlobalOffset (" +
                                 std::to_string(m.grid_global_offset.size()) + ") differ in length",
                             file);
    const bool constant_scalar = info.type == H5O_TYPE_GROUP && h5::has_attribute(obj, "value");
    if (info.type == H5O_TYPE_DATASET || constant_scalar) {
        m.scalar = true;
        m.components.push_back(read_component(f, path, "", reverse, warnings, file, !draft2));
    } else {
        m.scalar = false;
        h5::Group g(H5Gopen2(f, path.c_str(), H5P_DEFAULT));
        for (const auto& c : h5::children(g))
            m.components.push_back(read_component(f, path + "/" + c.name, c.name, reverse, warnings, file, !draft2));
        if (m.components.empty()) throw h5::file_error(ErrorCode::BadFile, "vector record " + path + " has no component", file);
    }
    const std::size_t rank = n + (m.geometry == "thetaMode" ? 1 : 0);
    for (const auto& c : m.components) {
        if (c.shape.size() != rank)
            throw h5::file_error(ErrorCode::BadFile,
                                 c.path + " has shape " + h5::shape_text({c.shape.begin(), c.shape.end()}) + " but " +
                                     std::to_string(n) + " axisLabels" +
                                     (m.geometry == "thetaMode" ? " (+ the mode axis)" : ""),
                                 file);
        if (c.shape != m.components[0].shape)
            throw h5::file_error(ErrorCode::BadFile, "components of " + path + " differ in shape", file);
    }
    detail::flush_notes(notes, file, warnings);
    return m;
}

bool looks_like_mesh(hid_t f, const std::string& path) {
    h5::Handle<H5Oclose> obj(H5Oopen(f, path.c_str(), H5P_DEFAULT));
    return obj.valid() && (h5::has_attribute(obj, "axisLabels") || h5::has_attribute(obj, "geometry") ||
                           h5::has_attribute(obj, "gridSpacing"));
}

}  // namespace

std::vector<MeshInfo> list_meshes(const Series& series, const Iteration& it, std::vector<std::string>& warnings) {
    std::vector<MeshInfo> out;
    for (const auto& loc : it.locations) {
        const FileHeader* h = series.header(loc.file);
        if (!h || !h->meshes_path) continue;
        h5::File f = h5::open_file(loc.file);
        const std::string group = detail::join_path(loc.group, *h->meshes_path);
        if (!detail::is_group(f, group)) {
            warnings.push_back(loc.file.filename().string() + ": meshesPath \"" + *h->meshes_path +
                               "\" names no group in " + loc.group + "; assumed this file has no meshes there");
            continue;
        }
        const bool here = group == loc.group;  // meshesPath "." (Smilei): skip what is not a mesh
        h5::Group g(H5Gopen2(f, group.c_str(), H5P_DEFAULT));
        for (const auto& c : h5::children(g)) {
            const std::string path = group + "/" + c.name;
            if (here && !looks_like_mesh(f, path)) continue;
            if (h->particles_path && detail::join_path(loc.group, *h->particles_path) == path) continue;
            out.push_back(read_mesh(f, path, c.name, loc.file, warnings, h->version.rfind("2.", 0) == 0));
        }
    }
    return out;
}

std::vector<SpeciesInfo> list_species(const Series& series, const Iteration& it, std::vector<std::string>& warnings) {
    std::vector<SpeciesInfo> out;
    for (const auto& loc : it.locations) {
        const FileHeader* h = series.header(loc.file);
        if (!h || !h->particles_path) continue;
        h5::File f = h5::open_file(loc.file);
        const std::string group = detail::join_path(loc.group, *h->particles_path);
        if (!detail::is_group(f, group)) {
            warnings.push_back(loc.file.filename().string() + ": particlesPath \"" + *h->particles_path +
                               "\" names no group in " + loc.group + "; assumed this file has no particles there");
            continue;
        }
        h5::Group g(H5Gopen2(f, group.c_str(), H5P_DEFAULT));
        for (const auto& c : h5::children(g)) {
            if (!c.is_group) continue;
            SpeciesInfo s;
            s.name = c.name;
            s.file = loc.file;
            s.path = group + "/" + c.name;
            h5::Group sg(H5Gopen2(f, s.path.c_str(), H5P_DEFAULT));
            for (const auto& r : h5::children(sg)) {
                if (r.name == "particlePatches") {
                    s.has_patches = true;
                    continue;
                }
                s.records.push_back(r.name);
            }
            if (std::find(s.records.begin(), s.records.end(), "position") == s.records.end()) {
                warnings.push_back(s.path + ": no 'position' record; not a particle species, skipped");
                continue;
            }
            auto pos = read_component(f, s.path + "/position/x", "x", false, warnings, loc.file, false);
            s.count = pos.shape.empty() ? 0 : pos.shape[0];
            out.push_back(std::move(s));
        }
    }
    return out;
}

std::string inspect_text(const fs::path& source) {
    h5::Silence silence;
    Series s = open_series(source);
    std::ostringstream o;
    o << "openPMD series " << source.string() << "\n";
    for (const auto& h : s.files)
        o << "  file " << h.file.string() << ": openPMD " << h.version << ", extension " << h.extension << ", "
          << h.encoding << (h.format.empty() ? "" : " (" + h.format + ")") << ", basePath " << h.base_path
          << ", meshesPath " << h.meshes_path.value_or("(none)") << ", particlesPath "
          << h.particles_path.value_or("(none)") << (h.software.empty() ? "" : ", software " + h.software) << "\n";
    o << "  " << s.iterations.size() << " iteration(s)\n";
    std::vector<std::string> warnings = s.warnings;
    for (std::size_t i = 0; i < s.iterations.size(); ++i) {
        const Iteration& it = s.iterations[i];
        char t[96];
        std::snprintf(t, sizeof t, "time %.6g s", it.time_si);
        o << "  iteration " << it.number << " (index " << i << "): " << (std::isnan(it.time_si) ? "no time" : t) << "\n";
        for (const auto& m : list_meshes(s, it, warnings)) {
            const auto& shape = m.components[0].shape;
            o << "    mesh " << m.name << (m.scalar ? " (scalar)" : " (vector:");
            if (!m.scalar)
                for (const auto& c : m.components) o << " " << c.name << (c.constant ? "=const" : "");
            if (!m.scalar) o << ")";
            o << " " << h5::shape_text({shape.begin(), shape.end()}) << " " << m.components[0].dtype << ", "
              << m.geometry << (m.geometry_parameters.empty() ? "" : " " + m.geometry_parameters) << ", dataOrder "
              << m.data_order << ", axisLabels [";
            for (std::size_t a = 0; a < m.file_labels.size(); ++a) o << (a ? "," : "") << m.file_labels[a];
            o << "], spacing [";
            for (std::size_t a = 0; a < m.file_labels.size(); ++a) {
                const std::size_t k = m.data_order == "F" ? m.file_labels.size() - 1 - a : a;
                char b[32];
                std::snprintf(b, sizeof b, "%.6g", m.grid_spacing[k] * m.grid_unit_si);
                o << (a ? "," : "") << b;
            }
            o << "] m, " << (m.dimension ? dimension_text(*m.dimension) : std::string("no unitDimension"));
            if (m.scalar) {
                char b[32];
                std::snprintf(b, sizeof b, "%.6g", m.components[0].unit_si);
                o << ", unitSI " << b;
            }
            o << "\n";
        }
        for (const auto& sp : list_species(s, it, warnings)) {
            o << "    species " << sp.name << ": " << sp.count << " particles, records";
            for (const auto& r : sp.records) o << " " << r;
            o << (sp.has_patches ? ", particlePatches" : "") << "\n";
        }
    }
    std::set<std::string> seen;
    for (const auto& w : warnings)
        if (seen.insert(w).second) o << "  warning: " << w << "\n";
    return o.str();
}

}  // namespace pf::opmd
