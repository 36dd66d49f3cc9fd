// Runs one node type outside a graph, the way the executor would (defaults, coercion and range
// checks of parameters), so per-node tests need no graph plumbing.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/node_type.hpp"

namespace pf::test {

const NodeRegistry& registry();  // every built-in node

struct NodeRun {
    ValueMap outputs;
    std::vector<std::string> warnings;

    template <class T>
    std::shared_ptr<const T> get(const std::string& port) const {
        auto it = outputs.find(port);
        return it == outputs.end() ? nullptr : value_as<T>(it->second);
    }
    double number(const std::string& port) const;
};

// Throws UserError (node id "test") as the node or parameter checking would.
NodeRun run_node(const std::string& type, ValueMap inputs, std::map<std::string, Value> params = {},
                 const std::filesystem::path& graph_dir = {}, const std::filesystem::path& output_dir = {});

// Runs the node and raises its cancel flag at its first progress report past `fraction`;
// returns true when the node then stopped by throwing pf::Cancelled.
bool stops_when_cancelled(const std::string& type, ValueMap inputs, std::map<std::string, Value> params = {},
                          double fraction = 0.0);

// A fresh empty folder under the system temp folder, removed at scope exit.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

private:
    std::filesystem::path path_;
};

// A field of the given dims, spacing 1 m, float64, value f(i, j, k).
template <class F>
std::shared_ptr<const ScalarField3D> make_field(Dims3 dims, F f, Vec3 spacing = {1, 1, 1}, Vec3 origin = {0, 0, 0}) {
    Grid3 g{dims, spacing, origin};
    std::vector<double> v(g.size());
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k) v[g.index(i, j, k)] = f(i, j, k);
    return std::make_shared<const ScalarField3D>(g, std::move(v), "test", "C/m^3");
}

// A vector field F(position) sampled on the grid, float64 (or float32), named E in V/m.
template <class F>
std::shared_ptr<const VectorField3D> make_vector_field(Dims3 dims, Vec3 spacing, Vec3 origin, F f, bool f32 = false) {
    Grid3 g{dims, spacing, origin};
    std::array<std::vector<double>, 3> c;
    for (auto& v : c) v.resize(g.size());
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k) {
                const Vec3 p{origin[0] + static_cast<double>(i) * spacing[0], origin[1] + static_cast<double>(j) * spacing[1],
                             origin[2] + static_cast<double>(k) * spacing[2]};
                const Vec3 v = f(p);
                for (std::size_t a = 0; a < 3; ++a) c[a][g.index(i, j, k)] = v[a];
            }
    std::array<SampleBuffer, 3> s;
    for (std::size_t a = 0; a < 3; ++a) {
        if (f32)
            s[a] = std::vector<float>(c[a].begin(), c[a].end());
        else
            s[a] = std::move(c[a]);
    }
    return std::make_shared<const VectorField3D>(g, std::move(s), "E", "V/m");
}

}  // namespace pf::test
