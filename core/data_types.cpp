#include "core/data_types.hpp"

#include <cassert>
#include <stdexcept>

namespace pf {

const char* precision_name(Precision p) { return p == Precision::Float32 ? "float32" : "float64"; }

namespace {
std::size_t buffer_size(const SampleBuffer& b) {
    return std::visit([](const auto& v) { return v.size(); }, b);
}
Precision buffer_precision(const SampleBuffer& b) {
    return std::holds_alternative<SampleArray<float>>(b) ? Precision::Float32 : Precision::Float64;
}
}  // namespace

DeviceResident::DeviceResident(std::shared_ptr<const DeviceSamples> device) : device_(std::move(device)) {
    if (!device_) throw std::invalid_argument("DeviceResident: no device samples");
}

bool DeviceResident::ensure_host() const {
    if (on_host()) return false;
    bool made = false;
    std::call_once(once_, [&] {
        host_ = device_->download();
        made = true;
        ready_.store(true, std::memory_order_release);
    });
    return made;
}

ScalarField3D::ScalarField3D(Grid3 grid, std::shared_ptr<const DeviceSamples> samples, std::string name,
                             std::string unit)
    : grid_(grid), name_(std::move(name)), unit_(std::move(unit)) {
    if (!samples || samples->count() != grid_.size())
        throw std::invalid_argument("ScalarField3D: device sample count does not match the grid");
    resident_ = std::make_shared<const DeviceResident>(std::move(samples));
}

ScalarField3D::ScalarField3D(Grid3 grid, SampleBuffer samples, std::string name, std::string unit)
    : grid_(grid), samples_(std::move(samples)), name_(std::move(name)), unit_(std::move(unit)) {
    if (buffer_size(samples_) != grid_.size())
        throw std::invalid_argument("ScalarField3D: sample count does not match the grid");
}

Precision ScalarField3D::precision() const {
    return resident_ ? resident_->device()->precision() : buffer_precision(samples_);
}
std::size_t ScalarField3D::byte_size() const {
    return grid_.size() * (precision() == Precision::Float32 ? sizeof(float) : sizeof(double));
}

double ScalarField3D::value(std::size_t linear_index) const {
    assert(linear_index < grid_.size());
    return std::visit([&](const auto& v) { return static_cast<double>(v[linear_index]); }, samples());
}

VectorField3D::VectorField3D(Grid3 grid, std::array<SampleBuffer, 3> components, std::string name,
                             std::string unit)
    : grid_(grid), components_(std::move(components)), name_(std::move(name)), unit_(std::move(unit)) {
    for (const auto& c : components_) {
        if (buffer_size(c) != grid_.size())
            throw std::invalid_argument("VectorField3D: component size does not match the grid");
        if (buffer_precision(c) != buffer_precision(components_[0]))
            throw std::invalid_argument("VectorField3D: components differ in precision");
    }
}

VectorField3D::VectorField3D(Grid3 grid, std::array<std::shared_ptr<const DeviceSamples>, 3> components,
                             std::string name, std::string unit)
    : grid_(grid), name_(std::move(name)), unit_(std::move(unit)) {
    for (std::size_t c = 0; c < 3; ++c) {
        if (!components[c] || components[c]->count() != grid_.size())
            throw std::invalid_argument("VectorField3D: device component size does not match the grid");
        if (components[c]->precision() != components[0]->precision())
            throw std::invalid_argument("VectorField3D: components differ in precision");
    }
    for (std::size_t c = 0; c < 3; ++c) resident_[c] = std::make_shared<const DeviceResident>(std::move(components[c]));
}

Precision VectorField3D::precision() const {
    return resident_[0] ? resident_[0]->device()->precision() : buffer_precision(components_[0]);
}

std::size_t VectorField3D::byte_size() const {
    return 3 * grid_.size() * (precision() == Precision::Float32 ? sizeof(float) : sizeof(double));
}

bool VectorField3D::ensure_host() const {
    bool made = false;
    for (const auto& r : resident_)
        if (r && r->ensure_host()) made = true;
    return made;
}

Vec3 VectorField3D::value(std::size_t linear_index) const {
    Vec3 out{};
    for (int c = 0; c < 3; ++c)
        out[static_cast<std::size_t>(c)] = std::visit(
            [&](const auto& v) { return static_cast<double>(v[linear_index]); }, component(c));
    return out;
}

std::size_t Particles::byte_size() const {
    std::size_t bytes = 3 * count() * sizeof(double);
    for (const auto& [name, a] : attributes) bytes += a.values.size() * sizeof(double) + name.size();
    return bytes;
}

std::size_t TriangleMesh::byte_size() const {
    std::size_t bytes = vertices.size() * sizeof(vertices[0]) + triangles.size() * sizeof(triangles[0]) +
                        normals.size() * sizeof(normals[0]);
    for (const auto& [name, s] : vertex_scalars) bytes += s.size() * sizeof(float) + name.size();
    return bytes;
}

std::size_t Polylines::byte_size() const {
    std::size_t bytes = vertices.size() * sizeof(vertices[0]) + offsets.size() * sizeof(offsets[0]);
    for (const auto& [name, s] : vertex_scalars) bytes += s.size() * sizeof(float) + name.size();
    return bytes;
}

std::size_t Histogram::byte_size() const {
    return edges.size() * sizeof(double) + counts.size() * sizeof(std::uint64_t);
}

}  // namespace pf
