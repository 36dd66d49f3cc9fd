// WriteHDF5's NAME.xdmf: its text, and (where pvpython exists) what ParaView's two XDMF readers
// show of it, checked point by point against the written values under the documented axis rule:
// ParaView (X, Y, Z) = our (z, y, x), vector components likewise.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "io/hdf5/hdf5_file.hpp"
#include "io/xdmf/xdmf.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace write_hdf5_xdmf_test {

namespace fs = std::filesystem;
using json = nlohmann::json;

// An anisotropic grid: every axis has its own size, spacing and origin, so a swapped axis shows.
const Grid3 kGrid{{5, 7, 9}, {1e-6, 2e-6, 0.5e-6}, {-3e-6, 1e-6, 10e-6}};

double rho_at(std::size_t i, std::size_t j, std::size_t k) { return 100.0 * i + 10.0 * j + k; }
float phi_at(std::size_t i, std::size_t j, std::size_t k) { return -static_cast<float>(i + 2 * j + 3 * k); }
// Component c (0 = x) of E: the component in the thousands, the sample's (i, j, k) below.
float e_at(int c, std::size_t i, std::size_t j, std::size_t k) {
    return static_cast<float>(1000 * (c + 1) + 100 * i + 10 * j + k);
}

template <class T, class F>
std::vector<T> sampled(F f) {
    std::vector<T> v(kGrid.size());
    for (std::size_t i = 0; i < kGrid.dims[0]; ++i)
        for (std::size_t j = 0; j < kGrid.dims[1]; ++j)
            for (std::size_t k = 0; k < kGrid.dims[2]; ++k) v[kGrid.index(i, j, k)] = f(i, j, k);
    return v;
}

// The point of sample (i, j, k) in our frame (x, y, z), m.
Vec3 position(std::size_t i, std::size_t j, std::size_t k) {
    const std::array<std::size_t, 3> n{i, j, k};
    Vec3 p{};
    for (int a = 0; a < 3; ++a) p[a] = kGrid.origin[a] + static_cast<double>(n[a]) * kGrid.spacing[a];
    return p;
}

// The axis rule: ParaView's (X, Y, Z) is our (z, y, x).
std::array<double, 3> in_paraview(const std::array<double, 3>& ours) { return {ours[2], ours[1], ours[0]}; }

std::shared_ptr<const Polylines> lines() {
    auto l = std::make_shared<Polylines>();
    l->vertices = {{1e-6f, 2e-6f, 3e-6f}, {2e-6f, 2e-6f, 3e-6f}, {3e-6f, 2.5e-6f, 3e-6f},  // line 0
                   {-1e-6f, 0, 5e-6f}, {-1e-6f, 0, 6e-6f}};                               // line 2
    l->offsets = {0, 3, 3, 5};  // line 1 has no vertices
    l->vertex_scalars["magnitude"] = {1, 2, 3, 4, 5};
    return l;
}

std::shared_ptr<const Particles> particles() {
    auto p = std::make_shared<Particles>();
    p->species = "electrons";
    p->position = {std::vector<double>{1e-6, 2e-6, 3e-6, 4e-6}, {-1e-6, -2e-6, -3e-6, -4e-6}, {7e-6, 5e-6, 3e-6, 1e-6}};
    p->attributes["weight"] = {{10, 20, 30, 40}, ""};
    return p;
}

ValueMap inputs() {
    auto rho = std::make_shared<const ScalarField3D>(kGrid, sampled<double>(rho_at), "rho", "C/m^3");
    auto phi = std::make_shared<const ScalarField3D>(kGrid, sampled<float>(phi_at), "phi", "V");
    std::array<SampleBuffer, 3> e;
    for (int c = 0; c < 3; ++c) e[c] = sampled<float>([c](auto i, auto j, auto k) { return e_at(c, i, j, k); });
    auto vec = std::make_shared<const VectorField3D>(kGrid, std::move(e), "E", "V/m");
    return {{"field", rho}, {"field2", phi}, {"vector", vec}, {"lines", lines()}, {"particles", particles()}};
}

std::map<std::string, Value> params_for(const fs::path& file) {
    return {{"file", file.string()}, {"lines_name", std::string("/field_lines")}};
}

std::size_t count_of(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// Minimal well-formedness: every element is closed in order; "" when fine, else what is wrong.
std::string unbalanced_tag(const std::string& xml) {
    std::vector<std::string> open;
    for (auto lt = xml.find('<'); lt != std::string::npos; lt = xml.find('<', lt + 1)) {
        const auto gt = xml.find('>', lt);
        if (gt == std::string::npos) return "unterminated tag";
        const std::string tag = xml.substr(lt + 1, gt - lt - 1);
        if (tag.empty() || tag[0] == '?' || tag[0] == '!') continue;
        const std::string name = tag.substr(tag[0] == '/', tag.find_first_of(" />", 1) - (tag[0] == '/'));
        if (tag[0] == '/') {
            if (open.empty() || open.back() != name)
                return "</" + name + "> closes " + (open.empty() ? "nothing" : open.back());
            open.pop_back();
        } else if (tag.back() != '/') {
            open.push_back(name);
        }
    }
    return open.empty() ? "" : "<" + open.back() + "> is never closed";
}

std::vector<std::uint32_t> read_u32(const fs::path& file, const std::string& path) {
    h5::Silence silence;
    h5::File f = h5::open_file(file);
    h5::Dataset d = h5::open_dataset(f, path, file);
    std::vector<std::uint32_t> v(h5::shape_of(d).at(0));
    H5Dread(d, H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    return v;
}

bool has_dataset(const fs::path& file, const std::string& path) {
    h5::Silence silence;
    h5::File f = h5::open_file(file);
    return H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0;
}

TEST(WriteHDF5Xdmf, PolylineTopologyListsEachLineWithVerticesAsACell) {
    EXPECT_EQ(xdmf::polyline_topology({0, 3, 3, 5}), (std::vector<std::uint32_t>{2, 3, 0, 1, 2, 2, 2, 3, 4}));
    EXPECT_EQ(xdmf::polyline_cells({0, 3, 3, 5}), 2u);
    EXPECT_TRUE(xdmf::polyline_topology({0}).empty());
}

TEST(WriteHDF5Xdmf, DescribesTheWrittenDatasetsBesideTheFile) {
    TempDir dir;
    const fs::path h5 = dir / "run.h5";
    run_node("WriteHDF5", inputs(), params_for(h5));
    const std::string xml = file_text(dir / "run.xdmf");
    ASSERT_FALSE(xml.empty());
    EXPECT_EQ(unbalanced_tag(xml), "");
    EXPECT_NE(xml.find("<Xdmf Version=\"3.0\">"), std::string::npos);
    EXPECT_NE(xml.find("<Information Name=\"axes\""), std::string::npos);
    // Referenced by file name only, so the pair can move together.
    EXPECT_EQ(xml.find(dir.path().string()), std::string::npos);
    for (const char* item : {">run.h5:/rho<", ">run.h5:/phi<", ">run.h5:/E<", ">run.h5:/field_lines/vertices<",
                             ">run.h5:/field_lines/xdmf_topology<", ">run.h5:/field_lines/magnitude<",
                             ">run.h5:/electrons/x<", ">run.h5:/electrons/weight<"})
        EXPECT_NE(xml.find(item), std::string::npos) << item;
    // rho, phi and E share the one grid; E is three slices of its dataset (nothing copied).
    EXPECT_EQ(count_of(xml, "TopologyType=\"3DCoRectMesh\" Dimensions=\"5 7 9\""), 1u);
    EXPECT_EQ(count_of(xml, "<Grid "), 3u);
    EXPECT_NE(xml.find("Function=\"JOIN($0, $1, $2)\""), std::string::npos);
    EXPECT_NE(xml.find(">-3e-06 1e-06 1e-05<"), std::string::npos) << "origin, slowest axis first";
    EXPECT_NE(xml.find(">1e-06 2e-06 5e-07<"), std::string::npos) << "spacing, slowest axis first";
    EXPECT_NE(xml.find("Precision=\"4\" Format=\"HDF\">run.h5:/phi<"), std::string::npos);
    EXPECT_NE(xml.find("Precision=\"8\" Format=\"HDF\">run.h5:/rho<"), std::string::npos);
    EXPECT_NE(xml.find("TopologyType=\"Mixed\" NumberOfElements=\"2\""), std::string::npos);
    EXPECT_NE(xml.find("TopologyType=\"Polyvertex\" NumberOfElements=\"4\""), std::string::npos);
    EXPECT_EQ(read_u32(h5, "/field_lines/xdmf_topology"), (std::vector<std::uint32_t>{2, 3, 0, 1, 2, 2, 2, 3, 4}));
}

TEST(WriteHDF5Xdmf, OffWritesNeitherTheDescriptionNorItsTopology) {
    TempDir dir;
    auto params = params_for(dir / "run.h5");
    params["xdmf"] = false;
    run_node("WriteHDF5", inputs(), params);
    EXPECT_TRUE(fs::exists(dir / "run.h5"));
    EXPECT_FALSE(fs::exists(dir / "run.xdmf"));
    EXPECT_FALSE(has_dataset(dir / "run.h5", "/field_lines/xdmf_topology"));
}

TEST(WriteHDF5Xdmf, AFileThatTheDescriptionWouldReplaceIsRefused) {
    TempDir dir;
    const fs::path file = dir / "run.xdmf";
    const auto text = error_of([&] { run_node("WriteHDF5", inputs(), params_for(file)); }, ErrorCode::BadParameter);
    expect_names(text, "file", file);
    EXPECT_FALSE(fs::exists(file));
}

TEST(WriteHDF5Xdmf, AnUnwritableDescriptionIsAnErrorNamingTheXdmfParameter) {
    TempDir dir;
    fs::create_directories(dir / "run.xdmf" / "in_the_way");  // a non-empty folder: the rename fails
    const auto text = error_of([&] { run_node("WriteHDF5", inputs(), params_for(dir / "run.h5")); }, ErrorCode::WriteFailed);
    expect_names(text, "xdmf", dir / "run.xdmf");
    EXPECT_TRUE(fs::exists(dir / "run.h5"));
}

// ---- What ParaView shows (pvpython, ParaView 5.11) ----

std::string find_on_path(const std::string& program) {
    const char* path = std::getenv("PATH");
    std::istringstream dirs(path ? path : "");
    for (std::string d; std::getline(dirs, d, ':');)
        if (!d.empty() && fs::exists(fs::path(d) / program)) return (fs::path(d) / program).string();
    return {};
}

std::string quoted(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

// Runs tests/paraview/read_xdmf.py with one reader; its JSON line, or a failure with the output.
json paraview_view(const std::string& pvpython, const fs::path& xdmf, const std::string& reader, const json& probes) {
    const std::string script = PLASMAFLOW_SOURCE_DIR "/tests/paraview/read_xdmf.py";
    const std::string command = "timeout 300 " + quoted(pvpython) + " " + quoted(script) + " " + quoted(xdmf.string()) +
                                " " + reader + " " + quoted(probes.dump()) + " 2>&1";
    std::string output;
    if (FILE* p = ::popen(command.c_str(), "r")) {
        std::array<char, 4096> buf{};
        for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) output.append(buf.data(), n);
        ::pclose(p);
    }
    const std::string mark = "XDMF_JSON ";
    const auto at = output.find(mark);
    if (at == std::string::npos) {
        ADD_FAILURE() << reader << " printed no result:\n" << output;
        return json::object();
    }
    return json::parse(output.substr(at + mark.size(), output.find('\n', at) - at - mark.size()));
}

// ParaView's block with `points` points (each of ours has a distinct count); null when none.
json block_with(const json& view, std::size_t points) {
    for (const json& b : view.value("blocks", json::array()))
        if (b.at("points") == points) return b;
    return nullptr;
}

struct Probe {
    std::array<double, 3> at;  // in ParaView's frame
    std::map<std::string, std::vector<double>> values;
};

// Each probe found its point and that point's values; arrays in `may_lack` may be absent.
void expect_probes(const json& block, const std::vector<Probe>& probes, std::size_t first,
                   const std::set<std::string>& may_lack, const std::string& what) {
    for (std::size_t p = 0; p < probes.size(); ++p) {
        SCOPED_TRACE(what + " probe " + std::to_string(p));
        const json& got = block.at("probes").at(first + p);
        EXPECT_EQ(got.at("distance").get<double>(), 0.0) << got.dump();
        for (const auto& [name, expected] : probes[p].values) {
            if (!got.at("values").contains(name) && may_lack.contains(name)) continue;
            EXPECT_EQ(got.at("values").value(name, std::vector<double>{}), expected) << name << ": " << got.dump();
        }
    }
}

// What a reader must show. XDMFReader shows everything; ParaView 5.11's Xdmf3ReaderS only the
// scalar fields (see io/xdmf/xdmf.hpp). What a reader shows must be right either way.
struct Reader {
    std::string name;
    bool shows_all = true;
};

TEST(WriteHDF5Xdmf, ParaViewShowsTrueCoordinatesWithAxesRelabelledZYX) {
    const std::string pvpython = find_on_path("pvpython");
    if (pvpython.empty()) GTEST_SKIP() << "pvpython (ParaView) is not on PATH: ParaView's view of the .xdmf is not checked";
    TempDir dir;
    run_node("WriteHDF5", inputs(), params_for(dir / "run.h5"));

    // Probes in ParaView's frame by the axis rule, with the values written there.
    std::vector<Probe> field, line, particle;
    const std::vector<std::array<std::size_t, 3>> samples{{0, 0, 0}, {4, 6, 8}, {1, 2, 3}, {4, 0, 8}, {0, 6, 1}};
    for (const auto& [i, j, k] : samples) {
        const auto e = [&](int c) { return static_cast<double>(e_at(c, i, j, k)); };
        field.push_back({in_paraview(position(i, j, k)),
                         {{"rho", {rho_at(i, j, k)}}, {"phi", {phi_at(i, j, k)}}, {"E", {e(2), e(1), e(0)}}}});
    }
    const auto l = lines();
    for (std::size_t v = 0; v < l->vertices.size(); ++v) {
        const auto& p = l->vertices[v];
        line.push_back({in_paraview({p[0], p[1], p[2]}), {{"magnitude", {l->vertex_scalars.at("magnitude")[v]}}}});
    }
    const auto ps = particles();
    for (std::size_t n = 0; n < ps->count(); ++n)
        particle.push_back({in_paraview({ps->position[0][n], ps->position[1][n], ps->position[2][n]}),
                            {{"weight", {ps->attributes.at("weight").values[n]}}}});
    json probes = json::array();
    for (const auto* set : {&field, &line, &particle})
        for (const Probe& p : *set) probes.push_back(p.at);

    for (const Reader& reader : {Reader{"XDMFReader", true}, Reader{"Xdmf3ReaderS", false}}) {
        SCOPED_TRACE(reader.name);
        const json view = paraview_view(pvpython, dir / "run.xdmf", reader.name, probes);
        if (view.empty()) continue;
        const json grid = block_with(view, kGrid.size());
        ASSERT_FALSE(grid.is_null()) << "no field grid: " << view.dump();
        const Vec3 lo = position(0, 0, 0), hi = position(4, 6, 8);
        const std::vector<double> bounds{lo[2], hi[2], lo[1], hi[1], lo[0], hi[0]};
        for (std::size_t b = 0; b < 6; ++b) EXPECT_NEAR(grid.at("bounds").at(b).get<double>(), bounds[b], 1e-18) << b;
        const std::set<std::string> may_lack = reader.shows_all ? std::set<std::string>{} : std::set<std::string>{"E"};
        expect_probes(grid, field, 0, may_lack, "field");

        const json polylines = block_with(view, l->vertices.size());
        EXPECT_TRUE(!reader.shows_all || !polylines.is_null()) << "no lines: " << view.dump();
        if (!polylines.is_null()) {
            EXPECT_EQ(polylines.value("cell_sizes", std::vector<int>{}), (std::vector<int>{3, 2}));
            expect_probes(polylines, line, field.size(), {}, "line vertex");
        }
        const json electrons = block_with(view, ps->count());
        EXPECT_TRUE(!reader.shows_all || !electrons.is_null()) << "no particles: " << view.dump();
        if (!electrons.is_null()) {
            EXPECT_EQ(electrons.value("cells", 0), 4);
            expect_probes(electrons, particle, field.size() + line.size(), {}, "particle");
        }
    }
}

}  // namespace write_hdf5_xdmf_test
}  // namespace
}  // namespace pf::test
