// The node editor's editing model: every command, its undo and redo, the refusals, copy/paste
// between two documents, subgroups, view state and autosave.
#include "viewer/model/graph_document.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/graph_json.hpp"
#include "core/validate.hpp"
#include "nodes/register_all_nodes.hpp"
#include "viewer/model/autosave.hpp"

namespace pf::editor {
namespace {
namespace graph_document_test {

namespace fs = std::filesystem;

class GraphDocumentTest : public ::testing::Test {
protected:
    GraphDocument doc{built_in_registry()};

    std::string add(const std::string& type, double x = 0, double y = 0) {
        EditResult r = doc.add_node(type, {x, y});
        EXPECT_TRUE(r.ok) << r.message;
        return r.new_ids.at(0);
    }
    // wakefield -> gradient -> magnitude -> stats
    void chain() {
        add("SyntheticWakefield");
        add("Gradient", 200);
        add("Magnitude", 400);
        add("FieldStatistics", 600);
        ASSERT_TRUE(doc.connect({"synthetic_wakefield", "rho"}, {"gradient", "field"}).ok);
        ASSERT_TRUE(doc.connect({"gradient", "gradient"}, {"magnitude", "field"}).ok);
        ASSERT_TRUE(doc.connect({"magnitude", "magnitude"}, {"field_statistics", "field"}).ok);
    }
};

TEST_F(GraphDocumentTest, AddNodeMakesReadableUniqueIdsAtThePositionAndUndoes) {
    EXPECT_EQ(add("VolumeRender", 10, 20), "volume_render");
    EXPECT_EQ(add("VolumeRender"), "volume_render_2");
    EXPECT_EQ(add("ReadHDF5"), "read_hdf5");
    EXPECT_EQ(doc.graph().nodes.size(), 3u);
    EXPECT_TRUE(doc.graph().nodes[0].params.empty()) << "defaults are not written into the graph";
    EXPECT_EQ(doc.graph().layout.at("volume_render"), (EditorPosition{10, 20}));
    EXPECT_EQ(doc.undo_name(), "Add ReadHDF5");
    ASSERT_TRUE(doc.undo());
    EXPECT_EQ(doc.graph().nodes.size(), 2u);
    EXPECT_FALSE(doc.graph().layout.count("read_hdf5"));
    ASSERT_TRUE(doc.redo());
    EXPECT_EQ(doc.graph().nodes.back().id, "read_hdf5");
    EXPECT_EQ(doc.graph().layout.count("read_hdf5"), 1u);
}

TEST_F(GraphDocumentTest, UnknownTypeIsRefusedAndLeavesNoStep) {
    EditResult r = doc.add_node("NoSuchNode", {});
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.message.find("NoSuchNode"), std::string::npos);
    EXPECT_FALSE(doc.can_undo());
    EXPECT_EQ(doc.revision(), 0u);
}

TEST_F(GraphDocumentTest, ConnectRefusesMismatchedTypesWithTheReason) {
    chain();
    std::uint64_t rev = doc.revision();
    Graph before = doc.graph();
    EditResult r = doc.connect({"gradient", "gradient"}, {"field_statistics", "field"});
    ASSERT_FALSE(r.ok);
    EXPECT_NE(r.message.find("incompatible types"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("VectorField3D"), std::string::npos) << r.message;
    EXPECT_EQ(doc.graph(), before);
    EXPECT_EQ(doc.revision(), rev);
    EXPECT_EQ(doc.connect_refusal({"gradient", "gradient"}, {"field_statistics", "field"}), r.message);
    EXPECT_EQ(doc.connect_refusal({"magnitude", "magnitude"}, {"field_statistics", "field"}), "");
}

TEST_F(GraphDocumentTest, ConnectRefusesMismatchedPhysicalDimensions) {
    add("PotentialFromDensity");
    add("PotentialFromDensity");
    EditResult r = doc.connect({"potential_from_density", "potential"}, {"potential_from_density_2", "density"});
    ASSERT_FALSE(r.ok);
    EXPECT_NE(r.message.find("physical dimensions differ"), std::string::npos) << r.message;
}

TEST_F(GraphDocumentTest, ConnectRefusesACycleNamingItsNodes) {
    chain();
    add("Gradient");  // gradient_2
    ASSERT_TRUE(doc.connect({"magnitude", "magnitude"}, {"gradient_2", "field"}).ok);
    EditResult r = doc.connect({"gradient_2", "gradient"}, {"magnitude", "field"});
    // magnitude.field already has a link; replacing it with gradient_2 would close magnitude ->
    // gradient_2 -> magnitude.
    ASSERT_FALSE(r.ok);
    EXPECT_NE(r.message.find("cycle"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("gradient_2"), std::string::npos) << r.message;
    EXPECT_FALSE(doc.connect({"magnitude", "magnitude"}, {"magnitude", "field"}).ok);
    EXPECT_FALSE(doc.connect({"magnitude", "nope"}, {"gradient", "field"}).ok);
    EXPECT_FALSE(doc.connect({"magnitude", "magnitude"}, {"gradient", "nope"}).ok);
}

TEST_F(GraphDocumentTest, ConnectIntoALinkedInputReplacesItInOneStep) {
    chain();
    add("SyntheticWakefield");  // synthetic_wakefield_2
    ASSERT_TRUE(doc.connect({"synthetic_wakefield_2", "rho"}, {"gradient", "field"}).ok);
    auto into = doc.graph().links_into("gradient");
    ASSERT_EQ(into.size(), 1u);
    EXPECT_EQ(into[0]->from.node, "synthetic_wakefield_2");
    ASSERT_TRUE(doc.undo());
    into = doc.graph().links_into("gradient");
    ASSERT_EQ(into.size(), 1u);
    EXPECT_EQ(into[0]->from.node, "synthetic_wakefield");
    EXPECT_TRUE(validate_graph(doc.graph(), doc.registry()).empty());
}

TEST_F(GraphDocumentTest, DisconnectAndUndo) {
    chain();
    ASSERT_TRUE(doc.disconnect({"magnitude", "field"}).ok);
    EXPECT_TRUE(doc.graph().links_into("magnitude").empty());
    EXPECT_FALSE(doc.disconnect({"magnitude", "field"}).ok);
    ASSERT_TRUE(doc.undo());
    EXPECT_EQ(doc.graph().links_into("magnitude").size(), 1u);
}

TEST_F(GraphDocumentTest, SetParamIsValidatedAgainstTheDeclaration) {
    chain();
    EditResult r = doc.set_param("field_statistics", "high_percentile", Value{150.0});
    ASSERT_FALSE(r.ok);
    EXPECT_NE(r.message.find("field_statistics"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("high_percentile"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("[0, 100]"), std::string::npos) << r.message;
    EXPECT_FALSE(doc.set_param("gradient", "order", Value{std::string("7")}).ok);
    EXPECT_FALSE(doc.set_param("gradient", "no_such", Value{1.0}).ok);
    EXPECT_FALSE(doc.set_param("gradient", "negate", Value{std::string("yes")}).ok);
    ASSERT_TRUE(doc.set_param("field_statistics", "high_percentile", Value{95.0}).ok);
    EXPECT_EQ(std::get<double>(doc.graph().find("field_statistics")->params.at("high_percentile")), 95.0);
    // An integer given for a number parameter is stored as the declared type.
    ASSERT_TRUE(doc.set_param("field_statistics", "low_percentile", Value{std::int64_t{2}}).ok);
    EXPECT_TRUE(std::holds_alternative<double>(doc.graph().find("field_statistics")->params.at("low_percentile")));
    ASSERT_TRUE(doc.reset_param("field_statistics", "low_percentile").ok);
    EXPECT_FALSE(doc.graph().find("field_statistics")->params.count("low_percentile"));
    ASSERT_TRUE(doc.undo());
    EXPECT_TRUE(doc.graph().find("field_statistics")->params.count("low_percentile"));
}

TEST_F(GraphDocumentTest, ASliderDragIsOneUndoStep) {
    chain();
    std::size_t steps_before = 0;
    while (doc.can_undo()) {
        doc.undo();
        ++steps_before;
    }
    while (doc.redo()) {}
    doc.begin_gesture("drag");
    for (int i = 1; i <= 30; ++i) ASSERT_TRUE(doc.set_param("field_statistics", "high_percentile", Value{60.0 + i}).ok);
    doc.end_gesture();
    EXPECT_EQ(doc.undo_name(), "Set field_statistics.high_percentile");
    ASSERT_TRUE(doc.undo());
    EXPECT_FALSE(doc.graph().find("field_statistics")->params.count("high_percentile"));
    ASSERT_TRUE(doc.redo());
    EXPECT_EQ(std::get<double>(doc.graph().find("field_statistics")->params.at("high_percentile")), 90.0);
    std::size_t steps = 0;
    while (doc.undo()) ++steps;
    EXPECT_EQ(steps, steps_before + 1);
    // A gesture that changed nothing leaves no step.
    while (doc.redo()) {}
    doc.begin_gesture("click");
    doc.end_gesture();
    EXPECT_EQ(doc.undo_name(), "Set field_statistics.high_percentile");
}

TEST_F(GraphDocumentTest, RemoveTakesItsLinksAndUndoBringsBothBack) {
    chain();
    Graph full = doc.graph();
    ASSERT_TRUE(doc.remove_nodes({"magnitude"}).ok);
    EXPECT_EQ(doc.graph().nodes.size(), 3u);
    EXPECT_EQ(doc.graph().links.size(), 1u);
    EXPECT_FALSE(doc.graph().layout.count("magnitude"));
    EXPECT_FALSE(doc.remove_nodes({"magnitude"}).ok);
    ASSERT_TRUE(doc.undo());
    EXPECT_EQ(doc.graph(), full);
}

TEST_F(GraphDocumentTest, RenameCarriesLinksAndLayoutAndRefusesBadIds) {
    chain();
    ASSERT_TRUE(doc.rename("gradient", "E").ok);
    EXPECT_EQ(doc.graph().links_into("E").size(), 1u);
    EXPECT_EQ(doc.graph().links_into("magnitude")[0]->from.node, "E");
    EXPECT_TRUE(doc.graph().layout.count("E"));
    EXPECT_FALSE(doc.rename("E", "magnitude").ok);
    EditResult bad = doc.rename("E", "1 bad.id");
    ASSERT_FALSE(bad.ok);
    EXPECT_NE(bad.message.find("not a valid node id"), std::string::npos);
    EXPECT_TRUE(validate_graph(doc.graph(), doc.registry()).empty());
    ASSERT_TRUE(doc.undo());
    EXPECT_TRUE(doc.graph().find("gradient"));
}

TEST_F(GraphDocumentTest, DuplicateCopiesParametersAndInnerLinksOffset) {
    chain();
    ASSERT_TRUE(doc.set_param("gradient", "order", Value{std::string("4")}).ok);
    EditResult r = doc.duplicate({"gradient", "magnitude"}, 10, 5);
    ASSERT_TRUE(r.ok) << r.message;
    ASSERT_EQ(r.new_ids.size(), 2u);
    EXPECT_EQ(r.new_ids[0], "gradient_2");
    EXPECT_EQ(r.new_ids[1], "magnitude_2");
    EXPECT_EQ(std::get<std::string>(doc.graph().find("gradient_2")->params.at("order")), "4");
    auto into = doc.graph().links_into("magnitude_2");
    ASSERT_EQ(into.size(), 1u);
    EXPECT_EQ(into[0]->from.node, "gradient_2");
    EXPECT_TRUE(doc.graph().links_into("gradient_2").empty()) << "the link from outside the selection is not copied";
    EXPECT_EQ(doc.graph().layout.at("gradient_2"), (EditorPosition{210, 5}));
    EXPECT_EQ(doc.undo_name(), "Duplicate");
    ASSERT_TRUE(doc.undo());
    EXPECT_FALSE(doc.graph().find("gradient_2"));
}

TEST_F(GraphDocumentTest, CopyPasteBetweenTwoDocumentsGoesThroughGraphJson) {
    chain();
    std::string clip = doc.copy({"synthetic_wakefield", "gradient"});
    LoadResult asjson = graph_from_json_text(clip, {});
    ASSERT_TRUE(asjson.ok()) << "the clipboard holds the CLI's graph format";
    EXPECT_EQ(asjson.graph.nodes.size(), 2u);
    EXPECT_EQ(asjson.graph.links.size(), 1u);

    GraphDocument other{built_in_registry()};
    ASSERT_TRUE(other.add_node("Gradient", {}).ok);  // "gradient" taken in the other window
    EditResult r = other.paste(clip, 0, 0);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.new_ids, (std::vector<std::string>{"synthetic_wakefield", "gradient_2"}));
    auto into = other.graph().links_into("gradient_2");
    ASSERT_EQ(into.size(), 1u);
    EXPECT_EQ(into[0]->from.node, "synthetic_wakefield");

    EditResult junk = other.paste("not json at all");
    EXPECT_FALSE(junk.ok);
    EXPECT_NE(junk.message.find("no plasmaflow graph"), std::string::npos) << junk.message;
    EXPECT_FALSE(other.paste(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [], "links": []})").ok);
}

TEST_F(GraphDocumentTest, MoveIsOneStepPerDrag) {
    chain();
    doc.begin_gesture("move");
    for (int i = 0; i < 20; ++i) ASSERT_TRUE(doc.move_nodes({"gradient", "magnitude"}, 1, 2).ok);
    doc.end_gesture();
    EXPECT_EQ(doc.graph().layout.at("gradient"), (EditorPosition{220, 40}));
    ASSERT_TRUE(doc.undo());
    EXPECT_EQ(doc.graph().layout.at("gradient"), (EditorPosition{200, 0}));
    EXPECT_EQ(doc.graph().layout.at("magnitude"), (EditorPosition{400, 0}));
}

TEST_F(GraphDocumentTest, GroupAndUngroupAreUndoableAndTheGroupValidates) {
    chain();
    Graph flat = doc.graph();
    EditResult g = doc.group({"gradient", "magnitude"});
    ASSERT_TRUE(g.ok) << g.message;
    ASSERT_EQ(g.new_ids, (std::vector<std::string>{"group"}));
    EXPECT_EQ(doc.graph().nodes.size(), 3u);
    EXPECT_TRUE(doc.problems().empty()) << doc.problems().front().format();
    EXPECT_FALSE(doc.group({"nope"}).ok);
    ASSERT_TRUE(doc.ungroup("group").ok);
    EXPECT_EQ(doc.graph().nodes.size(), 4u);
    EXPECT_TRUE(doc.problems().empty());
    ASSERT_TRUE(doc.undo());
    EXPECT_TRUE(doc.graph().find("group"));
    ASSERT_TRUE(doc.undo());
    EXPECT_EQ(doc.graph(), flat);
    EXPECT_FALSE(doc.ungroup("gradient").ok) << "not a group";
}

TEST_F(GraphDocumentTest, ModifiedFollowsSaveAndUndoBackToTheSavedState) {
    chain();
    EXPECT_TRUE(doc.modified());
    doc.mark_saved();
    EXPECT_FALSE(doc.modified());
    ASSERT_TRUE(doc.set_param("gradient", "negate", Value{false}).ok);
    EXPECT_TRUE(doc.modified());
    ASSERT_TRUE(doc.undo());
    EXPECT_FALSE(doc.modified());
}

TEST_F(GraphDocumentTest, ViewStateRoundTripsUnderLayoutAndTheRunIgnoresIt) {
    chain();
    doc.set_view_state(R"({"pan":[1.5,2],"shown":["magnitude"],"zoom":1.25})");
    std::string text = graph_to_json_text(doc.graph());
    EXPECT_NE(text.find("\"@view\""), std::string::npos);
    LoadResult back = graph_from_json_text(text, {});
    ASSERT_TRUE(back.ok()) << back.problems.front().format();
    EXPECT_EQ(back.graph, doc.graph());
    EXPECT_EQ(graph_to_json_text(back.graph), text) << "save is byte-stable";
    EXPECT_TRUE(validate_graph(back.graph, built_in_registry()).empty());
    // Undo does not take the view back.
    ASSERT_TRUE(doc.undo());
    EXPECT_EQ(doc.graph().view_state_json, R"({"pan":[1.5,2],"shown":["magnitude"],"zoom":1.25})");
    LoadResult bad = graph_from_json_text(
        R"({"format": "plasmaflow-graph", "version": 1, "nodes": [], "links": [], "layout": {"@view": 3}})", {});
    EXPECT_FALSE(bad.ok());
}

class AutosaveTest : public GraphDocumentTest {
protected:
    fs::path dir = fs::temp_directory_path() / ("pf_autosave_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                                "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    void SetUp() override { fs::create_directories(dir); }
    void TearDown() override { fs::remove_all(dir); }
};

TEST_F(AutosaveTest, WritesUnsavedWorkAtMostEveryIntervalAndOffersItBack) {
    fs::path file = dir / "g.json";
    chain();
    save_graph_file(doc.graph(), file);
    doc.mark_saved();
    Autosaver saver(file, std::chrono::milliseconds(1000));
    EXPECT_EQ(saver.path(), dir / "g.json.autosave");
    auto t0 = Autosaver::Clock::now();
    EXPECT_FALSE(saver.tick(doc, t0)) << "nothing unsaved";
    EXPECT_FALSE(restorable_autosave(file));

    ASSERT_TRUE(doc.set_param("gradient", "negate", Value{false}).ok);
    EXPECT_TRUE(saver.tick(doc, t0));
    EXPECT_TRUE(fs::exists(saver.path()));
    ASSERT_TRUE(doc.set_param("gradient", "order", Value{std::string("4")}).ok);
    EXPECT_FALSE(saver.tick(doc, t0 + std::chrono::milliseconds(500))) << "within the interval";
    EXPECT_TRUE(saver.tick(doc, t0 + std::chrono::milliseconds(1500)));
    EXPECT_FALSE(saver.tick(doc, t0 + std::chrono::milliseconds(5000))) << "nothing new since";
    ASSERT_TRUE(doc.set_param("gradient", "order", Value{std::string("2")}).ok);
    EXPECT_TRUE(saver.tick(doc, t0 + std::chrono::milliseconds(5100)));
    ASSERT_TRUE(doc.set_param("gradient", "order", Value{std::string("4")}).ok);
    EXPECT_FALSE(saver.tick(doc, t0 + std::chrono::milliseconds(5200))) << "within the interval";
    EXPECT_TRUE(saver.flush(doc)) << "quitting: written at once";

    // A crash here: the next start finds the newer work.
    std::optional<Graph> restored = restorable_autosave(file);
    ASSERT_TRUE(restored);
    EXPECT_EQ(std::get<std::string>(restored->find("gradient")->params.at("order")), "4");
    EXPECT_EQ(restored->nodes.size(), doc.graph().nodes.size());

    // Saving makes the autosave redundant.
    save_graph_file(doc.graph(), file);
    EXPECT_FALSE(restorable_autosave(file)) << "same as the file";
    saver.discard();
    EXPECT_FALSE(fs::exists(saver.path()));
}

TEST_F(AutosaveTest, AGraphNeverSavedIsRestoredAndACorruptAutosaveIsNotOffered) {
    fs::path file = dir / "new.json";
    chain();
    Autosaver saver(file);
    ASSERT_TRUE(saver.tick(doc));
    ASSERT_TRUE(restorable_autosave(file));
    EXPECT_EQ(*restorable_autosave(file), doc.graph());
    { std::ofstream(saver.path()) << "{ truncated"; }
    EXPECT_FALSE(restorable_autosave(file));
    EXPECT_TRUE(fs::exists(saver.path())) << "left for the user to look at";
}

}  // namespace graph_document_test
}  // namespace
}  // namespace pf::editor
