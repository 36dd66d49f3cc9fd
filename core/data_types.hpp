// Data that flows on ports. Heavy objects travel as std::shared_ptr<const T>: one producer,
// many readers, never copied on the way (a node that changes data makes a new object).
//
// A field's samples may live in an accelerator's memory (the OpenCL backend) instead: such a field
// is copied to the host the first time a host node reads it (see DeviceSamples below).
//
// Field layout: axis 0 is x, axis 1 is y, axis 2 is z; storage is C order (axis 2 fastest),
// the order HDF5, numpy and openPMD's dataOrder "C" use, so a (nx, ny, nz) dataset maps 1:1.
// All lengths are metres (SI).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/sample_array.hpp"
#include "core/unit_dimension.hpp"

namespace pf {

using Vec3 = std::array<double, 3>;
using Int3 = std::array<std::int64_t, 3>;
using Dims3 = std::array<std::size_t, 3>;

enum class Precision { Float32, Float64 };
const char* precision_name(Precision p);

// The sampling lattice of a field: sample (i,j,k) sits at origin + (i,j,k) * spacing.
struct Grid3 {
    Dims3 dims{0, 0, 0};
    Vec3 spacing{1.0, 1.0, 1.0};  // m
    Vec3 origin{0.0, 0.0, 0.0};   // m

    std::size_t size() const { return dims[0] * dims[1] * dims[2]; }
    std::size_t index(std::size_t i, std::size_t j, std::size_t k) const {
        return (i * dims[1] + j) * dims[2] + k;
    }
    bool operator==(const Grid3&) const = default;
};

// What a field may carry besides its samples: its physical dimension (set by readers that know
// it, e.g. openPMD's unitDimension, and by nodes that derive it) and free-form text metadata
// (e.g. the file's original axis labels). Both are optional and set before the field is shared.
struct FieldMetadata {
    std::optional<UnitDimension> dimension;
    std::map<std::string, std::string> attributes;
};

// Sample storage in float32 or float64 (core/sample_array.hpp: owned, or a view of memory such as
// a numpy array's); visit() gives the typed array.
using SampleBuffer = std::variant<SampleArray<float>, SampleArray<double>>;

// Values derived from a field's samples alone (the data summary render defaults are chosen from,
// the box of what a transfer function shows), kept with the field so that a node asked again
// about the same field (an orbiting camera re-running VolumeRender) does not recompute them.
// Sound because a field's samples never change once it is shared (like VTK's cached array
// range); a copy of a field starts with an empty cache, since a copy may be changed before it is
// shared. Thread-safe; a computation that throws (cancelled) stores nothing.
class DerivedValues {
public:
    DerivedValues() = default;
    DerivedValues(const DerivedValues&) {}
    DerivedValues& operator=(const DerivedValues&) { return *this; }

    template <class T, class F>
    std::shared_ptr<const T> get_or_compute(const std::string& key, F&& compute) const {
        {
            std::lock_guard lock(mutex_);
            if (auto it = values_.find(key); it != values_.end()) return std::static_pointer_cast<const T>(it->second);
        }
        auto value = std::make_shared<const T>(compute());  // outside the lock: may take seconds
        std::lock_guard lock(mutex_);
        auto [it, inserted] = values_.emplace(key, value);
        return std::static_pointer_cast<const T>(it->second);
    }

private:
    mutable std::mutex mutex_;
    mutable std::map<std::string, std::shared_ptr<const void>> values_;
};

// Samples held by a device (an OpenCL buffer): core knows only this interface, the backend
// implements it. Immutable like host samples; freed when the last field holding them goes.
class DeviceSamples {
public:
    virtual ~DeviceSamples() = default;
    virtual Precision precision() const = 0;
    virtual std::size_t count() const = 0;
    virtual std::string device_name() const = 0;
    // The samples, copied to host memory. Called at most once per field (see DeviceResident).
    virtual SampleBuffer download() const = 0;
};

// Device samples and their host copy, made on first use, shared by copies of the field (so a
// copy that changes only metadata does not copy the samples back twice). Thread-safe.
class DeviceResident {
public:
    explicit DeviceResident(std::shared_ptr<const DeviceSamples> device);
    const std::shared_ptr<const DeviceSamples>& device() const { return device_; }
    bool on_host() const { return ready_.load(std::memory_order_acquire); }
    // Makes the host copy if there is none yet; true when this call made it.
    bool ensure_host() const;
    const SampleBuffer& host() const {
        ensure_host();
        return host_;
    }

private:
    std::shared_ptr<const DeviceSamples> device_;
    mutable std::once_flag once_;
    mutable std::atomic<bool> ready_{false};
    mutable SampleBuffer host_;
};

class ScalarField3D {
public:
    ScalarField3D(Grid3 grid, SampleBuffer samples, std::string name = {}, std::string unit = {});
    // Samples on a device: the host copy is made when samples() is first called.
    ScalarField3D(Grid3 grid, std::shared_ptr<const DeviceSamples> samples, std::string name = {},
                  std::string unit = {});

    const Grid3& grid() const { return grid_; }
    const std::string& name() const { return name_; }
    const std::string& unit() const { return unit_; }
    Precision precision() const;
    std::size_t size() const { return grid_.size(); }
    std::size_t byte_size() const;
    double value(std::size_t linear_index) const;
    double value(std::size_t i, std::size_t j, std::size_t k) const {
        return value(grid_.index(i, j, k));
    }
    // Host samples (copied from the device first for a device-resident field).
    const SampleBuffer& samples() const { return resident_ ? resident_->host() : samples_; }
    template <class F>
    decltype(auto) visit(F&& f) const { return std::visit(std::forward<F>(f), samples()); }
    // The device copy, or nullptr for a field made on the host.
    std::shared_ptr<const DeviceSamples> device_samples() const { return resident_ ? resident_->device() : nullptr; }
    // True when samples() would copy from the device; ensure_host() makes that copy now and says
    // whether it did (the executor counts copies per node).
    bool host_pending() const { return resident_ && !resident_->on_host(); }
    bool ensure_host() const { return resident_ && resident_->ensure_host(); }

    const std::optional<UnitDimension>& dimension() const { return meta_.dimension; }
    const FieldMetadata& metadata() const { return meta_; }
    void set_dimension(std::optional<UnitDimension> d) { meta_.dimension = d; }
    void set_metadata(FieldMetadata m) { meta_ = std::move(m); }
    const DerivedValues& derived() const { return derived_; }

private:
    Grid3 grid_;
    DerivedValues derived_;
    SampleBuffer samples_;
    std::shared_ptr<const DeviceResident> resident_;
    std::string name_;
    std::string unit_;
    FieldMetadata meta_;
};

// Three components on one grid, stored as three arrays (structure of arrays), all of one precision.
class VectorField3D {
public:
    VectorField3D(Grid3 grid, std::array<SampleBuffer, 3> components, std::string name = {},
                  std::string unit = {});
    // Components on a device (see ScalarField3D).
    VectorField3D(Grid3 grid, std::array<std::shared_ptr<const DeviceSamples>, 3> components, std::string name = {},
                  std::string unit = {});

    const Grid3& grid() const { return grid_; }
    const std::string& name() const { return name_; }
    const std::string& unit() const { return unit_; }
    Precision precision() const;
    std::size_t size() const { return grid_.size(); }
    std::size_t byte_size() const;
    const SampleBuffer& component(int c) const {
        const auto i = static_cast<std::size_t>(c);
        return resident_[i] ? resident_[i]->host() : components_[i];
    }
    Vec3 value(std::size_t linear_index) const;
    std::shared_ptr<const DeviceSamples> device_component(int c) const {
        const auto& r = resident_[static_cast<std::size_t>(c)];
        return r ? r->device() : nullptr;
    }
    bool host_pending() const { return resident_[0] && !resident_[0]->on_host(); }
    // Copies every component to the host if not there yet; true when this call copied any.
    bool ensure_host() const;

    const std::optional<UnitDimension>& dimension() const { return meta_.dimension; }
    const FieldMetadata& metadata() const { return meta_; }
    void set_dimension(std::optional<UnitDimension> d) { meta_.dimension = d; }
    void set_metadata(FieldMetadata m) { meta_ = std::move(m); }

private:
    Grid3 grid_;
    std::array<SampleBuffer, 3> components_;
    std::array<std::shared_ptr<const DeviceResident>, 3> resident_;
    std::string name_;
    std::string unit_;
    FieldMetadata meta_;
};

// A per-particle quantity with its SI unit.
struct ParticleAttribute {
    std::vector<double> values;
    std::string unit;
};

// A particle set: positions in metres plus named per-particle attributes
// (conventional names: "px","py","pz" in kg m/s, "weight" in real particles per macro-particle).
struct Particles {
    std::string species;
    std::array<std::vector<double>, 3> position;  // m
    std::map<std::string, ParticleAttribute> attributes;
    double charge = 0.0;  // C per real particle
    double mass = 0.0;    // kg per real particle

    std::size_t count() const { return position[0].size(); }
    std::size_t byte_size() const;
};

struct TriangleMesh {
    std::vector<std::array<float, 3>> vertices;      // m
    std::vector<std::array<std::uint32_t, 3>> triangles;
    std::vector<std::array<float, 3>> normals;       // empty or one per vertex
    std::map<std::string, std::vector<float>> vertex_scalars;  // each one per vertex

    std::size_t byte_size() const;
};

// Many lines in one object: line l runs over vertices [offsets[l], offsets[l+1]).
struct Polylines {
    std::vector<std::array<float, 3>> vertices;  // m
    std::vector<std::uint32_t> offsets{0};
    std::map<std::string, std::vector<float>> vertex_scalars;

    std::size_t line_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
    std::size_t byte_size() const;
};

struct Image {
    std::size_t width = 0;
    std::size_t height = 0;
    std::vector<std::uint8_t> rgba;  // row-major, top row first, 4 bytes per pixel

    std::size_t byte_size() const { return rgba.size(); }
};

// Counts of values in equal bins over [edges.front(), edges.back()].
struct Histogram {
    std::vector<double> edges;  // bins + 1, in the unit of the data
    std::vector<std::uint64_t> counts;
    std::string unit;
    std::uint64_t below = 0;  // values under the first edge
    std::uint64_t above = 0;  // values over the last edge

    std::size_t byte_size() const;
};

}  // namespace pf
