// ReadMesh: the node over io/mesh. Files written by hand here in each format reach the node's
// output as written (polygons as fans, normals, extra PLY properties as vertex scalars); graph-relative
// paths; and every refusal is one line naming the node's parameter (file, or max_memory_mb for a
// size over the limit) and the file. The parsers themselves are fuzzed (tests/fuzz/fuzz_mesh_read.cpp).
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace read_mesh_test {

namespace fs = std::filesystem;

fs::path write_text(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// A unit square as one quad (two triangles once read), with normals along +z.
const char* const kSquarePly =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "property float nx\nproperty float ny\nproperty float nz\nproperty float rho\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0 0 0 1 -1.5\n1 0 0 0 0 1 2\n1 1 0 0 0 1 0.25\n0 1 0 0 0 1 8\n4 0 1 2 3\n";
const char* const kSquareObj = "# a square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
const char* const kSquareOff = "OFF\n# a square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

TEST(ReadMesh, EachFormatGivesTheSquareAsTwoTriangles) {
    TempDir dir;
    for (const auto& [name, text] : {std::pair{"s.ply", kSquarePly}, {"s.obj", kSquareObj}, {"s.off", kSquareOff}}) {
        SCOPED_TRACE(name);
        const fs::path file = write_text(dir / name, text);
        auto run = run_node("ReadMesh", {}, {{"file", file.string()}});
        auto mesh = run.get<TriangleMesh>("mesh");
        ASSERT_TRUE(mesh);
        ASSERT_EQ(mesh->vertices.size(), 4u);
        EXPECT_EQ(mesh->vertices[2], (std::array<float, 3>{1, 1, 0}));
        ASSERT_EQ(mesh->triangles.size(), 2u);  // the fan of the quad: (0 1 2), (0 2 3)
        EXPECT_EQ(mesh->triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
        EXPECT_EQ(mesh->triangles[1], (std::array<std::uint32_t, 3>{0, 2, 3}));
        if (std::string(name) == "s.ply") {
            ASSERT_EQ(mesh->normals.size(), 4u);
            EXPECT_EQ(mesh->normals[3], (std::array<float, 3>{0, 0, 1}));
            ASSERT_EQ(mesh->vertex_scalars.count("rho"), 1u);
            EXPECT_EQ(mesh->vertex_scalars.at("rho"), (std::vector<float>{-1.5f, 2.0f, 0.25f, 8.0f}));
        } else {
            EXPECT_TRUE(mesh->normals.empty());
            EXPECT_TRUE(mesh->vertex_scalars.empty());
        }
    }
}

TEST(ReadMesh, ARelativePathIsNextToTheGraph) {
    TempDir dir;
    write_text(dir / "s.obj", kSquareObj);
    auto run = run_node("ReadMesh", {}, {{"file", std::string("s.obj")}}, dir.path());
    ASSERT_TRUE(run.get<TriangleMesh>("mesh"));
    EXPECT_EQ(run.get<TriangleMesh>("mesh")->triangles.size(), 2u);
}

TEST(ReadMesh, RefusalsNameTheParameterAndTheFile) {
    TempDir dir;
    // No file set.
    const std::string unset = error_of([&] { run_node("ReadMesh", {}, {}); }, ErrorCode::BadParameter);
    EXPECT_NE(unset.find("parameter 'file'"), std::string::npos) << unset;
    // Missing, a folder, a bad header, an index out of range: the file parameter.
    const fs::path missing = dir / "missing.ply";
    expect_names(error_of([&] { run_node("ReadMesh", {}, {{"file", missing.string()}}); }, ErrorCode::FileNotFound),
                 "file", missing);
    fs::create_directory(dir / "folder.ply");
    expect_names(error_of([&] { run_node("ReadMesh", {}, {{"file", (dir / "folder.ply").string()}}); },
                          ErrorCode::BadFile),
                 "file", dir / "folder.ply");
    const fs::path header = write_text(dir / "header.ply", "plx\nformat ascii 1.0\nend_header\n");
    expect_names(error_of([&] { run_node("ReadMesh", {}, {{"file", header.string()}}); }, ErrorCode::BadFile),
                 "file", header);
    const fs::path index = write_text(dir / "index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    const std::string out_of_range =
        error_of([&] { run_node("ReadMesh", {}, {{"file", index.string()}}); }, ErrorCode::BadFile);
    expect_names(out_of_range, "file", index);
    EXPECT_NE(out_of_range.find("out of range"), std::string::npos) << out_of_range;
    // Declared counts over the limit, before anything is allocated: max_memory_mb.
    const fs::path huge =
        write_text(dir / "huge.off", "OFF\n1000000000 1000000000 0\n0 0 0\n");
    const std::string too_large = error_of(
        [&] { run_node("ReadMesh", {}, {{"file", huge.string()}, {"max_memory_mb", 1.0}}); }, ErrorCode::TooLarge);
    expect_names(too_large, "max_memory_mb", huge);
}

}  // namespace read_mesh_test
}  // namespace
}  // namespace pf::test
