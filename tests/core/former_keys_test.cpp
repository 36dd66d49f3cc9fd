// Keys renamed since a graph was saved (core/former_keys.hpp): the parameters, ports, link ends
// and subgraph exposures that use a former key are renamed with one warning each, the graph then
// validates and saves with the new keys only; a graph that sets both keys is left for validation
// to refuse; and the command line runs such a graph and its --set, saying so on stderr.
#include <gtest/gtest.h>

#include "cli/cli.hpp"
#include "core/former_keys.hpp"
#include "core/graph_json.hpp"
#include "core/subgraph.hpp"
#include "core/validate.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace former_keys_test {

// Saved with the keys of before the glossary's renames.
const char* kOldGraph = R"({"format": "plasmaflow-graph", "version": 1,
  "nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [12, 16, 16], "particles_per_species": 10}},
    {"id": "iso", "type": "Isosurface"},
    {"id": "render", "type": "VolumeRender", "params": {"colormap": "hot", "precision": "u8", "width": 32, "height": 32}},
    {"id": "g", "type": "Subgraph", "subgraph": {
       "nodes": [{"id": "slice", "type": "Slice", "params": {"annotate": false}}],
       "links": [], "inputs": {"field": "slice.field", "map": "slice.colormap"}, "outputs": {"image": "slice.image"}}}
  ],
  "links": [
    {"from": "wake.rho", "to": "iso.field"}, {"from": "wake.rho", "to": "iso.color_field"},
    {"from": "wake.rho", "to": "render.field"}, {"from": "wake.rho", "to": "g.field"}
  ]})";

TEST(FormerKeys, OldKeysAreRenamedWithAWarningEachAndTheGraphValidates) {
    LoadResult loaded = graph_from_json_text(kOldGraph, {});
    ASSERT_TRUE(loaded.ok()) << loaded.problems.front().format();
    const std::vector<std::string> warnings = rename_former_keys(loaded.graph, registry());
    ASSERT_EQ(warnings.size(), 5u);
    const auto said = [&](const std::string& text) {
        for (const auto& w : warnings)
            if (w.find(text) != std::string::npos) return true;
        return false;
    };
    EXPECT_TRUE(said("node 'render' (VolumeRender): parameter 'colormap' is now 'colour_map'"));
    EXPECT_TRUE(said("node 'render' (VolumeRender): parameter 'precision' is now 'texture_precision'"));
    EXPECT_TRUE(said("node 'iso' (Isosurface): input 'color_field' is now 'colour_field'"));
    EXPECT_TRUE(said("node 'g/slice' (Slice): parameter 'annotate' is now 'overlays'"));
    EXPECT_TRUE(said("node 'g/slice' (Slice): parameter 'colormap' is now 'colour_map'"));  // the exposure
    Problems flat;
    const Graph flattened = flatten_subgraphs(loaded.graph, flat);
    EXPECT_TRUE(flat.empty());
    EXPECT_TRUE(validate_graph(flattened, registry()).empty());
    const std::string saved = graph_to_json_text(loaded.graph);
    for (const char* old : {"\"colormap\"", "\"precision\"", "color_field", "annotate", "slice.colormap"})
        EXPECT_EQ(saved.find(old), std::string::npos) << old << " in\n" << saved;
    EXPECT_EQ(std::get<std::string>(loaded.graph.find("render")->params.at("colour_map")), "hot");
    EXPECT_TRUE(rename_former_keys(loaded.graph, registry()).empty()) << "a second pass renames nothing";
}

TEST(FormerKeys, BothKeysGivenAreLeftForValidationToRefuse) {
    LoadResult loaded = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, "links": [],
        "nodes": [{"id": "render", "type": "VolumeRender", "params": {"colormap": "hot", "colour_map": "grey"}}]})", {});
    ASSERT_TRUE(loaded.ok());
    EXPECT_TRUE(rename_former_keys(loaded.graph, registry()).empty());
    const Problems p = validate_graph(loaded.graph, registry());
    ASSERT_FALSE(p.empty());
    EXPECT_NE(p.front().format().find("unknown parameter 'colormap'"), std::string::npos) << p.front().format();
}

TEST(FormerKeys, TheCommandLineRunsAnOldGraphAndAnOldSetAndSaysSo) {
    TempDir dir;
    write_text(dir / "old.json", kOldGraph);
    CliResult v = cli({"validate", (dir / "old.json").string(), "--set", "render.annotate=1"});
    EXPECT_EQ(v.code, 2) << "annotate is Slice's former key, not VolumeRender's";
    CliResult r = cli({"run", (dir / "old.json").string(), "--out", (dir / "out").string(), "--set",
                       "render.colormap=grey", "--threads", "2"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("warning: " + (dir / "old.json").string() + ": node 'render' (VolumeRender): parameter "
                         "'colormap' is now 'colour_map'"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("warning: --set 'render.colormap=grey': VolumeRender's 'colormap' is now 'colour_map'"),
              std::string::npos)
        << r.err;
}

TEST(FormerKeys, ADeclarationCannotReuseAKeyAsAFormerKey) {
    NodeDecl d;
    d.type = "T";
    d.doc = "a node";
    d.category = "Filters";
    d.params = {formerly(number_param("a", 0, {}, {}, "", "a"), "b"), number_param("b", 0, {}, {}, "", "b")};
    const auto problems = check_declaration(d);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("former key 'b' is taken"), std::string::npos) << problems[0];
    d.params[1].key = "c";
    EXPECT_TRUE(check_declaration(d).empty());
}

}  // namespace former_keys_test
}  // namespace
}  // namespace pf::test
