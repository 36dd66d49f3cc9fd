// WriteOpenPMD: writes fields and vector fields (e.g. the derived potential V and field E) as
// one iteration of a valid openPMD 1.1.0 series (HDF5), so that openPMD-viewer, openPMD-api and
// ReadOpenPMDMesh can open them. Cartesian meshes, dataOrder C, axisLabels (x, y, z), SI units
// (unitSI = gridUnitSI = timeUnitSI = 1), unitDimension from the field's dimension (0 and a
// warning when unknown), position 0 with the origin as gridGlobalOffset; vector fields are
// vector records x/y/z. A name with %T makes a fileBased series file (%T = the iteration);
// otherwise groupBased. The file is replaced atomically. Reading back gives the same samples,
// grid and dimension exactly.
#include <cctype>
#include <cmath>
#include <set>

#include "core/atomic_file.hpp"
#include "core/node_type.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "nodes/common/node_errors.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kField = "field";
constexpr const char* kField2 = "field2";
constexpr const char* kVector = "vector";
constexpr const char* kVector2 = "vector2";
constexpr const char* kFile = "file";
constexpr const char* kIteration = "iteration";
constexpr const char* kTime = "time";

std::string name_key(const char* input) { return std::string(input) + "_name"; }

NodeDecl declare() {
    NodeDecl d;
    d.type = "WriteOpenPMD";
    d.label = "Write openPMD";
    d.category = "Writers";
    d.doc = "Writes fields and vector fields as one iteration of an openPMD 1.1.0 series (HDF5, SI, unitDimension).";
    d.inputs = {optional_port(kField, ValueType::ScalarField3D, "a scalar field, written as a scalar mesh record"),
                optional_port(kField2, ValueType::ScalarField3D, "a second scalar field"),
                optional_port(kVector, ValueType::VectorField3D, "a vector field, written as a vector record x, y, z"),
                optional_port(kVector2, ValueType::VectorField3D, "a second vector field")};
    d.outputs = {port(kFile, ValueType::String, "absolute path of the file written")};
    d.params = {path_param(kFile, "fields_openpmd.h5", FileRole::Output,
                           "file to write (relative paths: in the output folder); %T in the name = the iteration, "
                           "making a fileBased series")};
    for (const char* input : {kField, kField2, kVector, kVector2})
        d.params.push_back(string_param(name_key(input), "",
                                        std::string("record name for ") + input +
                                            "; empty = the data's own name (letters, digits and _ kept)"));
    d.params.push_back(integer_param(kIteration, -1, -1, std::nullopt,
                                     "iteration number written; -1 = the inputs' openPMD iteration (metadata), else 0"));
    d.params.push_back(number_param(kTime, -1, -1, std::nullopt, "s",
                                    "time written; -1 = the inputs' openPMD time (metadata), else 0"));
    d.cacheable = false;
    return d;
}

std::string sanitize(const std::string& s) {
    std::string out;
    for (char c : s)
        out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
    return out.empty() ? "field" : out;
}

const FieldMetadata* metadata_of(const ComputeContext& ctx, const char* input) {
    if (auto s = ctx.optional_input<ScalarField3D>(input)) return &s->metadata();
    if (auto v = ctx.optional_input<VectorField3D>(input)) return &v->metadata();
    return nullptr;
}

void compute(ComputeContext& ctx) {
    h5::Silence silence;
    std::vector<opmd::WriteRecord> records;
    std::set<std::string> taken;
    std::int64_t iteration = ctx.integer(kIteration);
    double time = ctx.number(kTime);
    for (const char* input : {kField, kField2, kVector, kVector2}) {
        opmd::WriteRecord r;
        r.scalar = ctx.optional_input<ScalarField3D>(input);
        r.vector = ctx.optional_input<VectorField3D>(input);
        if (!r.scalar && !r.vector) continue;
        const std::string own = r.scalar ? r.scalar->name() : r.vector->name();
        const std::string& given = ctx.string(name_key(input));
        r.name = sanitize(given.empty() ? own : given);
        if (!taken.insert(r.name).second) {
            if (!given.empty())
                throw ctx.error(ErrorCode::BadParameter, name_key(input), "record name '" + r.name + "' is used twice");
            r.name = input;
            if (!taken.insert(r.name).second)
                throw ctx.error(ErrorCode::BadParameter, name_key(input), "record name '" + r.name + "' is used twice");
        }
        const FieldMetadata* meta = metadata_of(ctx, input);
        if (iteration < 0 && meta && meta->attributes.count("openpmd.iteration"))
            iteration = std::stoll(meta->attributes.at("openpmd.iteration"));
        if (time < 0 && meta && meta->attributes.count("openpmd.time_si")) {
            const double t = std::strtod(meta->attributes.at("openpmd.time_si").c_str(), nullptr);
            if (std::isfinite(t)) time = t;
        }
        records.push_back(std::move(r));
    }
    if (records.empty())
        throw ctx.error(ErrorCode::BadInput, kField, "nothing to write: connect at least one of field, field2, vector, vector2");
    if (iteration < 0) iteration = 0;
    if (time < 0) time = 0;
    if (ctx.string(kFile).empty()) throw ctx.error(ErrorCode::BadParameter, kFile, "no file set");
    fs::path dest = fs::absolute(ctx.path(kFile));
    std::string pattern;
    std::string name = dest.filename().string();
    if (auto t = name.find("%T"); t != std::string::npos) {
        pattern = name;
        name.replace(t, 2, std::to_string(iteration));
        dest = dest.parent_path() / name;
    }
    const std::string record = ctx.provenance(dest);
    ctx.progress(0.0);
    std::vector<std::string> warnings;
    node::for_key(ctx, kFile, [&] {
        write_file_atomically(dest, [&](const fs::path& tmp) {
            opmd::write_series_file(tmp, dest, pattern, static_cast<std::uint64_t>(iteration), time, records, warnings,
                                    record);
        });
    });
    for (const auto& w : warnings) ctx.warn(w);
    ctx.set_output(kFile, dest.string());
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(WriteOpenPMD, pf::declare, pf::compute)
