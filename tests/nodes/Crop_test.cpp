#include <gtest/gtest.h>

#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace crop_test {

auto ramp() {
    return make_field({4, 5, 6}, [](auto i, auto j, auto k) { return 100.0 * i + 10.0 * j + k; }, {0.5, 1, 2}, {1, 2, 3});
}

TEST(Crop, KeepsTheBoxAndMovesTheOrigin) {
    auto run = run_node("Crop", {{"field", ramp()}}, {{"begin", Int3{1, 2, 3}}, {"end", Int3{3, -1, 5}}});
    auto f = run.get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_EQ(f->grid().dims, (Dims3{2, 3, 2}));
    EXPECT_DOUBLE_EQ(f->grid().origin[0], 1.5);
    EXPECT_DOUBLE_EQ(f->grid().origin[1], 4.0);
    EXPECT_DOUBLE_EQ(f->grid().origin[2], 9.0);
    EXPECT_EQ(f->value(0, 0, 0), 123.0);
    EXPECT_EQ(f->value(1, 2, 1), 244.0);
    EXPECT_EQ(f->unit(), "C/m^3");
}

TEST(Crop, DefaultsKeepEverything) {
    auto in = ramp();
    auto f = run_node("Crop", {{"field", in}}).get<ScalarField3D>("field");
    EXPECT_EQ(f->grid(), in->grid());
    EXPECT_EQ(f->value(3, 4, 5), in->value(3, 4, 5));
}

TEST(Crop, EmptyOrOutOfBoundsBoxIsAnErrorNamingTheParameter) {
    try {
        run_node("Crop", {{"field", ramp()}}, {{"end", Int3{9, -1, -1}}});
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(e.format().find("parameter 'end'"), std::string::npos) << e.format();
        EXPECT_NE(e.format().find("axis 0"), std::string::npos) << e.format();
    }
    EXPECT_THROW(run_node("Crop", {{"field", ramp()}}, {{"begin", Int3{2, 0, 0}}, {"end", Int3{2, -1, -1}}}), UserError);
    EXPECT_THROW(run_node("Crop", {{"field", ramp()}}, {{"begin", Int3{-1, 0, 0}}}), UserError);  // below declared min
}

}  // namespace crop_test
}  // namespace
}  // namespace pf::test
