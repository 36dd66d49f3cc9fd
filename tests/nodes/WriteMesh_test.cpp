#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "io/mesh/mesh_io.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace write_mesh_test {

namespace fs = std::filesystem;

// A tetrahedron with normals and one vertex scalar, with values that need all 9 digits.
std::shared_ptr<TriangleMesh> mesh() {
    auto m = std::make_shared<TriangleMesh>();
    m->vertices = {{0.1f, 1.0f / 3.0f, -2.5e-7f}, {1.234567e-6f, 0, 0}, {0, 7.0f / 9.0f, 1e-30f}, {-3e7f, 2.0f, 0.3f}};
    m->triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    m->normals = {{-0.57735027f, -0.57735027f, -0.57735027f}, {1, 0, 0}, {0, 0.70710678f, 0.70710678f}, {0, 0, -1}};
    m->vertex_scalars["rho"] = {-1.5e6f, 3.14159265f, 0.0f, 1.0f / 7.0f};
    return m;
}

Value value(std::shared_ptr<TriangleMesh> m) { return std::shared_ptr<const TriangleMesh>(std::move(m)); }

template <class T>
bool bit_equal(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

TEST(WriteMesh, RoundTripsExactlyInEveryFormat) {
    TempDir dir;
    const auto m = mesh();
    for (const char* ext : {"ply", "obj", "off"}) {
        SCOPED_TRACE(ext);
        const fs::path file = dir / (std::string("m.") + ext);
        auto run = run_node("WriteMesh", {{"mesh", value(m)}}, {{"file", file.string()}});
        EXPECT_EQ(std::get<std::string>(run.outputs.at("file")), fs::absolute(file).string());
        const TriangleMesh back = kernels::read_mesh(file);
        EXPECT_TRUE(bit_equal(back.vertices, m->vertices));
        EXPECT_TRUE(bit_equal(back.normals, m->normals));
        EXPECT_EQ(back.triangles, m->triangles);
        if (std::string(ext) == "ply") {
            EXPECT_TRUE(run.warnings.empty());
            ASSERT_EQ(back.vertex_scalars.size(), 1u);
            EXPECT_TRUE(bit_equal(back.vertex_scalars.at("rho"), m->vertex_scalars.at("rho")));
        } else {
            ASSERT_EQ(run.warnings.size(), 1u);
            EXPECT_NE(run.warnings[0].find("rho"), std::string::npos) << run.warnings[0];
            EXPECT_TRUE(back.vertex_scalars.empty());
        }
        // Through the ReadMesh node too.
        auto read = run_node("ReadMesh", {}, {{"file", file.string()}});
        EXPECT_TRUE(bit_equal(read.get<TriangleMesh>("mesh")->vertices, m->vertices));
    }
    EXPECT_EQ(folder(dir.path()), (std::vector<std::string>{"m.obj", "m.off", "m.ply"}));
}

TEST(WriteMesh, WritesTheDocumentedLayout) {
    TempDir dir;
    auto m = mesh();
    run_node("WriteMesh", {{"mesh", value(m)}}, {{"file", (dir / "a.ply").string()}});
    const std::string ply = file_text(dir / "a.ply");
    const std::string header =
        "ply\nformat binary_little_endian 1.0\ncomment written by plasmaflow WriteMesh\nelement vertex 4\n"
        "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
        "property float nz\nproperty float rho\nelement face 4\nproperty list uchar uint vertex_indices\nend_header\n";
    ASSERT_EQ(ply.substr(0, header.size()), header);
    EXPECT_EQ(ply.size(), header.size() + 4 * 7 * 4 + 4 * 13);
    // No normals: OBJ faces are "f a b c" (1-based), OFF is plain "OFF".
    m->normals.clear();
    run_node("WriteMesh", {{"mesh", value(m)}}, {{"file", (dir / "a.obj").string()}});
    const std::string obj = file_text(dir / "a.obj");
    EXPECT_NE(obj.find("\nf 1 3 2\n"), std::string::npos) << obj;
    EXPECT_NE(obj.find("\nv 0.1 0.33333334 -2.5e-07\n"), std::string::npos) << obj;
    EXPECT_EQ(obj.find("vn"), std::string::npos) << obj;
    run_node("WriteMesh", {{"mesh", value(m)}}, {{"file", (dir / "b.mesh").string()}, {"format", std::string("off")}});
    const std::string off = file_text(dir / "b.mesh");
    EXPECT_EQ(off.substr(0, 10), "OFF\n4 4 0\n") << off;
    EXPECT_NE(off.find("\n3 0 2 1\n"), std::string::npos) << off;
    EXPECT_TRUE(kernels::read_mesh(dir / "b.mesh").normals.empty());
}

TEST(WriteMesh, AnUnknownExtensionIsAnErrorNamingTheFile) {
    TempDir dir;
    const fs::path file = dir / "mesh.stl";
    const auto text = error_of([&] { run_node("WriteMesh", {{"mesh", value(mesh())}}, {{"file", file.string()}}); },
                               ErrorCode::BadParameter);
    expect_names(text, "file", file);
    EXPECT_NE(text.find(".stl"), std::string::npos) << text;
    EXPECT_TRUE(folder(dir.path()).empty());
}

TEST(WriteMesh, BadMeshesAreErrorsNamingTheInput) {
    TempDir dir;
    const fs::path file = dir / "x.ply";
    const auto check = [&](std::shared_ptr<TriangleMesh> m, const std::string& words) {
        const auto text = error_of([&] { run_node("WriteMesh", {{"mesh", value(m)}}, {{"file", file.string()}}); },
                                   ErrorCode::BadInput);
        EXPECT_NE(text.find("input 'mesh'"), std::string::npos) << text;
        EXPECT_NE(text.find(words), std::string::npos) << text;
    };
    auto m = mesh();
    m->triangles[2][1] = 4;
    check(m, "triangle 2 has vertex index 4 out of range (4 vertices)");
    m = mesh();
    m->normals.pop_back();
    check(m, "3 normals for 4 vertices");
    m = mesh();
    m->vertex_scalars["rho"].push_back(1);
    check(m, "vertex scalar 'rho' has 5 values");
    m = mesh();
    m->vertex_scalars["two words"] = std::vector<float>(4, 1.f);
    check(m, "'two words' cannot be a PLY property");
    EXPECT_TRUE(folder(dir.path()).empty());
}

TEST(WriteMesh, AFailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
    TempDir dir;
    const fs::path file = dir / "keep.ply";
    run_node("WriteMesh", {{"mesh", value(mesh())}}, {{"file", file.string()}});
    const std::string before = file_text(file);
    auto bad = mesh();
    bad->triangles.push_back({0, 1, 99});
    error_of([&] { run_node("WriteMesh", {{"mesh", value(bad)}}, {{"file", file.string()}}); }, ErrorCode::BadInput);
    EXPECT_EQ(file_text(file), before);
    EXPECT_EQ(folder(dir.path()), (std::vector<std::string>{"keep.ply"}));
    // A failure after the temporary file is written: the destination is a non-empty folder.
    fs::create_directories(dir / "busy.ply" / "inside");
    const auto text = error_of([&] { run_node("WriteMesh", {{"mesh", value(mesh())}}, {{"file", (dir / "busy.ply").string()}}); },
                               ErrorCode::WriteFailed);
    expect_names(text, "file", dir / "busy.ply");
    EXPECT_EQ(folder(dir.path()), (std::vector<std::string>{"busy.ply", "keep.ply"}));
    // A successful write replaces the old file.
    auto other = mesh();
    other->vertices[0][0] = 42;
    run_node("WriteMesh", {{"mesh", value(other)}}, {{"file", file.string()}});
    EXPECT_NE(file_text(file), before);
    EXPECT_EQ(folder(dir.path()), (std::vector<std::string>{"busy.ply", "keep.ply"}));
}

TEST(WriteMesh, RelativePathsGoToTheOutputFolderAndWritersAreNotCached) {
    TempDir dir;
    auto run = run_node("WriteMesh", {{"mesh", value(mesh())}}, {{"file", std::string("sub/s.off")}}, {}, dir.path());
    EXPECT_EQ(std::get<std::string>(run.outputs.at("file")), fs::absolute(dir / "sub/s.off").string());
    EXPECT_EQ(file_text(dir / "sub/s.off").substr(0, 5), "NOFF\n");
    EXPECT_FALSE(registry().find("WriteMesh")->decl.cacheable);
}

TEST(WriteMesh, AnEmptyMeshRoundTrips) {
    TempDir dir;
    for (const char* name : {"e.ply", "e.obj", "e.off"}) {
        run_node("WriteMesh", {{"mesh", value(std::make_shared<TriangleMesh>())}}, {{"file", (dir / name).string()}});
        const TriangleMesh back = kernels::read_mesh(dir / name);
        EXPECT_TRUE(back.vertices.empty() && back.triangles.empty()) << name;
    }
}

// ---- ReadMesh ----

std::string read_error(const fs::path& file, ErrorCode code, std::map<std::string, Value> extra = {}) {
    extra["file"] = file.string();
    return error_of([&] { run_node("ReadMesh", {}, extra); }, code);
}

// Writes `content` to dir/name and expects ReadMesh's one-line BadFile error containing `words`.
void expect_bad_file(const TempDir& dir, const std::string& name, const std::string& content, const std::string& words) {
    write_text(dir / name, content);
    const auto text = read_error(dir / name, ErrorCode::BadFile);
    expect_names(text, "file", dir / name);
    EXPECT_NE(text.find(words), std::string::npos) << text;
}

// The fuzzer's hand-made seeds and every input it ever found failing (tests/fuzz/seeds/): each
// reads, or fails with a UserError naming the file (under ASan in CI: no crash, no report).
TEST(ReadMesh, FuzzSeedsAndFoundInputsReadOrFailCleanly) {
    const fs::path seeds = fs::path(PLASMAFLOW_SOURCE_DIR) / "tests/fuzz/seeds";
    std::size_t files = 0;
    for (const auto& entry : fs::directory_iterator(seeds)) {
        SCOPED_TRACE(entry.path().string());
        ++files;
        try {
            const TriangleMesh m = kernels::read_mesh(entry.path(), std::uint64_t{64} << 20);
            for (const auto& t : m.triangles)
                for (auto v : t) ASSERT_LT(v, m.vertices.size());
        } catch (const UserError& e) {
            EXPECT_NE(e.format().find(entry.path().filename().string()), std::string::npos) << e.format();
        }
    }
    EXPECT_GE(files, 4u);
}

TEST(ReadMesh, AMissingFileIsOneLineNamingTheParameterAndFile) {
    TempDir dir;
    const auto text = read_error(dir / "none.ply", ErrorCode::FileNotFound);
    expect_names(text, "file", dir / "none.ply");
    EXPECT_NE(text.find("file not found"), std::string::npos) << text;
}

TEST(ReadMesh, GarbageHeadersAreMalformed) {
    TempDir dir;
    const auto check = [&](const std::string& name, const std::string& content, const std::string& words) {
        expect_bad_file(dir, name, content, words);
    };
    check("g.ply", "hello world\n\x01\x02", "does not start with 'ply'");
    check("h.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n", "no end_header");
    check("i.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n1\n", "header line 4");
    check("j.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "lacks x, y or z");
    check("g.off", "OFF\nthree 1 0\n", "malformed OFF header");
    check("h.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n18446744073709551615 0 1 2\n", "malformed face");
    check("g.obj", "v 1 2\n", "line 1: expected 3 numbers");
    check("h.obj", "v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 x\n", "malformed face vertex 'x'");
    check("data.bin", "\x7f" "ELF", "not a PLY, OBJ or OFF file");
}

TEST(ReadMesh, IndicesOutOfRangeAreErrors) {
    TempDir dir;
    const auto check = [&](const std::string& name, const std::string& content, const std::string& words) {
        expect_bad_file(dir, name, content, words);
    };
    check("a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "face 0: vertex index 3 out of range (3 vertices)");
    check("a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "face 0: vertex index 3 out of range (3 vertices)");
    check("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "vertex index -1 out of range");
    check("a.ply",
          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n",
          "face 0: vertex index -1 out of range");
    // Binary, through the writer: patch the last index to 7.
    auto m = mesh();
    const fs::path file = dir / "b.ply";
    kernels::write_mesh(file, *m, kernels::MeshFormat::Ply);
    std::string bytes = file_text(file);
    bytes[bytes.size() - 4] = 7;
    write_text(file, bytes);
    const auto text = read_error(file, ErrorCode::BadFile);
    EXPECT_NE(text.find("face 3: vertex index 7 out of range (4 vertices)"), std::string::npos) << text;
}

TEST(ReadMesh, TruncatedDataIsAnError) {
    TempDir dir;
    const fs::path file = dir / "t.ply";
    kernels::write_mesh(file, *mesh(), kernels::MeshFormat::Ply);
    const std::string full = file_text(file);
    for (std::size_t cut : {std::size_t{1}, std::size_t{13}, std::size_t{60}, std::size_t{100}}) {
        write_text(file, full.substr(0, full.size() - cut));
        const auto text = read_error(file, ErrorCode::BadFile);
        expect_names(text, "file", file);
        EXPECT_NE(text.find("truncated"), std::string::npos) << text;
    }
    write_text(dir / "t.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n");
    EXPECT_NE(read_error(dir / "t.off", ErrorCode::BadFile).find("truncated"), std::string::npos);
}

TEST(ReadMesh, AbsurdCountsAreRefusedBeforeAllocating) {
    TempDir dir;
    const fs::path file = dir / "huge.ply";
    write_text(file, "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                     "property float y\nproperty float z\nelement face 9000000000000\n"
                     "property list uchar uint vertex_indices\nend_header\n");
    auto text = read_error(file, ErrorCode::TooLarge);
    expect_names(text, "max_memory_mb", file);
    EXPECT_NE(text.find("4000000000 vertices"), std::string::npos) << text;
    // Under the memory limit but not in the file: truncated, found before allocating.
    write_text(file, "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n"
                     "property float y\nproperty float z\nend_header\n");
    text = read_error(file, ErrorCode::BadFile, {{"max_memory_mb", 1e6}});
    EXPECT_NE(text.find("truncated"), std::string::npos) << text;
    write_text(dir / "huge.off", "OFF\n100000000 1 0\n0 0 0\n");
    text = read_error(dir / "huge.off", ErrorCode::TooLarge, {{"max_memory_mb", 10.0}});
    expect_names(text, "max_memory_mb", dir / "huge.off");
    write_text(dir / "big.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n"
                                "property float y\nproperty float z\nend_header\n");
    text = read_error(dir / "big.ply", ErrorCode::BadFile, {{"max_memory_mb", 1e9}});
    EXPECT_NE(text.find("2^32"), std::string::npos) << text;
    // Any limit is fine for a genuine file.
    kernels::write_mesh(dir / "ok.ply", *mesh(), kernels::MeshFormat::Ply);
    EXPECT_EQ(run_node("ReadMesh", {}, {{"file", (dir / "ok.ply").string()}, {"max_memory_mb", 1e300}})
                  .get<TriangleMesh>("mesh")->vertices.size(), 4u);
}

TEST(ReadMesh, ReadsMeshesFromElsewhere) {
    TempDir dir;
    // ASCII PLY with a quad, an extra element, a double property and a list on the vertex.
    write_text(dir / "q.ply",
               "ply\r\nformat ascii 1.0\r\ncomment from elsewhere\r\nelement vertex 4\r\nproperty double x\r\n"
               "property double y\r\nproperty double z\r\nproperty uchar red\r\nelement face 1\r\n"
               "property list uchar int vertex_index\r\nelement edge 1\r\nproperty int a\r\nproperty int b\r\n"
               "end_header\r\n0 0 0 255\r\n1 0 0 0\r\n1 1 0 7\r\n0 1 0 1\r\n4 0 1 2 3\r\n0 1\r\n");
    TriangleMesh m = *run_node("ReadMesh", {}, {{"file", (dir / "q.ply").string()}}).get<TriangleMesh>("mesh");
    EXPECT_EQ(m.vertices.size(), 4u);
    EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}}));
    EXPECT_EQ(m.vertex_scalars.at("red"), (std::vector<float>{255, 0, 7, 1}));
    // OBJ with texture coordinates, groups, negative indices and v/vt/vn corners.
    write_text(dir / "q.obj",
               "# comment\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
               "usemtl m\ns off\nf -4/1/1 -3/1/1 -2/1/1 -1/1/1\n");
    m = kernels::read_mesh(dir / "q.obj");
    EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}}));
    EXPECT_EQ(m.normals, (std::vector<std::array<float, 3>>(4, {0, 0, 1})));
    // OFF with comments, counts on the header line and colours after a face.
    write_text(dir / "q.off", "# c\nOFF 3 1 0\n# vertices\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n");
    m = kernels::read_mesh(dir / "q.off");
    EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}}));
    // Big-endian binary PLY.
    std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 1\nproperty list uchar ushort vertex_indices\nend_header\n";
    const float coords[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0.5f};
    for (float f : coords) {
        unsigned char b[4];
        std::memcpy(b, &f, 4);
        for (int i = 3; i >= 0; --i) be += static_cast<char>(b[i]);
    }
    be += std::string("\x03\x00\x00\x00\x01\x00\x02", 7);
    write_text(dir / "be.ply", be);
    m = kernels::read_mesh(dir / "be.ply");
    EXPECT_EQ(m.vertices[2], (std::array<float, 3>{0, 1, 0.5f}));
    EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}}));
}

TEST(ReadMesh, CorruptedFilesAreUserErrorsNeverCrashes) {
    TempDir dir;
    std::mt19937 rng(12345);  // stated seed: the same corruptions every run
    for (const char* name : {"c.ply", "c.obj", "c.off"}) {
        const fs::path file = dir / name;
        kernels::write_mesh(file, *mesh(), *kernels::mesh_format_from_extension(file));
        const std::string good = file_text(file);
        for (int trial = 0; trial < 300; ++trial) {
            std::string bad = good;
            if (trial % 3 == 0) {
                bad.resize(std::uniform_int_distribution<std::size_t>(0, good.size())(rng));
            } else {
                for (int k = 0; k < 1 + trial % 4; ++k)
                    bad[std::uniform_int_distribution<std::size_t>(0, bad.size() - 1)(rng)] =
                        static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
            }
            write_text(file, bad);
            try {
                const TriangleMesh m = kernels::read_mesh(file, 64u << 20);
                for (const auto& t : m.triangles)
                    for (std::uint32_t i : t) ASSERT_LT(i, m.vertices.size()) << name << " trial " << trial;
            } catch (const UserError& e) {
                EXPECT_EQ(e.format().find('\n'), std::string::npos) << e.format();
            }
        }
    }
}

}  // namespace write_mesh_test
}  // namespace
}  // namespace pf::test
