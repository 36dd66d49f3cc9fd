// Isosurface on 1-4 ranks: each rank extracts the slabs of its rows (isosurface_planes) from its
// rows and the ghost rows they read, rank 0 joins the pieces (gather_surface), and the surface
// must be the serial one exactly: the same vertices, normals, scalars and triangles in the same
// order, so the same triangle count and the same watertightness. Grids of 23 and 17 rows split
// unevenly over 2, 3 and 4 ranks, at strides 1 to 3, both methods, with a colour field and NaN.
// Then the node in a graph through the executor (its piece completed by complete_rows, the auto
// iso-value from the ranks' histograms), against the serial run.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/executor.hpp"
#include "core/slabs.hpp"
#include "kernels/isosurface/isosurface_ranks.hpp"
#include "kernels/isosurface/marching_cubes.hpp"
#include "tests/mpi/mpi_test_support.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;
using kernels::IsosurfaceMethod;
using kernels::IsosurfaceOptions;
using test::SharedDir;
using test::world;

// A bubble-like shell plus waves: closed pieces, pieces cut by the box, ambiguous faces.
double shell(std::size_t i, std::size_t j, std::size_t k) {
    const double x = double(i) - 10.3, y = double(j) - 6.1, z = double(k) - 5.2;
    return std::exp(-0.02 * (x * x + y * y + z * z)) + 0.3 * std::sin(0.9 * x) * std::cos(0.7 * y + 0.4 * z);
}

// The surface as bytes: vertices, normals, every scalar, triangles.
std::string bytes_of(const TriangleMesh& m) {
    std::string b;
    auto put = [&](const auto& v) { b.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0])); };
    put(m.vertices);
    put(m.normals);
    for (const auto& [name, values] : m.vertex_scalars) {
        b += name;
        put(values);
    }
    put(m.triangles);
    return b;
}

// Every edge of a closed, consistently wound surface is used once in each direction.
bool closed_and_oriented(const TriangleMesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    for (const auto& t : m.triangles)
        for (int e = 0; e < 3; ++e) ++uses[{t[e], t[(e + 1) % 3]}];
    for (const auto& [edge, n] : uses) {
        if (n != 1) return false;
        auto back = uses.find({edge.second, edge.first});
        if (back == uses.end() || back->second != 1) return false;
    }
    return !m.triangles.empty();
}

// This rank's piece of the surface of `whole`, extracted from the rows its slabs read and joined
// on rank 0 (the node's steps without the executor).
using FieldPtr = std::shared_ptr<const ScalarField3D>;
TriangleMesh on_ranks(const FieldPtr& whole_ptr, const FieldPtr& color, IsosurfaceOptions opt) {
    const ScalarField3D& whole = *whole_ptr;
    const Communicator& comm = world();
    const std::size_t planes = kernels::isosurface_dims(whole.grid().dims, opt.stride)[0];
    const auto [first, end] =
        kernels::isosurface_rank_planes(whole.grid().dims[0], 1, opt.stride, planes, comm.rank(), comm.size());
    const auto [lo, hi] = kernels::isosurface_piece_rows(whole.grid().dims[0], opt.stride, first, end);
    const RowRange rows{lo, hi - lo};
    const auto piece = value_as<ScalarField3D>(cut_rows(Value{whole_ptr}, rows));
    const auto piece_color = color ? value_as<ScalarField3D>(cut_rows(Value{color}, rows)) : nullptr;
    opt.color = piece_color.get();
    kernels::IsosurfaceStats stats;
    const kernels::IsosurfacePiece where{whole.grid(), lo, lo, first, end};
    TriangleMesh mine = kernels::isosurface_planes(*piece, opt, where, {}, stats);
    const auto nan_cells = comm.allreduce(static_cast<std::int64_t>(stats.nan_cells), ReduceOp::Sum);
    TriangleMesh all = kernels::gather_surface(mine, comm);
    if (comm.rank() == 0 && nan_cells > 0) kernels::drop_unused_vertices(all);
    return all;
}

TEST(IsosurfaceMpi, TheJoinedPiecesAreTheSerialSurfaceAtEveryStrideAndMethod) {
    const auto field = test::make_field({23, 13, 11}, shell, {0.5, 0.25, 0.2}, {-1, 2, 3});
    const auto color = test::make_field({23, 13, 11}, [](std::size_t i, std::size_t j, std::size_t k) {
        return double(i) - 0.5 * double(j) + 0.1 * double(k * k);
    });
    for (auto method : {IsosurfaceMethod::Cubes, IsosurfaceMethod::Tetrahedra})
        for (std::size_t stride : {1, 2, 3})
            for (bool with_color : {false, true}) {
                SCOPED_TRACE((method == IsosurfaceMethod::Cubes ? "cubes" : "tetrahedra") + std::string(", stride ") +
                             std::to_string(stride) + (with_color ? ", colour" : ""));
                IsosurfaceOptions opt;
                opt.method = method;
                opt.iso = 0.45;
                opt.stride = stride;
                opt.chunks = 3;
                opt.scalar_name = with_color ? "colour" : "value";
                const TriangleMesh joined = on_ranks(field, with_color ? color : nullptr, opt);
                if (world().rank() != 0) {
                    EXPECT_TRUE(joined.vertices.empty());
                    continue;
                }
                opt.color = with_color ? color.get() : nullptr;
                kernels::IsosurfaceStats stats;
                const TriangleMesh serial = kernels::isosurface(*field, opt, {}, stats);
                ASSERT_GT(serial.triangles.size(), 100u);
                EXPECT_EQ(joined.triangles.size(), serial.triangles.size());
                EXPECT_EQ(joined.vertices.size(), serial.vertices.size());
                EXPECT_TRUE(bytes_of(joined) == bytes_of(serial));
            }
}

TEST(IsosurfaceMpi, AClosedSurfaceAcrossEveryRankBoundaryStaysClosed) {
    // A ball through the middle of 17 rows: every rank boundary of 2-4 ranks cuts it.
    const auto ball = test::make_field({17, 12, 12}, [](std::size_t i, std::size_t j, std::size_t k) {
        const double x = double(i) - 8.2, y = double(j) - 5.6, z = double(k) - 5.4;
        return 30.0 - (x * x + 2 * y * y + 2 * z * z);
    });
    for (auto method : {IsosurfaceMethod::Cubes, IsosurfaceMethod::Tetrahedra}) {
        IsosurfaceOptions opt;
        opt.method = method;
        const TriangleMesh joined = on_ranks(ball, nullptr, opt);
        if (world().rank() != 0) continue;
        kernels::IsosurfaceStats stats;
        const TriangleMesh serial = kernels::isosurface(*ball, opt, {}, stats);
        EXPECT_TRUE(closed_and_oriented(serial));
        EXPECT_TRUE(closed_and_oriented(joined));
        EXPECT_EQ(joined.triangles.size(), serial.triangles.size());
        EXPECT_TRUE(bytes_of(joined) == bytes_of(serial));
    }
}

TEST(IsosurfaceMpi, NaNCellsOnOneRankAndAnEmptySurface) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    // NaN on the rows around the last rank boundary of 2-4 ranks, so that the vertices of skipped
    // cells lie in another rank's piece than the triangles that would have used them.
    const auto holed = test::make_field({23, 13, 11}, [&](std::size_t i, std::size_t j, std::size_t k) {
        return (i == 11 || i == 17) && j == 6 && k > 2 ? nan : shell(i, j, k);
    });
    IsosurfaceOptions opt;
    opt.iso = 0.45;
    const TriangleMesh joined = on_ranks(holed, nullptr, opt);
    const auto flat = test::make_field({9, 5, 5}, [](std::size_t, std::size_t, std::size_t) { return 1.0; });
    const TriangleMesh empty = on_ranks(flat, nullptr, opt);
    if (world().rank() != 0) return;
    kernels::IsosurfaceStats stats;
    const TriangleMesh serial = kernels::isosurface(*holed, opt, {}, stats);
    EXPECT_GT(stats.nan_cells, 0u);
    EXPECT_TRUE(bytes_of(joined) == bytes_of(serial));
    const TriangleMesh serial_empty = kernels::isosurface(*flat, opt, {}, stats);
    EXPECT_TRUE(serial_empty.triangles.empty());
    EXPECT_TRUE(bytes_of(empty) == bytes_of(serial_empty));
}

using test::run_graph;

TEST(IsosurfaceMpi, TheNodeOnRanksGivesTheSerialSurfaceOnRankZero) {
    SharedDir dir;
    auto field = test::make_field({23, 13, 11}, shell, {0.5, 0.25, 0.2}, {-1, 2, 3});
    auto color = test::make_field({23, 13, 11}, [](std::size_t i, std::size_t j, std::size_t k) {
        return std::cos(0.3 * double(i)) + double(j * k);
    }, {0.5, 0.25, 0.2}, {-1, 2, 3});
    if (world().rank() == 0) {
        test::run_node("WriteHDF5", {{"field", Value{field}}},
                       {{"file", std::string("f.h5")}, {"field_name", std::string("/f")}}, {}, dir.path());
        test::run_node("WriteHDF5", {{"field", Value{color}}},
                       {{"file", std::string("c.h5")}, {"field_name", std::string("/c")}}, {}, dir.path());
    }
    world().barrier();
    // auto iso (the ranks' histograms) and a colour field, with a Gradient beside it asking for
    // ghost rows of the same read; a stride the readers apply (every 2nd sample read: pieces on a
    // coarser lattice), by tetrahedra; the same stride when the Gradient makes the reader read
    // every sample (the kernel strides).
    struct Case {
        std::string params;
        bool colour, gradient;
    };
    for (const Case& c : {Case{R"("mode": "auto", "method": "cubes")", true, true},
                          Case{R"("mode": "value", "value": 0.45, "stride": 2, "method": "tetrahedra")", false, false},
                          Case{R"("mode": "value", "value": 0.45, "stride": 3)", false, true}}) {
        SCOPED_TRACE(c.params);
        std::string links = R"({"from": "read.field", "to": "iso.field"})";
        if (c.colour) links += R"(, {"from": "colour.field", "to": "iso.colour_field"})";
        std::string nodes = R"({"id": "read", "type": "ReadHDF5", "params": {"file": "f.h5", "dataset": "/f"}},
            {"id": "iso", "type": "Isosurface", "params": {)" + c.params + "}}";
        if (c.colour) nodes += R"(, {"id": "colour", "type": "ReadHDF5", "params": {"file": "c.h5", "dataset": "/c"}})";
        if (c.gradient) {
            nodes += R"(, {"id": "grad", "type": "Gradient", "params": {"order": "4"}})";
            links += R"(, {"from": "read.field", "to": "grad.field"})";
        }
        const Graph g = test::graph_from(R"("nodes": [)" + nodes + R"(], "links": [)" + links + "]", dir.path());
        const RunResult dist = run_graph(g, dir.path(), true);
        ASSERT_TRUE(dist.ok()) << dist.find("iso")->error;
        const NodeRecord* iso = dist.find("iso");
        EXPECT_EQ(iso->distributed, world().size() > 1);
        // Every rank has the numbers; rank 0 the mesh.
        const auto count = std::get<std::int64_t>(iso->outputs.at("triangle_count"));
        const double value = std::get<double>(iso->outputs.at("iso_value"));
        EXPECT_EQ(world().allreduce(count, ReduceOp::Max), world().allreduce(count, ReduceOp::Min));
        EXPECT_EQ(world().allreduce(value, ReduceOp::Max), world().allreduce(value, ReduceOp::Min));
        if (world().rank() != 0) continue;
        const RunResult serial = run_graph(g, dir.path(), false);
        ASSERT_TRUE(serial.ok());
        const NodeRecord* want = serial.find("iso");
        EXPECT_EQ(value, std::get<double>(want->outputs.at("iso_value")));
        EXPECT_EQ(count, std::get<std::int64_t>(want->outputs.at("triangle_count")));
        const auto mesh = value_as<TriangleMesh>(iso->outputs.at("mesh"));
        const auto serial_mesh = value_as<TriangleMesh>(want->outputs.at("mesh"));
        ASSERT_TRUE(mesh && serial_mesh);
        EXPECT_GT(serial_mesh->triangles.size(), 100u);
        EXPECT_EQ(mesh->vertex_scalars.count("value"), c.colour ? 0u : 1u);
        EXPECT_TRUE(bytes_of(*mesh) == bytes_of(*serial_mesh));
    }
}

}  // namespace
}  // namespace pf
