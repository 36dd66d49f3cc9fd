// ReadOpenPMDMesh: one mesh record of one iteration of an openPMD series (HDF5) as a ScalarField3D
// (a scalar record, or one component) and, for vector records, a VectorField3D.
// Why: PIC codes (WarpX, PIConGPU, FBPIC, Smilei) write openPMD; reading it natively with HDF5
// (there is no openPMD-api Debian package) gives SI fields whose physical dimension
// (unitDimension) travels with them, so e.g. PotentialFromDensity refuses an electric field.
// Canonical order (x, y, z), axis 0 = x, C order: axisLabels/dataOrder are resolved (labels kept
// in the field's metadata "openpmd.axisLabels"); a 2D mesh becomes a field with one axis of size
// 1. Values times unitSI, lengths times gridUnitSI; the origin includes the staggering
// `position`. Constant components (value + shape) are expanded. thetaMode meshes are summed over
// their modes (F = Re0 + sum_m Re_m cos(m theta) + Im_m sin(m theta) for imag=+, minus for imag=-)
// onto the x-z slice through the axis or a volume, theta_samples across the diameter.
// The iteration is a parameter (by number, index or time) and part of the cache key, together
// with the identity of the files holding it.
#include "core/node_type.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "nodes/common/openpmd_node.hpp"

namespace pf {
namespace {

namespace on = opmd::node;

constexpr const char* kRecord = "record";
constexpr const char* kComponent = "component";
constexpr const char* kOffset = "offset";
constexpr const char* kCount = "count";
constexpr const char* kStride = "stride";
constexpr const char* kPrecision = "precision";
constexpr const char* kThetaOutput = "theta_output";
constexpr const char* kThetaSamples = "theta_samples";
constexpr const char* kMaxMemory = "max_memory_mb";
constexpr const char* kField = "field";
constexpr const char* kVector = "vector";

std::map<std::string, UnitDimension> output_dimensions(const std::map<std::string, Value, std::less<>>& params,
                                                       const std::filesystem::path& graph_dir);

void describe(ComputeContext& ctx);

NodeDecl declare() {
    NodeDecl d;
    d.type = "ReadOpenPMDMesh";
    d.label = "Read openPMD mesh";
    d.category = "Readers";
    d.doc = "Reads a mesh record (scalar, vector component or whole vector; cartesian or thetaMode) of one iteration "
            "of an openPMD series, in SI with its physical dimension.";
    d.outputs = {port(kField, ValueType::ScalarField3D,
                      "the scalar record, or the chosen component of a vector record (not set for a vector record "
                      "read whole); SI, dimension from unitDimension"),
                 port(kVector, ValueType::VectorField3D,
                      "the vector record (x, y, z; thetaMode r, t, z turned Cartesian) when component is empty")};
    for (auto& p : on::iteration_outputs()) d.outputs.push_back(p);
    d.params = on::series_params();
    d.params.push_back(string_param(kRecord, "",
                                    "mesh record, e.g. rho, E, Rho (Smilei); empty = the iteration's only record"));
    d.params.push_back(string_param(kComponent, "",
                                    "component of a vector record (x, y, z; r, t, z for thetaMode); empty = the whole "
                                    "vector (output 'vector'); ignored for scalar records"));
    d.params.push_back(int3_param(kOffset, {0, 0, 0}, 0, std::nullopt, "first sample read per axis (x, y, z)"));
    d.params.push_back(int3_param(kCount, {0, 0, 0}, 0, std::nullopt, "samples read per axis; 0 = to the end"));
    d.params.push_back(int3_param(kStride, {1, 1, 1}, 1, std::nullopt, "read every k-th sample per axis"));
    d.params.push_back(enum_param(kPrecision, "auto", {"auto", "float32", "float64"},
                                  "sample type in memory; auto keeps float32 as stored (float64 for other types or "
                                  "when unitSI would overflow float32)"));
    d.params.push_back(enum_param(kThetaOutput, "slice", {"slice", "volume"},
                                  "thetaMode meshes: the x-z plane through the axis (y = 0), or the whole volume"));
    d.params.push_back(integer_param(kThetaSamples, 0, 0, 4096,
                                     "thetaMode meshes: samples across the diameter in x (and y); 0 = 2 Nr - 1, the "
                                     "radial spacing"));
    d.params.push_back(number_param(kMaxMemory, 8192, 1, std::nullopt, "MiB",
                                    "largest selection read; larger ones are refused before reading"));
    d.output_dimensions = output_dimensions;
    d.cache_identity = on::selected_identity;
    d.describe = describe;
    d.reads_request = true;  // reads only what is asked: a hyperslab and stride
    d.distribution = Distribution::Slabs;  // MPI runs: each rank reads its rows (independent reads)
    return d;
}

// The record named by the parameter, or the iteration's only one.
const opmd::MeshInfo& choose(const std::vector<opmd::MeshInfo>& meshes, const std::string& record,
                             const opmd::Iteration& it, const std::string& source) {
    std::string names;
    for (const auto& m : meshes) names += (names.empty() ? "" : ", ") + m.name;
    const ErrorContext where{{}, {}, kRecord, source, {}};
    if (record.empty()) {
        if (meshes.size() == 1) return meshes[0];
        throw UserError(ErrorCode::BadParameter,
                        meshes.empty() ? "iteration " + std::to_string(it.number) + " has no mesh records"
                                       : "iteration " + std::to_string(it.number) + " has " +
                                             std::to_string(meshes.size()) + " mesh records; set record to one of: " + names,
                        where);
    }
    for (const auto& m : meshes)
        if (m.name == record) return m;
    throw UserError(ErrorCode::BadParameter,
                    "no mesh record '" + record + "' in iteration " + std::to_string(it.number) + " (records: " +
                        (names.empty() ? "none" : names) + ")",
                    where);
}

std::map<std::string, UnitDimension> output_dimensions(const std::map<std::string, Value, std::less<>>& params,
                                                       const std::filesystem::path& graph_dir) {
    const auto s = on::open_selected(params, graph_dir);
    std::vector<std::string> warnings;
    const auto meshes = opmd::list_meshes(s.series, *s.iteration, warnings);
    auto it = params.find(kRecord);
    const std::string record = it != params.end() && std::holds_alternative<std::string>(it->second)
                                   ? std::get<std::string>(it->second)
                                   : "";
    const auto& m = choose(meshes, record, *s.iteration, s.series.source);
    if (!m.dimension) return {};
    return {{kField, *m.dimension}, {kVector, *m.dimension}};
}

// The read as the parameters ask it.
opmd::MeshRequest mesh_request(const ComputeContext& ctx) {
    opmd::MeshRequest req;
    req.offset = ctx.int3(kOffset);
    req.count = ctx.int3(kCount);
    req.stride = ctx.int3(kStride);
    req.precision = ctx.string(kPrecision);
    req.max_bytes = ctx.number(kMaxMemory) * 1048576.0;
    req.theta_output = ctx.string(kThetaOutput);
    req.theta_samples = ctx.integer(kThetaSamples);
    return req;
}

// The component whose grid stands for the output: the chosen one, or a vector's first.
std::string grid_component(const opmd::MeshInfo& m, const std::string& component) {
    if (m.scalar || !component.empty()) return component;
    for (const char* n : {"x", "y", "z"})
        if (m.find(n)) return n;
    return component;
}

// Metadata only: the grid of the samples the parameters select (cartesian meshes; a thetaMode
// mesh's grid depends on its modes, so it stays unknown and gets no requests).
void describe(ComputeContext& ctx) {
    h5::Silence silence;
    auto sel = on::open_selected(ctx);
    std::vector<std::string> warnings;
    const auto meshes = opmd::list_meshes(sel.series, *sel.iteration, warnings);
    const auto& mesh = choose(meshes, ctx.string(kRecord), *sel.iteration, sel.series.source);
    const std::string& component = ctx.string(kComponent);
    const std::string c = grid_component(mesh, component);
    const auto g = opmd::mesh_component_grid(mesh, c, mesh_request(ctx));
    if (!g) return;
    const bool vector = !mesh.scalar && component.empty();
    FieldInfo info{*g, std::nullopt, mesh.scalar || vector ? mesh.name : mesh.name + "_" + c,
                   mesh.dimension ? dimension_unit_text(*mesh.dimension) : "", mesh.dimension, vector};
    ctx.set_output_info(vector ? kVector : kField, info);
}

// The parameters' selection narrowed to what the consumers need (core/data_request.hpp).
void apply_request(const ComputeContext& ctx, const opmd::MeshInfo& mesh, const std::string& component,
                   opmd::MeshRequest& req) {
    if (ctx.request().is_full()) return;
    const auto g = opmd::mesh_component_grid(mesh, grid_component(mesh, component), req);
    if (!g) return;
    const SampleSelection s = select_samples(*g, ctx.request());
    for (std::size_t a = 0; a < 3; ++a) {
        req.offset[a] += static_cast<std::int64_t>(s.begin[a]) * req.stride[a];
        req.stride[a] *= static_cast<std::int64_t>(s.stride[a]);
        req.count[a] = static_cast<std::int64_t>(s.count[a]);
    }
}

void compute(ComputeContext& ctx) {
    h5::Silence silence;
    ctx.progress(0.0);
    auto sel = on::open_selected(ctx);
    std::vector<std::string> warnings;
    const auto meshes = on::for_key(ctx, kRecord, [&] { return opmd::list_meshes(sel.series, *sel.iteration, warnings); });
    const auto& mesh = on::for_key(ctx, kRecord, [&]() -> const opmd::MeshInfo& {
        return choose(meshes, ctx.string(kRecord), *sel.iteration, sel.series.source);
    });
    const std::string& component = ctx.string(kComponent);
    opmd::MeshRequest req = mesh_request(ctx);
    on::for_key(ctx, kRecord, [&] { apply_request(ctx, mesh, component, req); });
    std::uint64_t bytes_read = 0;
    req.bytes_read = &bytes_read;
    req.progress = [&](double f) { ctx.progress(f); };
    req.check_cancelled = [&] { ctx.check_cancelled(); };
    on::for_key(ctx, kRecord, [&] {
        auto stamp = [&](auto& field) {
            FieldMetadata meta = field.metadata();
            meta.attributes["openpmd.iteration"] = std::to_string(sel.iteration->number);
            meta.attributes["openpmd.time_si"] = plain_to_string(Value{sel.iteration->time_si});
            field.set_metadata(std::move(meta));
        };
        if (mesh.scalar || !component.empty()) {
            auto f = std::make_shared<ScalarField3D>(opmd::read_mesh_component(mesh, component, req, warnings));
            stamp(*f);
            ctx.set_output(kField, std::shared_ptr<const ScalarField3D>(std::move(f)));
        } else {
            auto v = std::make_shared<VectorField3D>(opmd::read_mesh_vector(mesh, req, warnings));
            stamp(*v);
            ctx.set_output(kVector, std::shared_ptr<const VectorField3D>(std::move(v)));
        }
    });
    ctx.note_bytes_read(bytes_read);
    on::warn_unique(ctx, warnings);
    on::set_iteration_outputs(ctx, *sel.iteration);
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(ReadOpenPMDMesh, pf::declare, pf::compute)
