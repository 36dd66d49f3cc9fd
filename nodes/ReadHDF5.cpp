// ReadHDF5: reads a 3D dataset of an HDF5 file (or a strided box of it) as a ScalarField3D.
// Why: PIC codes dump fields as (nx, ny, nz) datasets; offset/count/stride read a sub-volume or
// every k-th sample through an HDF5 hyperslab, so the rest of the file is never loaded.
// Knobs: dataset (empty = the file's only 3D dataset), offset/count/stride, precision,
// spacing/origin (from the dataset's attributes unless given), max_memory_mb (checked before
// anything is allocated). Name and unit come from the dataset's `name`/`unit` attributes.
// Limits: rank 3 only (dataset axis 0 is x, C order); integer data becomes float64 (exact up to
// 2^53) with a warning; strings and compounds are refused. Reads in slabs of x-planes, reporting
// progress and honouring cancellation between slabs; by default in a helper process, so a
// damaged file that crashes libhdf5 fails this node only (io/hdf5/hdf5_isolated.hpp).
#include <algorithm>
#include <cmath>
#include <new>

#include "core/node_type.hpp"
#include "core/sample_memory.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/hdf5/hdf5_isolated.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "nodes/common/node_errors.hpp"
#include "nodes/common/sample_precision.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFile = "file";
constexpr const char* kDataset = "dataset";
constexpr const char* kOffset = "offset";
constexpr const char* kCount = "count";
constexpr const char* kStride = "stride";
constexpr const char* kPrecision = "precision";
constexpr const char* kSpacing = "spacing";
constexpr const char* kSpacingAttribute = "spacing_attribute";
constexpr const char* kOrigin = "origin";
constexpr const char* kOriginFromFile = "origin_from_file";
constexpr const char* kOriginAttribute = "origin_attribute";
constexpr const char* kMaxMemory = "max_memory_mb";
constexpr const char* kField = "field";
constexpr const char* kShape = "shape";

void describe(ComputeContext& ctx);

NodeDecl declare() {
    NodeDecl d;
    d.type = "ReadHDF5";
    d.label = "Read HDF5 field";
    d.category = "Readers";
    d.doc = "Reads a 3D dataset (optionally a strided hyperslab of it) from an HDF5 file as a scalar field.";
    d.outputs = {port(kField, ValueType::ScalarField3D, "the samples read, with spacing and origin in metres"),
                 port(kShape, ValueType::Int3, "shape of the whole dataset in the file (before the hyperslab)")};
    d.describe = describe;
    d.reads_request = true;  // reads only what is asked: a hyperslab and stride
    d.distribution = Distribution::Slabs;  // MPI runs: each rank reads its rows (independent reads)
    d.params = {
        path_param(kFile, "", FileRole::Input,
                   "HDF5 file to read (relative paths: from the graph's folder); empty = the built-in synthetic "
                   "wakefield (SyntheticWakefield's defaults: rho, 241 x 401 x 401 cells of 0.1 um)"),
        string_param(kDataset, "", "path of the 3D dataset, e.g. /rho; empty = the file's only 3D dataset"),
        int3_param(kOffset, {0, 0, 0}, 0, std::nullopt, "first sample read on each axis (x, y, z)"),
        int3_param(kCount, {0, 0, 0}, 0, std::nullopt, "samples read per axis; 0 = as many as fit to the end"),
        int3_param(kStride, {1, 1, 1}, 1, std::nullopt, "read every k-th sample per axis (the spacing grows by k)"),
        enum_param(kPrecision, "auto", node::kSamplePrecisionsOrAuto,
                   "sample type in memory; auto keeps float32/float64 as stored and turns integers into float64"),
        vec3_param(kSpacing, {0, 0, 0}, 0, std::nullopt, "m",
                   "distance between samples of the dataset; [0, 0, 0] = the spacing attribute, else 1 m"),
        string_param(kSpacingAttribute, "spacing", "dataset attribute (3 numbers, m) read when spacing is 0"),
        vec3_param(kOrigin, {0, 0, 0}, std::nullopt, std::nullopt, "m",
                   "position of the dataset's sample [0, 0, 0]; used unless origin_from_file finds the attribute"),
        bool_param(kOriginFromFile, true, "take the origin from the origin attribute when the dataset has it"),
        string_param(kOriginAttribute, "origin", "dataset attribute (3 numbers, m) read when origin_from_file is on"),
        number_param(kMaxMemory, 8192, 1, std::nullopt, "MiB",
                     "largest selection read (after stride and precision); larger ones are refused before reading"),
    };
    return d;
}

}  // namespace

namespace kernels {

// The box of a dataset to read: samples offset + i * stride, i < count, per axis.
struct Hyperslab {
    Dims3 offset{0, 0, 0};
    Dims3 count{0, 0, 0};
    Dims3 stride{1, 1, 1};
};

// Resolves count 0 (= to the end) and checks the box against the shape. On failure returns
// false and sets bad_key (offset or count) and why.
bool plan_hyperslab(const Dims3& shape, const Int3& offset, const Int3& count, const Int3& stride,
                    Hyperslab& out, std::string& bad_key, std::string& why) {
    const std::string shape_text = h5::shape_text({shape[0], shape[1], shape[2]});
    for (std::size_t a = 0; a < 3; ++a) {
        const auto n = shape[a];
        const auto o = static_cast<std::size_t>(offset[a]);
        const auto s = static_cast<std::size_t>(stride[a]);
        const std::string axis = " on axis " + std::to_string(a) + " (" + "xyz"[a] + ")";
        if (n == 0) {  // nothing to read, whatever the offset: the dataset is to blame
            bad_key = kDataset;
            why = "the dataset is empty (shape " + shape_text + "): no samples" + axis;
            return false;
        }
        if (o >= n) {
            bad_key = kOffset;
            why = "offset " + std::to_string(o) + axis + " is outside the dataset's shape " + shape_text;
            return false;
        }
        const std::size_t fit = (n - o - 1) / s + 1;  // samples from o to the end
        const auto c = count[a] == 0 ? fit : static_cast<std::size_t>(count[a]);
        if (c > fit) {
            bad_key = kCount;
            why = "count " + std::to_string(c) + " with stride " + std::to_string(s) + " from offset " +
                  std::to_string(o) + axis + " runs past the dataset's shape " + shape_text + " (at most " +
                  std::to_string(fit) + " fit)";
            return false;
        }
        out.offset[a] = o;
        out.count[a] = c;
        out.stride[a] = s;
    }
    return true;
}

// The lattice of the samples read: spacing times stride, origin moved to the first sample.
Grid3 hyperslab_grid(const Hyperslab& h, const Vec3& spacing, const Vec3& origin) {
    Grid3 g;
    for (std::size_t a = 0; a < 3; ++a) {
        g.dims[a] = h.count[a];
        g.spacing[a] = spacing[a] * static_cast<double>(h.stride[a]);
        g.origin[a] = origin[a] + static_cast<double>(h.offset[a]) * spacing[a];
    }
    return g;
}

// Reads the hyperslab in slabs of x-planes of about 32 MiB; progress(f) runs after each slab.
// Into samples taken uninitialised: every one is written, so no zero-fill pass. With isolation
// on (hdf5_isolated.hpp) the helper process reads them into shared memory that the field keeps.
template <class T>
SampleArray<T> read_samples(hid_t dataset, hid_t mem_type, const Hyperslab& h, const fs::path& file,
                            const std::string& path, const std::function<void(double)>& progress,
                            const std::function<void()>& check_cancelled) {
    if (h5::isolation_on())
        return h5::read_samples_shared<T>(file, path, {h.offset[0], h.offset[1], h.offset[2]},
                                          {h.stride[0], h.stride[1], h.stride[2]}, {h.count[0], h.count[1], h.count[2]},
                                          h5::Watch{progress, check_cancelled});
    SampleArray<T> out = uninitialised_samples<T>(h.count[0] * h.count[1] * h.count[2]);
    const std::size_t plane = h.count[1] * h.count[2];
    const std::size_t planes_per_slab = std::max<std::size_t>(1, (std::size_t{32} << 20) / (plane * sizeof(T)));
    for (std::size_t i = 0; i < h.count[0]; i += planes_per_slab) {
        const std::size_t n = std::min(planes_per_slab, h.count[0] - i);
        h5::read_hyperslab(dataset, mem_type, {h.offset[0] + i * h.stride[0], h.offset[1], h.offset[2]},
                           {h.stride[0], h.stride[1], h.stride[2]}, {n, h.count[1], h.count[2]},
                           out.data() + i * plane, file);
        progress(static_cast<double>(i + n) / static_cast<double>(h.count[0]));
    }
    return out;
}

}  // namespace kernels

namespace {

std::string list_text(const std::vector<std::string>& names) {
    if (names.empty()) return "none";
    std::string out;
    for (std::size_t i = 0; i < names.size() && i < 20; ++i) out += (i ? ", " : "") + names[i];
    return names.size() > 20 ? out + ", ..." : out;
}

// Opens the dataset named by the parameter, or the file's only 3D dataset; sets path.
h5::Dataset choose_dataset(const ComputeContext& ctx, hid_t file, const fs::path& fpath, std::string& path) {
    path = ctx.string(kDataset);
    if (path.empty()) {
        const auto found = h5::list_datasets(file, 3);
        if (found.size() != 1)
            throw ctx.error(found.empty() ? ErrorCode::BadFile : ErrorCode::BadParameter, kDataset,
                            found.empty() ? "the file has no 3D dataset (datasets: " +
                                                list_text(h5::list_datasets(file, -1)) + ")"
                                          : "the file has " + std::to_string(found.size()) +
                                                " 3D datasets; set dataset to one of: " + list_text(found),
                            fpath.string());
        path = found[0];
    }
    try {
        return h5::open_dataset(file, path, fpath);
    } catch (const UserError& e) {
        throw ctx.error(e.code(), kDataset, e.message() + " (3D datasets: " + list_text(h5::list_datasets(file, 3)) + ")",
                        fpath.string());
    }
}

// Spacing and origin of the dataset's sample lattice, from the parameters or the attributes.
void sampling(ComputeContext& ctx, hid_t ds, const fs::path& fpath, const std::string& path, Vec3& spacing,
              Vec3& origin) {
    spacing = ctx.vec3(kSpacing);
    const auto zeros = std::count(spacing.begin(), spacing.end(), 0.0);
    if (zeros == 3) {
        const std::string& attr = ctx.string(kSpacingAttribute);
        auto v = attr.empty() ? std::nullopt : node::for_key(ctx, kSpacingAttribute, [&] {
            return h5::read_vec3_attribute(ds, attr, fpath);
        });
        if (v && std::any_of(v->begin(), v->end(), [](double x) { return !std::isfinite(x) || x <= 0; }))
            throw ctx.error(ErrorCode::BadFile, kSpacingAttribute,
                            "attribute '" + attr + "' of " + path + " is not a positive spacing", fpath.string());
        if (!v) ctx.warn((attr.empty() ? "no spacing given" : "no '" + attr + "' attribute on " + path) + "; spacing set to 1 m");
        spacing = v.value_or(Vec3{1, 1, 1});
    } else if (zeros != 0) {
        throw ctx.error(ErrorCode::BadParameter, kSpacing,
                        "give all three components (> 0), or [0, 0, 0] to read the spacing attribute");
    }
    origin = ctx.vec3(kOrigin);
    if (ctx.boolean(kOriginFromFile)) {
        const std::string& attr = ctx.string(kOriginAttribute);
        auto v = attr.empty() ? std::nullopt : node::for_key(ctx, kOriginAttribute, [&] {
            return h5::read_vec3_attribute(ds, attr, fpath);
        });
        if (v && std::any_of(v->begin(), v->end(), [](double x) { return !std::isfinite(x); }))
            throw ctx.error(ErrorCode::BadFile, kOriginAttribute, "attribute '" + attr + "' of " + path + " is not finite",
                            fpath.string());
        if (!v)
            ctx.warn((attr.empty() ? "origin_attribute is empty" : "no '" + attr + "' attribute on " + path) +
                     "; origin set to " + plain_to_string(origin) + " m");
        origin = v.value_or(origin);
    }
}

// The storage precision to read into, warning about integer conversion.
Precision choose_precision(ComputeContext& ctx, hid_t ds, const fs::path& fpath, const std::string& path) {
    std::string what;
    auto type = h5::numeric_type(ds, &what);
    if (!type)
        throw ctx.error(ErrorCode::BadFile, kDataset, path + " holds " + what + " data, not numbers", fpath.string());
    if (const auto want = ctx.choice(kPrecision, node::kSamplePrecisionsOrAuto)) return *want;
    if (type->is_float && type->bytes == 4) return Precision::Float32;
    if (!type->is_float || type->bytes != 8) ctx.warn(type->name + " dataset converted to float64 (" + path + ")");
    return Precision::Float64;
}

// Refuses a selection over max_memory_mb before anything is allocated.
void check_memory(const ComputeContext& ctx, const kernels::Hyperslab& slab, Precision precision,
                  const std::string& path, const std::string& file) {
    const double bytes = static_cast<double>(slab.count[0]) * static_cast<double>(slab.count[1]) *
                         static_cast<double>(slab.count[2]) * (precision == Precision::Float32 ? 4.0 : 8.0);
    if (bytes > ctx.number(kMaxMemory) * 1048576.0)
        throw ctx.error(ErrorCode::TooLarge, kMaxMemory,
                        "reading " + h5::shape_text({slab.count[0], slab.count[1], slab.count[2]}) + " " +
                            precision_name(precision) + " samples of " + path + " needs " +
                            plain_to_string(std::ceil(bytes / 1048576.0)) + " MiB, over the limit of " +
                            plain_to_string(ctx.number(kMaxMemory)) + " MiB",
                        file, "read a hyperslab with offset/count/stride, or raise max_memory_mb");
}

// The shape of a dataset that must be 3D.
Dims3 dims_of(const ComputeContext& ctx, hid_t ds, const std::string& path, const std::string& file) {
    const auto shape = h5::shape_of(ds);
    if (shape.size() != 3)
        throw ctx.error(ErrorCode::BadFile, kDataset,
                        path + " has rank " + std::to_string(shape.size()) + " (shape " + h5::shape_text(shape) +
                            "); expected a 3D dataset",
                        file);
    return {shape[0], shape[1], shape[2]};
}

SampleBuffer read_field(ComputeContext& ctx, hid_t ds, const kernels::Hyperslab& slab, Precision precision,
                        const std::string& path, const fs::path& fpath) {
    const auto progress = [&](double x) { ctx.progress(0.05 + 0.95 * x); };
    const auto check_cancelled = [&] { ctx.check_cancelled(); };
    return node::for_key(ctx, kDataset, [&]() -> SampleBuffer {
        try {
            if (precision == Precision::Float32)
                return kernels::read_samples<float>(ds, H5T_NATIVE_FLOAT, slab, fpath, path, progress, check_cancelled);
            return kernels::read_samples<double>(ds, H5T_NATIVE_DOUBLE, slab, fpath, path, progress, check_cancelled);
        } catch (const std::bad_alloc&) {
            throw h5::file_error(ErrorCode::TooLarge, "not enough memory to read " + path, fpath);
        }
    });
}

// The read as the parameters alone ask it, before any request: the whole field this node gives.
struct ReadPlan {
    kernels::Hyperslab slab;  // from offset/count/stride
    Grid3 grid;               // of the samples the slab holds
    Precision precision = Precision::Float32;
    std::size_t file_bytes_per_sample = 4;
    Dims3 shape{0, 0, 0};     // of the whole dataset
    std::string name, unit;
};

// The built-in dataset's plan (no file). Dataset, spacing and origin do not apply.
ReadPlan plan_builtin(const ComputeContext& ctx) {
    const kernels::WakefieldParams params;  // SyntheticWakefield's defaults
    const Grid3 g = kernels::wakefield_geometry(params).grid;
    ReadPlan plan;
    std::string bad_key, why;
    if (!kernels::plan_hyperslab(g.dims, ctx.int3(kOffset), ctx.int3(kCount), ctx.int3(kStride), plan.slab, bad_key, why))
        throw ctx.error(ErrorCode::BadParameter, bad_key, "built-in wakefield: " + why);
    plan.precision = ctx.choice(kPrecision, node::kSamplePrecisionsOrAuto).value_or(Precision::Float32);
    plan.grid = kernels::hyperslab_grid(plan.slab, g.spacing, g.origin);
    plan.shape = g.dims;
    plan.name = "rho";
    plan.unit = "C/m^3";
    return plan;
}

// Opens the file's dataset and plans the read from its metadata (nothing of the samples is read).
ReadPlan plan_file(ComputeContext& ctx, const h5::File& f, h5::Dataset& ds, const fs::path& fpath, std::string& path) {
    const std::string file = fpath.string();
    ds = choose_dataset(ctx, f, fpath, path);
    ReadPlan plan;
    plan.shape = dims_of(ctx, ds, path, file);
    plan.precision = choose_precision(ctx, ds, fpath, path);
    if (auto t = h5::numeric_type(ds, nullptr)) plan.file_bytes_per_sample = t->bytes;
    std::string bad_key, why;
    if (!kernels::plan_hyperslab(plan.shape, ctx.int3(kOffset), ctx.int3(kCount), ctx.int3(kStride), plan.slab, bad_key, why))
        throw ctx.error(bad_key == kDataset ? ErrorCode::BadFile : ErrorCode::BadParameter, bad_key, path + ": " + why, file);
    Vec3 spacing, origin;
    sampling(ctx, ds, fpath, path, spacing, origin);
    plan.grid = kernels::hyperslab_grid(plan.slab, spacing, origin);
    plan.name = node::for_key(ctx, kDataset, [&] {
        return h5::read_string_attribute(ds, "name", fpath).value_or(h5::base_name(path));
    });
    plan.unit = node::for_key(ctx, kDataset, [&] { return h5::read_string_attribute(ds, "unit", fpath); }).value_or("");
    return plan;
}

// The part of the planned slab that the request needs (a sub-box and a coarser stride of it) and
// the lattice of its samples.
struct RequestedRead {
    kernels::Hyperslab slab;
    Grid3 grid;
};
RequestedRead requested_read(const ReadPlan& plan, const FieldRequest& request) {
    if (request.is_full()) return {plan.slab, plan.grid};
    const SampleSelection sel = select_samples(plan.grid, request);
    RequestedRead r;
    for (std::size_t a = 0; a < 3; ++a) {
        r.slab.offset[a] = plan.slab.offset[a] + sel.begin[a] * plan.slab.stride[a];
        r.slab.stride[a] = plan.slab.stride[a] * sel.stride[a];
        r.slab.count[a] = sel.count[a];
    }
    r.grid = selected_grid(plan.grid, sel);
    return r;
}

void describe(ComputeContext& ctx) {
    h5::Silence silence;
    const fs::path fpath = ctx.path(kFile);
    ReadPlan plan;
    if (fpath.empty()) {
        plan = plan_builtin(ctx);
    } else {
        h5::File f = node::for_key(ctx, kFile, [&] { return h5::open_file(fpath); });
        h5::Dataset ds;
        std::string path;
        plan = plan_file(ctx, f, ds, fpath, path);
    }
    ctx.set_output_info(kField, FieldInfo{plan.grid, plan.precision, plan.name, plan.unit, std::nullopt, false});
}

// No file: the built-in dataset, so a saved graph runs with nothing to download. The hyperslab,
// precision, request and memory limit apply as they would to a file.
void read_builtin(ComputeContext& ctx) {
    const ReadPlan plan = plan_builtin(ctx);
    const kernels::Hyperslab slab = requested_read(plan, ctx.request()).slab;
    check_memory(ctx, slab, plan.precision, "the built-in wakefield", {});
    // Only the samples read (an MPI rank's rows, a preview's strides), as a file read would.
    const SampleSelection selection{slab.offset, slab.count, slab.stride};
    ctx.set_output(kShape, Int3{static_cast<std::int64_t>(plan.shape[0]), static_cast<std::int64_t>(plan.shape[1]),
                                static_cast<std::int64_t>(plan.shape[2])});
    ctx.set_output(kField, std::make_shared<const ScalarField3D>(kernels::wakefield_rho(
                               kernels::WakefieldParams{}, plan.precision, [&](double f) { ctx.progress(0.9 * f); },
                               selection.is_all(plan.grid) && slab.count == plan.shape ? nullptr : &selection)));
    ctx.progress(1.0);
}

void compute(ComputeContext& ctx) {
    h5::Silence silence;
    const fs::path fpath = ctx.path(kFile);
    if (fpath.empty()) return read_builtin(ctx);
    const std::string file = fpath.string();
    ctx.progress(0.0);
    h5::File f = node::for_key(ctx, kFile, [&] { return h5::open_file(fpath); });
    h5::Dataset ds;
    std::string path;
    const ReadPlan plan = plan_file(ctx, f, ds, fpath, path);
    // Only what the consumers need (core/data_request.hpp); the parameters' slab when they need it all.
    const RequestedRead want = requested_read(plan, ctx.request());
    const kernels::Hyperslab& slab = want.slab;
    check_memory(ctx, slab, plan.precision, path, file);
    ctx.progress(0.05);
    SampleBuffer samples = read_field(ctx, ds, slab, plan.precision, path, fpath);
    ctx.note_bytes_read(static_cast<std::uint64_t>(slab.count[0] * slab.count[1] * slab.count[2]) *
                        plan.file_bytes_per_sample);
    ctx.set_output(kField, std::make_shared<const ScalarField3D>(want.grid, std::move(samples), plan.name, plan.unit));
    ctx.set_output(kShape, Int3{static_cast<std::int64_t>(plan.shape[0]), static_cast<std::int64_t>(plan.shape[1]),
                                static_cast<std::int64_t>(plan.shape[2])});
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(ReadHDF5, pf::declare, pf::compute)
