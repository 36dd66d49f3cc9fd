// core/slabs.hpp on 1-4 ranks: the decomposition, gathering pieces to rank 0 and filling ghost
// rows, on grids whose x size does not divide by the number of ranks.
#include <gtest/gtest.h>

#include <cmath>

#include "core/slabs.hpp"
#include "tests/mpi/mpi_test_support.hpp"

namespace pf {
namespace {

using test::world;

// Sample value of global row i (and j, k): unique per sample, exact in float32.
double sample(std::size_t i, std::size_t j, std::size_t k) { return static_cast<double>(i * 100 + j * 10 + k); }

// Rows [b, e) of a global grid as a field (float32 or float64; vector when asked).
Value rows_field(const Grid3& whole, std::size_t b, std::size_t e, bool f32, bool vector = false) {
    Grid3 g = whole;
    g.dims[0] = e - b;
    g.origin[0] += static_cast<double>(b) * whole.spacing[0];
    auto fill = [&](double scale) {
        std::vector<double> v(g.size());
        for (std::size_t i = 0; i < g.dims[0]; ++i)
            for (std::size_t j = 0; j < g.dims[1]; ++j)
                for (std::size_t k = 0; k < g.dims[2]; ++k) v[g.index(i, j, k)] = scale * sample(b + i, j, k);
        if (f32) return SampleBuffer{SampleArray<float>(std::vector<float>(v.begin(), v.end()))};
        return SampleBuffer{SampleArray<double>(std::move(v))};
    };
    if (vector)
        return Value{std::shared_ptr<const VectorField3D>(
            std::make_shared<VectorField3D>(g, std::array<SampleBuffer, 3>{fill(1), fill(-1), fill(2)}, "E", "V/m"))};
    return Value{std::shared_ptr<const ScalarField3D>(std::make_shared<ScalarField3D>(g, fill(1), "rho", "C/m^3"))};
}

TEST(Slabs, RowsCoverTheGridOnceInOrder) {
    for (std::size_t n : {1u, 2u, 5u, 13u, 241u})
        for (int p = 1; p <= 5; ++p) {
            std::size_t next = 0;
            for (int r = 0; r < p; ++r) {
                const RowRange rows = slab_rows(n, r, p);
                EXPECT_EQ(rows.begin, next);
                EXPECT_LE(rows.count, n / static_cast<std::size_t>(p) + 1);
                if (n >= static_cast<std::size_t>(p)) {
                    EXPECT_GE(rows.count, 1u);
                }
                next = rows.end();
            }
            EXPECT_EQ(next, n);
        }
}

TEST(Slabs, GatherAssemblesTheWholeFieldOnRankZero) {
    const int me = world().rank(), P = world().size();
    for (bool f32 : {true, false})
        for (bool vector : {false, true}) {
            const Grid3 whole{{13, 4, 3}, {0.5, 1, 2}, {-3, 1, 0}};
            const RowRange mine = slab_rows(13, me, P);
            // A piece with a ghost row on each side (what a stencil's request gives): the gather
            // takes the owned rows only.
            const std::size_t b = mine.begin ? mine.begin - 1 : 0, e = std::min<std::size_t>(13, mine.end() + 1);
            const Value piece = rows_field(whole, b, e, f32, vector);
            const Value all = gather_rows(piece, whole, world());
            if (me != 0) {
                EXPECT_EQ(all.index(), 0u);
                continue;
            }
            const Value expect = rows_field(whole, 0, 13, f32, vector);
            if (vector) {
                auto got = value_as<VectorField3D>(all);
                auto want = value_as<VectorField3D>(expect);
                ASSERT_TRUE(got);
                EXPECT_EQ(got->grid(), want->grid());
                for (std::size_t i = 0; i < want->size(); ++i) EXPECT_EQ(got->value(i), want->value(i));
            } else {
                auto got = value_as<ScalarField3D>(all);
                auto want = value_as<ScalarField3D>(expect);
                ASSERT_TRUE(got);
                EXPECT_EQ(got->grid(), want->grid());
                EXPECT_EQ(got->name(), "rho");
                EXPECT_EQ(got->precision(), f32 ? Precision::Float32 : Precision::Float64);
                for (std::size_t i = 0; i < want->size(); ++i) ASSERT_EQ(got->value(i), want->value(i)) << i;
            }
        }
}

TEST(Slabs, CompleteRowsBringsTheGhostRowsFromTheNeighbours) {
    const int me = world().rank(), P = world().size();
    const Grid3 whole{{11, 3, 2}, {1e-6, 1e-6, 1e-6}, {0, 0, 0}};
    const RowRange mine = slab_rows(11, me, P);
    const Value piece = rows_field(whole, mine.begin, mine.end(), true);
    // Two ghost rows on each side, as a fourth-order stencil asks.
    Box3 wanted = slab_box(whole, me, P).grown({2e-6, 0, 0});
    const Value done = complete_rows(piece, wanted, whole, world());
    auto f = value_as<ScalarField3D>(done);
    ASSERT_TRUE(f);
    const std::size_t b = mine.begin >= 2 ? mine.begin - 2 : 0, e = std::min<std::size_t>(11, mine.end() + 2);
    EXPECT_EQ(f->grid().dims[0], e - b);
    EXPECT_NEAR(f->grid().origin[0], static_cast<double>(b) * 1e-6, 1e-18);
    for (std::size_t i = 0; i < f->grid().dims[0]; ++i)
        for (std::size_t j = 0; j < 3; ++j)
            for (std::size_t k = 0; k < 2; ++k) ASSERT_EQ(f->value(i, j, k), sample(b + i, j, k)) << me << " row " << i;
    // Nothing missing anywhere: the same object back.
    const Value again = complete_rows(piece, slab_box(whole, me, P), whole, world());
    EXPECT_EQ(value_as<ScalarField3D>(again).get(), value_as<ScalarField3D>(piece).get());
}

TEST(Slabs, PiecesOnDifferentLatticesAreRefusedOnEveryRank) {
    const int me = world().rank(), P = world().size();
    if (P < 2) GTEST_SKIP() << "needs two ranks";
    const Grid3 whole{{8, 3, 3}, {1, 1, 1}, {0, 0, 0}};
    Grid3 odd = whole;
    if (me == 1) odd.dims[1] = 2;  // rank 1's piece has another y extent
    const RowRange mine = slab_rows(8, me, P);
    const Value piece = rows_field(odd, mine.begin, mine.end(), false);
    EXPECT_THROW(gather_rows(piece, whole, world()), std::runtime_error);
}

// A rank whose piece lacks its own rows (here the middle one's is empty) leaves a gap: every
// rank refuses, none waits for the others (the test's timeout would catch a hang).
TEST(Slabs, PiecesThatLeaveAGapAreRefusedOnEveryRank) {
    const int me = world().rank(), P = world().size();
    if (P < 3) GTEST_SKIP() << "needs three ranks";
    const Grid3 whole{{9, 3, 3}, {1, 1, 1}, {0, 0, 0}};
    const RowRange mine = slab_rows(9, me, P);
    const Value piece = rows_field(whole, mine.begin, me == 1 ? mine.begin : mine.end(), false);
    EXPECT_THROW(gather_rows(piece, whole, world()), std::runtime_error);
    world().barrier();  // every rank got here
}

}  // namespace
}  // namespace pf
