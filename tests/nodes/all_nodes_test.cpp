// One generic test over the whole registry: every built-in node's declaration is consistent,
// survives a JSON round trip with every parameter written out, and runs on tiny inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "core/graph_json.hpp"
#include "core/validate.hpp"
#include "nodes/register_all_nodes.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace all_nodes_test {

// Sources default to the paper's full resolution; shrink them so the generic run stays fast.
const std::map<std::string, std::map<std::string, Value>> kTinyParams{
    {"SyntheticWakefield",
     {{"dims", Int3{24, 24, 24}}, {"box_size", Vec3{2.4e-6, 2.4e-6, 2.4e-6}}, {"bubble_radius", Vec3{6e-7, 6e-7, 6e-7}},
      {"sheath_thickness", 1e-7}, {"particles_per_species", std::int64_t{64}}}},
    {"VolumeRender", {{"width", std::int64_t{24}}, {"height", std::int64_t{16}}, {"slices", std::int64_t{16}}}},
};

Value tiny_input(ValueType t) {
    Grid3 g{{3, 4, 5}, {1e-7, 1e-7, 2e-7}, {0, 0, 0}};
    switch (t) {
        case ValueType::ScalarField3D:
            return make_field(g.dims, [](auto i, auto j, auto k) { return 1e-3 * (1.0 + i + 2.0 * j - 3.0 * k); },
                              g.spacing);
        case ValueType::VectorField3D: {
            std::array<SampleBuffer, 3> c{std::vector<float>(g.size(), 1.f), std::vector<float>(g.size(), 2.f),
                                          std::vector<float>(g.size(), 3.f)};
            return std::make_shared<const VectorField3D>(g, std::move(c), "E", "V/m");
        }
        case ValueType::Particles: {
            auto p = std::make_shared<Particles>();
            p->species = "electron";
            for (int i = 0; i < 10; ++i)  // not coplanar, so that AlphaShape has a solid
                for (int a = 0; a < 3; ++a) p->position[static_cast<std::size_t>(a)].push_back(1e-7 * ((i * (2 * a + 1)) % 7 + i));
            p->attributes["weight"] = {std::vector<double>(10, 1e5), ""};
            return std::shared_ptr<const Particles>(p);
        }
        case ValueType::Histogram: {
            auto h = std::make_shared<Histogram>();
            h->edges = {0, 1, 2};
            h->counts = {3, 4};
            return std::shared_ptr<const Histogram>(h);
        }
        case ValueType::Polylines: {
            auto l = std::make_shared<Polylines>();
            l->vertices = {{0, 0, 0}, {1e-7f, 0, 0}};
            l->offsets = {0, 2};
            l->vertex_scalars["magnitude"] = {1, 2};
            return std::shared_ptr<const Polylines>(l);
        }
        case ValueType::TriangleMesh: {  // a tetrahedron with normals
            auto m = std::make_shared<TriangleMesh>();
            m->vertices = {{0, 0, 0}, {1e-7f, 0, 0}, {0, 1e-7f, 0}, {0, 0, 1e-7f}};
            m->triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
            m->normals = {{-0.577f, -0.577f, -0.577f}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
            return std::shared_ptr<const TriangleMesh>(m);
        }
        case ValueType::Image: {
            auto img = std::make_shared<Image>();
            img->width = 2, img->height = 1;
            img->rgba = {255, 0, 0, 255, 0, 0, 255, 128};
            return std::shared_ptr<const Image>(img);
        }
        case ValueType::Number: return 1.0;
        case ValueType::Integer: return std::int64_t{1};
        default: return {};
    }
}

bool reads_files(const NodeDecl& d) {
    for (const auto& p : d.params)
        if (p.file_role == FileRole::Input) return true;
    return false;
}

TEST(AllNodes, RegistryHoldsEveryNodeFile) {
    EXPECT_EQ(registry().all().size(), built_in_node_count());
    EXPECT_GE(registry().all().size(), 7u);  // the seven nodes of the core issue
}

class EveryNode : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryNode, DeclarationIsConsistentAndDocumented) {
    const NodeDecl& d = registry().find(GetParam())->decl;
    EXPECT_TRUE(check_declaration(d).empty());
    EXPECT_FALSE(d.label.empty());
    EXPECT_FALSE(d.outputs.empty()) << "a node without outputs cannot be requested";
    for (const auto& p : d.params) EXPECT_FALSE(p.doc.empty()) << p.key;
    for (const auto& p : d.inputs) EXPECT_FALSE(p.doc.empty()) << p.key;
}

TEST_P(EveryNode, RoundTripsThroughJsonWithEveryParameterWritten) {
    const NodeDecl& d = registry().find(GetParam())->decl;
    Graph g;
    NodeInstance n{"node", d.type, {}};
    for (const auto& p : d.params)
        if (!p.required()) n.params[p.key] = p.default_value;
    g.nodes.push_back(n);
    Problems ps = validate_graph(g, registry());
    for (const auto& p : ps)  // the only acceptable problems: required inputs not linked
        EXPECT_NE(p.message.find("is not linked"), std::string::npos) << p.format();
    const std::string text = graph_to_json_text(g);
    LoadResult back = graph_from_json_text(text, {});
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back.graph, g) << text;
}

// Readers need files: their own tests generate them.
class EveryNonReaderNode : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryNonReaderNode, RunsOnTinyInputsWithoutWarnings) {
    const NodeDecl& d = registry().find(GetParam())->decl;
    ValueMap inputs;
    for (const auto& in : d.inputs) {
        Value v = tiny_input(in.type);
        ASSERT_FALSE(is_empty(v)) << "no tiny input for type " << value_type_name(in.type) << "; add one";
        inputs[in.key] = v;
    }
    std::map<std::string, Value> params;
    if (auto it = kTinyParams.find(d.type); it != kTinyParams.end()) params = it->second;
    TempDir out;
    NodeRun run = run_node(d.type, inputs, params, {}, out.path());
    EXPECT_TRUE(run.warnings.empty()) << (run.warnings.empty() ? "" : run.warnings.front());
    for (const auto& o : d.outputs) {
        ASSERT_TRUE(run.outputs.count(o.key)) << d.type << " did not set output '" << o.key << "'";
        EXPECT_FALSE(is_empty(run.outputs.at(o.key))) << o.key;
        if (auto x = std::get_if<double>(&run.outputs.at(o.key))) {
            EXPECT_TRUE(std::isfinite(*x)) << o.key;
        }
    }
}

std::vector<std::string> all_types(bool include_readers) {
    std::vector<std::string> v;
    for (const auto& t : registry().all())
        if (include_readers || !reads_files(t.decl)) v.push_back(t.decl.type);
    return v;
}

std::string type_name(const ::testing::TestParamInfo<std::string>& p) { return p.param; }

INSTANTIATE_TEST_SUITE_P(Registry, EveryNode, ::testing::ValuesIn(all_types(true)), type_name);
INSTANTIATE_TEST_SUITE_P(Registry, EveryNonReaderNode, ::testing::ValuesIn(all_types(false)), type_name);

}  // namespace all_nodes_test
}  // namespace
}  // namespace pf::test
