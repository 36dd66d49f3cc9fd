#include "core/data_types.hpp"

#include <cassert>
#include <stdexcept>

namespace pf {

const char* precision_name(Precision p) { return p == Precision::Float32 ? "float32" : "float64"; }

namespace {
std::size_t buffer_size(const SampleBuffer& b) {
    return std::visit([](const auto& v) { return v.size(); }, b);
}
std::size_t buffer_bytes(const SampleBuffer& b) {
    return std::visit([](const auto& v) { return v.size() * sizeof(v[0]); }, b);
}
Precision buffer_precision(const SampleBuffer& b) {
    return std::holds_alternative<SampleArray<float>>(b) ? Precision::Float32 : Precision::Float64;
}
}  // namespace

ScalarField3D::ScalarField3D(Grid3 grid, SampleBuffer samples, std::string name, std::string unit)
    : grid_(grid), samples_(std::move(samples)), name_(std::move(name)), unit_(std::move(unit)) {
    if (buffer_size(samples_) != grid_.size())
        throw std::invalid_argument("ScalarField3D: sample count does not match the grid");
}

Precision ScalarField3D::precision() const { return buffer_precision(samples_); }
std::size_t ScalarField3D::byte_size() const { return buffer_bytes(samples_); }

double ScalarField3D::value(std::size_t linear_index) const {
    assert(linear_index < grid_.size());
    return std::visit([&](const auto& v) { return static_cast<double>(v[linear_index]); }, samples_);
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

Precision VectorField3D::precision() const { return buffer_precision(components_[0]); }

std::size_t VectorField3D::byte_size() const {
    return buffer_bytes(components_[0]) + buffer_bytes(components_[1]) + buffer_bytes(components_[2]);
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
