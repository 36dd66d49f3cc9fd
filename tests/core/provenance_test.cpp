// Provenance in the engine: SHA-256, the files a result depends on (also when it comes from the
// cache), the graph as run, and the record a writer gets.
#include "core/provenance.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "core/sha256.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/test_nodes.hpp"

namespace pf::test {
namespace {
namespace provenance_test {

namespace fs = std::filesystem;
using json = nlohmann::json;

TEST(Sha256, MatchesTheStandardsTestVectors) {
    // FIPS 180-2 examples.
    Sha256 abc;
    abc.update("abc", 3);
    EXPECT_EQ(abc.hex_digest(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    Sha256 empty;
    EXPECT_EQ(empty.hex_digest(), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    // One million 'a', fed in uneven pieces: the block boundaries must not matter.
    Sha256 million;
    const std::string chunk(999, 'a');
    std::size_t fed = 0;
    while (fed < 1000000) {
        const std::size_t n = std::min<std::size_t>(chunk.size(), 1000000 - fed);
        million.update(chunk.data(), n);
        fed += n;
    }
    EXPECT_EQ(million.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, OfAFileSpanningSeveralReadBlocks) {
    const fs::path f = fs::temp_directory_path() / ("pf_sha_" + std::to_string(::getpid()));
    {
        std::ofstream o(f, std::ios::binary);
        const std::string mb(1 << 20, 'a');
        for (int i = 0; i < 9; ++i) o << mb;  // 9 MiB: over two 4 MiB blocks and a tail
    }
    Sha256 direct;
    const std::string mb(1 << 20, 'a');
    for (int i = 0; i < 9; ++i) direct.update(mb.data(), mb.size());
    EXPECT_EQ(sha256_of_file(f), direct.hex_digest());
    EXPECT_EQ(sha256_of_file(f, [] { return true; }), "") << "a stop request ends the hash";
    fs::remove(f);
    EXPECT_THROW(sha256_of_file(f), std::runtime_error);
}

class ProvenanceRun : public ::testing::Test {
protected:
    ProvenanceRun() {
        register_test_nodes(registry, probe);
        dir = fs::temp_directory_path() / ("pf_prov_" + std::to_string(::getpid()));
        fs::create_directories(dir);
        std::ofstream(dir / "input.txt") << "abc";
    }
    ~ProvenanceRun() override { fs::remove_all(dir); }

    json run_stamp(const Graph& g, bool hash = true) {
        RunProvenance p;
        p.graph_json = graph_to_json_text(graph_as_run(g, registry));
        p.graph_file = (dir / "g.json").string();
        p.command = {"plasmaflow", "run", "g.json"};
        p.host = "testhost";
        p.threads = 2;
        p.start_time = "2026-01-01T00:00:00Z";
        p.iteration = 7;
        p.hash_inputs = hash;
        p.software_json = [] { return std::string(R"({"plasmaflow": {"version": "x"}})"); };
        RunOptions o;
        o.threads = 2;
        o.cache = &cache;
        o.provenance = &p;
        o.output_dir = dir / "out";
        last = Executor(registry).run(g, o);
        const NodeRecord* stamp = last.find("stamp");
        EXPECT_TRUE(stamp && stamp->status == NodeStatus::Computed);
        return json::parse(std::get<std::string>(stamp->outputs.at("record")));
    }

    NodeRegistry registry;
    Probe probe;
    OutputCache cache{std::size_t{1} << 26};
    fs::path dir;
    RunResult last;
};

constexpr const char* kAbc = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";

TEST_F(ProvenanceRun, TheWriterGetsTheGraphItsInputFilesAndTheRun) {
    const Graph g = graph_from(R"(
      "nodes": [ {"id": "read", "type": "ReadText", "params": {"file": "input.txt"}},
                 {"id": "n", "type": "Number"},
                 {"id": "sum", "type": "Add"},
                 {"id": "stamp", "type": "Stamp", "params": {"file": "sub/x.txt"}} ],
      "links": [ {"from": "read.out", "to": "sum.a"}, {"from": "n.out", "to": "sum.b"},
                 {"from": "sum.out", "to": "stamp.in"} ])",
                               dir);
    const json r = run_stamp(g);
    EXPECT_EQ(r["format"], "plasmaflow-provenance");
    EXPECT_EQ(r["version"], 1);
    EXPECT_EQ(r["written_by"]["node"], "stamp");
    EXPECT_EQ(r["written_by"]["type"], "Stamp");
    EXPECT_EQ(r["written_by"]["file"], "sub/x.txt") << "relative to the run's output folder";
    ASSERT_EQ(r["inputs"].size(), 1u);
    EXPECT_EQ(r["inputs"][0]["path"], (dir / "input.txt").lexically_normal().string());
    EXPECT_EQ(r["inputs"][0]["size"], 3);
    EXPECT_EQ(r["inputs"][0]["sha256"], kAbc);
    EXPECT_EQ(r["inputs"][0]["node"], "read");
    EXPECT_TRUE(std::string(r["inputs"][0]["mtime"]).ends_with("Z"));
    EXPECT_EQ(r["run"]["host"], "testhost");
    EXPECT_EQ(r["run"]["threads"], 2);
    EXPECT_EQ(r["run"]["iteration"], 7);
    EXPECT_GE(r["run"]["wall_seconds"].get<double>(), 0.0);
    EXPECT_EQ(r["software"]["plasmaflow"]["version"], "x");
    // The graph as run: the defaults filled in, the input path absolute; it loads and validates.
    const json& nodes = r["graph"]["nodes"];
    ASSERT_EQ(nodes.size(), 4u);
    EXPECT_EQ(nodes[1]["params"]["value"],
              std::get<double>(registry.find("Number")->decl.find_param("value")->default_value))
        << "Number's default written out";
    EXPECT_EQ(nodes[0]["params"]["file"], (dir / "input.txt").lexically_normal().string());
    LoadResult back = graph_from_json_text(r["graph"].dump(), "/nowhere");
    EXPECT_TRUE(back.ok());
    // The report lists the file the reader read, with its hash.
    ASSERT_EQ(last.find("read")->files_read.size(), 1u);
    EXPECT_EQ(last.find("read")->files_read[0].sha256, kAbc);
}

TEST_F(ProvenanceRun, AResultFromTheCacheStillNamesItsInputFiles) {
    const Graph g = graph_from(R"(
      "nodes": [ {"id": "read", "type": "ReadText", "params": {"file": "input.txt"}},
                 {"id": "stamp", "type": "Stamp"} ],
      "links": [ {"from": "read.out", "to": "stamp.in"} ])",
                               dir);
    run_stamp(g);
    const json second = run_stamp(g);
    EXPECT_EQ(last.find("read")->status, NodeStatus::Cached);
    EXPECT_EQ(probe.runs_of("read"), 1);
    ASSERT_EQ(second["inputs"].size(), 1u);
    EXPECT_EQ(second["inputs"][0]["sha256"], kAbc);
}

TEST_F(ProvenanceRun, WithoutHashingTheFilesAreListedWithoutTheirHash) {
    const Graph g = graph_from(R"(
      "nodes": [ {"id": "read", "type": "ReadText", "params": {"file": "input.txt"}},
                 {"id": "stamp", "type": "Stamp"} ],
      "links": [ {"from": "read.out", "to": "stamp.in"} ])",
                               dir);
    const json r = run_stamp(g, false);
    ASSERT_EQ(r["inputs"].size(), 1u);
    EXPECT_TRUE(r["inputs"][0]["sha256"].is_null());
    EXPECT_EQ(r["run"]["inputs_hashed"], false);
}

TEST_F(ProvenanceRun, AFileReadTwiceIsListedOnceAndAGraphWithoutFilesListsNone) {
    const Graph two = graph_from(R"(
      "nodes": [ {"id": "r1", "type": "ReadText", "params": {"file": "input.txt"}},
                 {"id": "r2", "type": "ReadText", "params": {"file": "./input.txt"}},
                 {"id": "sum", "type": "Add"}, {"id": "stamp", "type": "Stamp"} ],
      "links": [ {"from": "r1.out", "to": "sum.a"}, {"from": "r2.out", "to": "sum.b"},
                 {"from": "sum.out", "to": "stamp.in"} ])",
                                 dir);
    EXPECT_EQ(run_stamp(two)["inputs"].size(), 1u);
    const Graph none = graph_from(R"("nodes": [ {"id": "n", "type": "Number"}, {"id": "stamp", "type": "Stamp"} ],
                                     "links": [ {"from": "n.out", "to": "stamp.in"} ])");
    EXPECT_TRUE(run_stamp(none)["inputs"].empty());
}

TEST(ProvenanceRecord, IsOneLineOfAscii) {
    RunProvenance p;
    p.graph_json = R"({"format": "plasmaflow-graph", "version": 1, "nodes": [], "links": [],
                       "metadata": {"note": "line one\nline two, \u00b5m"}})";
    const std::string r = provenance_record(p, "w", "WritePNG", "/o/a.png", "/o", {});
    EXPECT_EQ(r.find('\n'), std::string::npos);
    for (unsigned char c : r) EXPECT_LT(c, 128u);
    EXPECT_EQ(json::parse(r)["graph"]["metadata"]["note"], "line one\nline two, \u00b5m");
    EXPECT_EQ(json::parse(r)["written_by"]["file"], "a.png");
    EXPECT_EQ(json::parse(provenance_record(p, "w", "WritePNG", "/elsewhere/a.png", "/o", {}))["written_by"]["file"],
              "/elsewhere/a.png");
}

}  // namespace provenance_test
}  // namespace
}  // namespace pf::test
