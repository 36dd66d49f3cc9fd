// Outputs that explain themselves: every writer embeds the run's provenance record, `plasmaflow
// provenance` prints it, `plasmaflow reproduce` reruns it and compares.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/sha256.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/provenance/provenance_io.hpp"
#include "io/png/png_io.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace provenance_cli_test {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kSource = PLASMAFLOW_SOURCE_DIR;
const std::string kWakefield = kSource + "/graphs/wakefield.json";
const std::string kEfield = kSource + "/graphs/efield.json";
const std::vector<std::string> kSmall = {"--set", "wake.dims=[24,32,32]", "--set", "render.width=96",
                                         "--set", "render.height=64", "--set", "render.method=raycast",
                                         "--threads", "2"};

CliResult run_wakefield(const fs::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"run", kWakefield, "--out", out.string()};
    args.insert(args.end(), kSmall.begin(), kSmall.end());
    args.insert(args.end(), extra.begin(), extra.end());
    return cli(args);
}

json record_of(const fs::path& file) {
    const std::string text = kernels::read_provenance(file);
    EXPECT_FALSE(text.empty()) << file;
    return text.empty() ? json::object() : json::parse(text);
}

TEST(ProvenanceCli, EveryWriterEmbedsTheRecordOfItsRun) {
    TempDir dir;
    const CliResult r = run_wakefield(dir / "out", {"--set", "write_mesh.file=sheath.obj"});
    ASSERT_EQ(r.code, 0) << r.err;
    const CliResult off = run_wakefield(dir / "off", {"--set", "write_mesh.file=sheath.off", "--output", "write_mesh"});
    ASSERT_EQ(off.code, 0) << off.err;
    const CliResult ply = run_wakefield(dir / "ply", {"--output", "write_mesh"});
    ASSERT_EQ(ply.code, 0) << ply.err;
    const std::vector<std::pair<fs::path, std::string>> files = {
        {dir / "out/wakefield.png", "write_png"}, {dir / "out/wakefield.h5", "write"},
        {dir / "out/protons.h5", "write_protons"}, {dir / "out/sheath.obj", "write_mesh"},
        {dir / "off/sheath.off", "write_mesh"},    {dir / "ply/sheath.ply", "write_mesh"}};
    for (const auto& [file, node] : files) {
        SCOPED_TRACE(file.string());
        const json rec = record_of(file);
        EXPECT_EQ(rec.value("format", ""), "plasmaflow-provenance");
        EXPECT_EQ(rec["written_by"]["node"], node);
        EXPECT_EQ(rec["written_by"]["file"], file.filename().string());
        EXPECT_EQ(rec["graph_file"], fs::absolute(kWakefield).lexically_normal().string());
        EXPECT_EQ(rec["run"]["threads"], 2);
        ASSERT_TRUE(rec["run"]["command"].is_array());
        EXPECT_EQ(rec["run"]["command"][0], "plasmaflow");
        EXPECT_EQ(rec["run"]["command"][1], "run");
        EXPECT_FALSE(rec["software"]["plasmaflow"]["commit"].get<std::string>().empty());
        EXPECT_TRUE(rec["software"]["libraries"].contains("HDF5"));
        EXPECT_TRUE(rec["software"]["libraries"].contains("FFTW"));
        EXPECT_TRUE(rec["software"]["libraries"].contains("CGAL"));
        EXPECT_TRUE(rec["software"]["libraries"].contains("TBB"));
        EXPECT_TRUE(rec["inputs"].empty()) << "the built-in wakefield reads no file";
        // The --set is applied in the embedded graph, and the defaults are filled in.
        for (const auto& n : rec["graph"]["nodes"]) {
            if (n["id"] == "wake") {
                EXPECT_EQ(n["params"]["dims"], json::array({24, 32, 32}));
            }
            if (n["id"] == "potential") {
                EXPECT_TRUE(n["params"].contains("boundary"));
            }
        }
    }
    // The files still read back as before: the record changes nothing else.
    EXPECT_EQ(render::read_png(dir / "out/wakefield.png").width, 96u);
}

TEST(ProvenanceCli, AReproductionFromThePngIsIdentical) {
    TempDir dir;
    ASSERT_EQ(run_wakefield(dir / "out").code, 0);
    const CliResult r = cli({"reproduce", (dir / "out/wakefield.png").string(), "--out", (dir / "again").string()});
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("reproduction: identical"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir / "again/wakefield.png"));
    EXPECT_FALSE(fs::exists(dir / "again/wakefield.h5")) << "only the writer of that file and its ancestors run";
    // The reproduction carries its own record, naming the command that made it.
    const json rec = record_of(dir / "again/wakefield.png");
    EXPECT_EQ(rec["run"]["command"][1], "reproduce");
    // HDF5 and mesh outputs reproduce too.
    for (const char* f : {"wakefield.h5", "sheath.ply"}) {
        const CliResult h = cli({"reproduce", (dir / "out" / f).string(), "--out", (dir / "again").string()});
        EXPECT_EQ(h.code, 0) << f << h.err;
        EXPECT_NE(h.out.find("reproduction: identical"), std::string::npos) << f << h.out;
    }
    // Into its own folder it would replace the original: refused.
    const CliResult self = cli({"reproduce", (dir / "out/sheath.ply").string(), "--out", (dir / "out").string()});
    EXPECT_EQ(self.code, 2);
    EXPECT_NE(self.err.find("would replace"), std::string::npos) << self.err;
}

// rho from the built-in wakefield, as an input file for the efield graph.
fs::path density_file(const TempDir& dir, const std::string& dims, const std::string& name) {
    const fs::path out = dir / ("rho_" + name);
    const CliResult r = cli({"run", kWakefield, "--out", out.string(), "--set", "wake.dims=" + dims, "--output", "write"});
    EXPECT_EQ(r.code, 0) << r.err;
    return out / "wakefield.h5";
}

TEST(ProvenanceCli, InputFilesAreHashedAndAChangedInputIsDetected) {
    TempDir dir;
    const fs::path input = dir / "rho.h5";
    fs::copy_file(density_file(dir, "[16,20,24]", "a"), input);
    const CliResult r = cli({"run", kEfield, "--set", "read.file=" + input.string(), "--set", "read.dataset=/rho",
                             "--out", (dir / "out").string(), "--report", (dir / "report.json").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    const fs::path output = dir / "out/efield.h5";
    const json rec = record_of(output);
    ASSERT_EQ(rec["inputs"].size(), 1u);
    EXPECT_EQ(rec["inputs"][0]["path"], input.string());
    EXPECT_EQ(rec["inputs"][0]["node"], "read");
    EXPECT_EQ(rec["inputs"][0]["size"], fs::file_size(input));
    EXPECT_EQ(rec["inputs"][0]["sha256"], sha256_of_file(input));
    // The run report lists the file the reader read.
    std::ifstream report(dir / "report.json");
    const json rep = json::parse(report);
    bool listed = false;
    for (const auto& n : rep["nodes"])
        if (n["id"] == "read") listed = n["files_read"][0]["sha256"] == sha256_of_file(input);
    EXPECT_TRUE(listed) << rep.dump(1);

    // `provenance` prints the record readably, and --graph gives a graph that runs.
    const CliResult p = cli({"provenance", output.string(), "--graph", (dir / "g.json").string()});
    ASSERT_EQ(p.code, 0) << p.err;
    EXPECT_NE(p.out.find("node 'write' (WriteHDF5)"), std::string::npos) << p.out;
    EXPECT_NE(p.out.find(input.string()), std::string::npos) << p.out;
    EXPECT_NE(p.out.find("sha256 " + sha256_of_file(input)), std::string::npos) << p.out;
    EXPECT_NE(p.out.find("read.dataset = /rho"), std::string::npos) << p.out;
    EXPECT_EQ(cli({"validate", (dir / "g.json").string()}).code, 0);
    const CliResult as_json = cli({"provenance", output.string(), "--json"});
    EXPECT_EQ(json::parse(as_json.out)["inputs"][0]["path"], input.string());

    // Same content: identical. Other content under the same name: a warning naming the file,
    // and the output is reported different (exit 1).
    const CliResult same = cli({"reproduce", output.string(), "--out", (dir / "same").string()});
    EXPECT_EQ(same.code, 0) << same.err;
    EXPECT_NE(same.out.find("reproduction: identical"), std::string::npos) << same.out;
    EXPECT_EQ(same.err.find("has changed"), std::string::npos) << same.err;
    fs::copy_file(density_file(dir, "[16,20,24]", "b"), input, fs::copy_options::overwrite_existing);
    {
        // Same shape, other values: scale the density in place.
        h5::File f(H5Fopen(input.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        h5::Dataset d(H5Dopen2(f, "/rho", H5P_DEFAULT));
        std::vector<float> v(16 * 20 * 24);
        ASSERT_GE(H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
        for (float& x : v) x *= 2.0f;
        ASSERT_GE(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
    }
    const CliResult changed = cli({"reproduce", output.string(), "--out", (dir / "changed").string()});
    EXPECT_EQ(changed.code, 1) << changed.out << changed.err;
    EXPECT_NE(changed.err.find("warning: input file " + input.string()), std::string::npos) << changed.err;
    EXPECT_NE(changed.err.find("has changed since"), std::string::npos) << changed.err;
    EXPECT_NE(changed.out.find("reproduction: different"), std::string::npos) << changed.out;
    // A missing input is an error before anything runs.
    fs::remove(input);
    const CliResult missing = cli({"reproduce", output.string(), "--out", (dir / "missing").string()});
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("input file " + input.string() + " (read by node 'read') is missing"), std::string::npos)
        << missing.err;
}

TEST(ProvenanceCli, NoHashListsInputsWithoutTheirHash) {
    TempDir dir;
    const fs::path input = density_file(dir, "[12,12,12]", "a");
    ASSERT_EQ(cli({"run", kEfield, "--set", "read.file=" + input.string(), "--set", "read.dataset=/rho", "--out",
                   (dir / "out").string(), "--no-hash"})
                  .code,
              0);
    const json rec = record_of(dir / "out/efield.h5");
    ASSERT_EQ(rec["inputs"].size(), 1u);
    EXPECT_TRUE(rec["inputs"][0]["sha256"].is_null());
    const CliResult p = cli({"provenance", (dir / "out/efield.h5").string()});
    EXPECT_NE(p.out.find("not computed (--no-hash)"), std::string::npos) << p.out;
}

TEST(ProvenanceCli, OpenPmdOutputStaysValidOpenPmd) {
    TempDir dir;
    const fs::path graph = dir / "opmd.json";
    std::ofstream(graph) << R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [ {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [12, 16, 16]}},
                 {"id": "write", "type": "WriteOpenPMD", "params": {"file": "series.h5"}} ],
      "links": [ {"from": "wake.rho", "to": "write.field"} ]})";
    ASSERT_EQ(cli({"run", graph.string(), "--out", (dir / "out").string()}).code, 0);
    const fs::path file = dir / "out/series.h5";
    EXPECT_EQ(record_of(file)["written_by"]["type"], "WriteOpenPMD");
    h5::Silence silence;
    h5::File f = h5::open_file(file);
    // openPMD 1.1.0's required root attributes, with their meaning unchanged.
    for (const char* a : {"openPMD", "openPMDextension", "basePath", "meshesPath", "iterationEncoding",
                          "iterationFormat"})
        EXPECT_TRUE(h5::has_attribute(f, a)) << a;
    EXPECT_EQ(h5::read_text_attribute(f, "software", file).value_or(""), "plasmaflow");
    EXPECT_EQ(h5::read_text_attribute(f, "openPMD", file).value_or(""), "1.1.0");
    // And it reads back as openPMD, in openPMD terms.
    const CliResult inspect = cli({"inspect", file.string()});
    EXPECT_EQ(inspect.code, 0) << inspect.err;
    EXPECT_EQ(inspect.err.find("warning"), std::string::npos) << inspect.err;
    EXPECT_NE(inspect.out.find("rho"), std::string::npos) << inspect.out;
}

TEST(ProvenanceCli, FilesWithoutARecordAndBadArgumentsAreClearErrors) {
    TempDir dir;
    Image img;
    img.width = 2;
    img.height = 2;
    img.rgba.assign(16, 255);
    render::write_png(dir / "plain.png", img);
    const CliResult plain = cli({"provenance", (dir / "plain.png").string()});
    EXPECT_EQ(plain.code, 2);
    EXPECT_NE(plain.err.find("no plasmaflow provenance record"), std::string::npos) << plain.err;
    const CliResult missing = cli({"reproduce", (dir / "nope.png").string()});
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("file not found"), std::string::npos) << missing.err;
    std::ofstream(dir / "junk.bin") << "not an output";
    const CliResult junk = cli({"provenance", (dir / "junk.bin").string()});
    EXPECT_EQ(junk.code, 2);
    EXPECT_NE(junk.err.find("not a file plasmaflow writes"), std::string::npos) << junk.err;
    EXPECT_EQ(cli({"provenance"}).code, 2);
    EXPECT_EQ(cli({"reproduce", "a.png", "--threads", "zero"}).code, 2);
}

TEST(ProvenancePng, TextChunksRoundTripAndLongRecordsFit) {
    TempDir dir;
    Image img;
    img.width = 3;
    img.height = 2;
    for (int i = 0; i < 24; ++i) img.rgba.push_back(static_cast<std::uint8_t>(10 * i));
    const std::string big(300000, 'x');  // a large graph: iTXt has no practical size limit
    render::write_png(dir / "t.png", img, {{"plasmaflow-provenance", big}, {"Comment", "hello"}});
    const auto texts = render::read_png_texts(dir / "t.png");
    ASSERT_EQ(texts.size(), 2u);
    EXPECT_EQ(texts[0].second, big);
    EXPECT_EQ(texts[1].first, "Comment");
    EXPECT_EQ(render::read_png(dir / "t.png").rgba, img.rgba);
    EXPECT_THROW(render::write_png(dir / "u.png", img, {{"", "x"}}), std::runtime_error);
}

}  // namespace provenance_cli_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace provenance_cli_test {

TEST(ProvenanceHdf5, ARecordLargerThanTheCompactAttributeLimitFits) {
    TempDir dir;
    const std::filesystem::path file = dir / "big.h5";
    const std::string big = "{\"format\": \"plasmaflow-provenance\", \"pad\": \"" + std::string(1 << 20, 'y') + "\"}";
    {
        h5::Silence silence;
        h5::File f = h5::create_file(file);
        kernels::write_hdf5_provenance(f, big, file);
        h5::close_written(f, file);
    }
    EXPECT_EQ(kernels::read_provenance(file), big);
}

}  // namespace provenance_cli_test
}  // namespace
}  // namespace pf::test
