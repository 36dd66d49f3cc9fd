#include "tests/support/test_nodes.hpp"

#include <filesystem>
#include <thread>

namespace pf::test {

namespace {
namespace test_nodes_impl {

NodeDecl decl(std::string type, std::vector<PortDecl> in, std::vector<PortDecl> out, std::vector<ParamDecl> params) {
    NodeDecl d;
    d.type = std::move(type);
    d.label = d.type;
    d.category = "Test";
    d.doc = "test node";
    d.inputs = std::move(in);
    d.outputs = std::move(out);
    d.params = std::move(params);
    return d;
}

void count(Probe& p, const ComputeContext& ctx) {
    std::lock_guard lock(p.mutex);
    ++p.runs[ctx.node_id()];
}

double in_or_zero(const ComputeContext& ctx, const char* key) {
    const Value& v = ctx.input_value(key);
    if (auto d = std::get_if<double>(&v)) return *d;
    return 0.0;
}

}  // namespace test_nodes_impl
}  // namespace

void register_test_nodes(NodeRegistry& r, Probe& probe, std::atomic<bool>* cancel_flag) {
    using namespace test_nodes_impl;
    Probe* p = &probe;
    r.add({decl("Number", {}, {port("out", ValueType::Number, "the value")},
                {number_param("value", 1.0, -1e9, 1e9, "", "value")}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               ctx.set_output("out", ctx.number("value"));
           }});
    r.add({decl("Add",
                {port("a", ValueType::Number, "a"), optional_port("b", ValueType::Number, "b")},
                {port("out", ValueType::Number, "a + b + offset")},
                {number_param("offset", 0.0, std::nullopt, std::nullopt, "", "added")}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               ctx.set_output("out", in_or_zero(ctx, "a") + in_or_zero(ctx, "b") + ctx.number("offset"));
           }});
    r.add({decl("Meet", {optional_port("in", ValueType::Number, "in")}, {port("out", ValueType::Number, "in")}, {}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               int now = ++p->active;
               int prev = p->max_active.load();
               while (prev < now && !p->max_active.compare_exchange_weak(prev, now)) {
               }
               ++p->rendezvous;
               auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
               while (p->rendezvous.load() < 2 && std::chrono::steady_clock::now() < until)
                   std::this_thread::sleep_for(std::chrono::milliseconds(1));
               --p->active;
               ctx.set_output("out", in_or_zero(ctx, "in"));
           }});
    r.add({decl("Fail", {optional_port("in", ValueType::Number, "in")}, {port("out", ValueType::Number, "never")}, {}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               throw ctx.error(ErrorCode::BadInput, "in", "deliberate failure");
           }});
    r.add({decl("Spin", {optional_port("in", ValueType::Number, "in")}, {port("out", ValueType::Number, "never")}, {}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
               for (int i = 0; std::chrono::steady_clock::now() < until; ++i) {
                   ctx.progress((i % 100) / 100.0);
                   std::this_thread::sleep_for(std::chrono::milliseconds(1));
               }
               ctx.set_output("out", 0.0);  // reached only if cancellation never came
           }});
    r.add({decl("Cancel", {optional_port("in", ValueType::Number, "in")}, {port("out", ValueType::Number, "in")}, {}),
           [p, cancel_flag](ComputeContext& ctx) {
               count(*p, ctx);
               if (cancel_flag) cancel_flag->store(true);
               ctx.set_output("out", in_or_zero(ctx, "in"));
           }});
    r.add({decl("Field", {}, {port("out", ValueType::ScalarField3D, "field")},
                {integer_param("n", 4, 1, 256, "cells per axis"), number_param("value", 1.0, std::nullopt, std::nullopt, "", "value")}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               auto n = static_cast<std::size_t>(ctx.integer("n"));
               Grid3 g{{n, n, n}, {1, 1, 1}, {0, 0, 0}};
               ctx.set_output("out", std::make_shared<const ScalarField3D>(
                                         g, std::vector<double>(g.size(), ctx.number("value")), "f", "1"));
           }});
    r.add({decl("FieldSum", {port("field", ValueType::ScalarField3D, "field")}, {port("out", ValueType::Number, "sum")}, {}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               auto f = ctx.input<ScalarField3D>("field");
               double s = 0;
               for (std::size_t i = 0; i < f->size(); ++i) s += f->value(i);
               ctx.set_output("out", s);
           }});
    r.add({decl("ReadText", {}, {port("out", ValueType::Number, "file size")},
                {path_param("file", "", FileRole::Input, "file to measure")}),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               ctx.set_output("out", static_cast<double>(std::filesystem::file_size(ctx.path("file"))));
           }});
    NodeDecl stamp = decl("Stamp", {optional_port("in", ValueType::Number, "anything upstream")},
                          {port("record", ValueType::String, "the provenance record for `file`")},
                          {path_param("file", "stamp.txt", FileRole::Output, "file it would write")});
    stamp.cacheable = false;  // as every writer
    r.add({std::move(stamp),
           [p](ComputeContext& ctx) {
               count(*p, ctx);
               ctx.set_output("record", ctx.provenance(ctx.path("file")));
           }});
}

}  // namespace pf::test
