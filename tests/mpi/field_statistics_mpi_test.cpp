// FieldStatistics on 1-4 ranks: every rank builds the same whole field, keeps its own rows and
// summarises them with field_statistics_on_ranks; the result must be the same on every rank and
// that of the serial field_statistics on the whole field: counts, min, max, the first non-finite
// voxel, the percentiles and the histogram exactly, mean and std to kMomentsRel. Then the node in
// a graph through the executor, against the serial run.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/executor.hpp"
#include "core/slabs.hpp"
#include "kernels/statistics/field_statistics.hpp"
#include "kernels/statistics/field_statistics_ranks.hpp"
#include "tests/mpi/mpi_test_support.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;
using kernels::FieldStats;
using kernels::PercentileOf;
using kernels::StatsOptions;
using test::SharedDir;
using test::world;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Mean and std differ from the serial ones by the grouping of the sums only (per rank instead of
// per 64 Ki-sample chunk): relative to max(|serial value|, max |sample|) for the mean and to the
// serial std for the std.
constexpr double kMomentsRel = 1e-14;

// 17 rows: uneven on 2, 3 and 4 ranks.
constexpr Dims3 kDims{17, 9, 7};

kernels::Progress quiet() { return {[](double) {}, [] { return false; }}; }

std::shared_ptr<const ScalarField3D> to_float32(const ScalarField3D& f) {
    std::vector<float> v(f.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(f.value(i));
    return std::make_shared<const ScalarField3D>(f.grid(), std::move(v), f.name(), f.unit());
}

template <class F>
std::shared_ptr<const ScalarField3D> field(F f, bool f32 = false, Dims3 dims = kDims) {
    auto whole = test::make_field(dims, f);
    return f32 ? to_float32(*whole) : whole;
}

// A smooth field with structure along every axis and both signs.
double wavy(std::size_t i, std::size_t j, std::size_t k) {
    const double x = static_cast<double>(i), y = static_cast<double>(j), z = static_cast<double>(k);
    return std::sin(0.7 * x + 0.3) * std::cos(0.45 * y) + 0.25 * std::sin(1.3 * z + 0.1 * x * y) + 0.01 * x;
}

// This rank's rows of the whole field.
std::shared_ptr<const ScalarField3D> own_rows(const std::shared_ptr<const ScalarField3D>& whole) {
    const RowRange r = slab_rows(whole->grid().dims[0], world().rank(), world().size());
    return value_as<ScalarField3D>(cut_rows(Value{whole}, r));
}

// Every number of a result, as bytes: ranks compare theirs bit for bit.
std::string bytes_of(const FieldStats& s) {
    std::string b;
    auto put = [&](const void* p, std::size_t n) { b.append(static_cast<const char*>(p), n); };
    for (double x : {s.min, s.max, s.mean, s.std, s.median, s.low, s.high, s.abs_high}) put(&x, sizeof x);
    for (std::uint64_t x : {s.count, s.nan_count, s.inf_count, std::uint64_t{s.first_nonfinite}}) put(&x, sizeof x);
    put(s.histogram.edges.data(), s.histogram.edges.size() * sizeof(double));
    put(s.histogram.counts.data(), s.histogram.counts.size() * sizeof(std::uint64_t));
    put(&s.histogram.below, sizeof s.histogram.below);
    put(&s.histogram.above, sizeof s.histogram.above);
    return b;
}

// Equal, and the same bits, but for the sign of a zero: -0 and +0 compare equal, so which one the
// serial selection leaves at a rank is arbitrary.
void expect_exact(double got, double want, const char* what) {
    if (std::isnan(want)) {
        EXPECT_TRUE(std::isnan(got)) << what;
        return;
    }
    EXPECT_EQ(got, want) << what;
    if (got != 0) {
        EXPECT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want)) << what;
    }
}

struct Worst {
    double mean = 0, std = 0;
};
Worst& worst() {
    static Worst w;
    return w;
}

void expect_close(double got, double want, double scale, const char* what, double& worst_seen) {
    const double d = std::abs(got - want), tol = kMomentsRel * scale;
    if (scale > 0) worst_seen = std::max(worst_seen, d / scale);
    EXPECT_LE(d, tol) << what << ": got " << got << ", want " << want;
}

void expect_matches_serial(const FieldStats& got, const FieldStats& want) {
    EXPECT_EQ(got.count, want.count);
    EXPECT_EQ(got.nan_count, want.nan_count);
    EXPECT_EQ(got.inf_count, want.inf_count);
    if (want.nan_count + want.inf_count > 0) {
        EXPECT_EQ(got.first_nonfinite, want.first_nonfinite);
    }
    if (want.count == 0) return;
    expect_exact(got.min, want.min, "min");
    expect_exact(got.max, want.max, "max");
    expect_exact(got.median, want.median, "median");
    expect_exact(got.low, want.low, "low");
    expect_exact(got.high, want.high, "high");
    expect_exact(got.abs_high, want.abs_high, "abs_high");
    const double peak = std::max(std::abs(want.min), std::abs(want.max));
    expect_close(got.mean, want.mean, std::max(std::abs(want.mean), peak), "mean", worst().mean);
    if (want.std == 0) {
        EXPECT_EQ(got.std, 0.0) << "std";
    } else {
        expect_close(got.std, want.std, want.std, "std", worst().std);
    }
    EXPECT_EQ(got.histogram.edges, want.histogram.edges);
    EXPECT_EQ(got.histogram.counts, want.histogram.counts);
    EXPECT_EQ(got.histogram.below, want.histogram.below);
    EXPECT_EQ(got.histogram.above, want.histogram.above);
}

// The distributed result of the whole field on this world, checked against the serial one and
// across the ranks; also the one-rank communicator on the whole field, which must be the serial
// result to the bit.
void check(const std::shared_ptr<const ScalarField3D>& whole, const StatsOptions& opt = {}) {
    const FieldStats got = kernels::field_statistics_on_ranks(*own_rows(whole), opt, world(), quiet());
    const FieldStats want = kernels::field_statistics(*whole, opt, quiet());
    expect_matches_serial(got, want);
    const std::vector<std::string> all = world().allgather(bytes_of(got));
    for (std::size_t r = 1; r < all.size(); ++r) EXPECT_EQ(all[r], all[0]) << "rank " << r << " differs from rank 0";
    const FieldStats alone = kernels::field_statistics_on_ranks(*whole, opt, serial_communicator(), quiet());
    SCOPED_TRACE("the one-rank communicator");
    expect_matches_serial(alone, want);
    if (want.count > 0) {
        expect_exact(alone.mean, want.mean, "mean");
        expect_exact(alone.std, want.std, "std");
    }
}

TEST(FieldStatisticsMpi, SmoothFieldsFloat64AndFloat32) {
    for (bool f32 : {false, true}) {
        SCOPED_TRACE(f32 ? "float32" : "float64");
        check(field(wavy, f32));
        check(field(wavy, f32), {0.0, 100.0, 64, false});
        check(field(wavy, f32), {12.5, 87.5, 7, true});
        check(field(wavy, f32), {50.0, 50.0, 1, false});
    }
}

TEST(FieldStatisticsMpi, ManyDuplicateValues) {
    for (bool f32 : {false, true}) {
        SCOPED_TRACE(f32 ? "float32" : "float64");
        // Three levels: every percentile and most histogram edges land on runs of equal values.
        auto levels = [](std::size_t i, std::size_t j, std::size_t k) {
            return std::round(std::clamp(wavy(i, j, k), -1.0, 1.0)) * 0.3;
        };
        check(field(levels, f32));
        check(field(levels, f32), {0.0, 100.0, 3, true});
        check(field(levels, f32), {33.0, 66.0, 5, false});
        // Each level is alone in its first-pass bin (its exponent): found there, nothing gathered.
        std::size_t passes = 0;
        const auto got = kernels::field_percentiles_on_ranks(*own_rows(field(levels, f32)),
                                                             {{PercentileOf::Value, {0, 10, 50, 90, 100}}}, world(),
                                                             {4096, 0}, &passes);
        const auto want = kernels::field_percentiles(*field(levels, f32), {{PercentileOf::Value, {0, 10, 50, 90, 100}}},
                                                     quiet());
        ASSERT_EQ(got.size(), 1u);
        ASSERT_EQ(got[0].size(), want[0].size());
        for (std::size_t i = 0; i < want[0].size(); ++i) expect_exact(got[0][i], want[0][i], "percentile");
        EXPECT_EQ(passes, 1u);
    }
}

TEST(FieldStatisticsMpi, NaNAndInfOnOneRankOnly) {
    // Rows 13 and 16 belong to the last rank on 1-4 ranks.
    auto spoilt = [](std::size_t i, std::size_t j, std::size_t k) {
        if (i == 13 && j == 0 && k == 0) return kInf;
        if (i == 16 && j == 2 && k == 3) return kNaN;
        if (i == 16 && j == 8 && k == 6) return -kInf;
        return wavy(i, j, k);
    };
    for (bool f32 : {false, true}) {
        SCOPED_TRACE(f32 ? "float32" : "float64");
        auto whole = field(spoilt, f32);
        check(whole);
        check(whole, {0.0, 100.0, 16, true});
        const FieldStats got = kernels::field_statistics_on_ranks(*own_rows(whole), {}, world(), quiet());
        EXPECT_EQ(got.nan_count, 1u);
        EXPECT_EQ(got.inf_count, 2u);
        EXPECT_EQ(got.first_nonfinite, whole->grid().index(13, 0, 0));
    }
}

TEST(FieldStatisticsMpi, ARankWhoseRowsAreAllNaN) {
    // The middle rank's rows (on one rank: every row, so no finite sample at all).
    const RowRange nan_rows = slab_rows(kDims[0], world().size() / 2, world().size());
    auto holed = [&](std::size_t i, std::size_t j, std::size_t k) {
        return i >= nan_rows.begin && i < nan_rows.end() ? kNaN : wavy(i, j, k);
    };
    for (bool f32 : {false, true}) {
        SCOPED_TRACE(f32 ? "float32" : "float64");
        check(field(holed, f32));
        check(field(holed, f32), {5.0, 95.0, 9, true});
    }
}

TEST(FieldStatisticsMpi, NoFiniteSampleAnywhere) {
    check(field([](std::size_t, std::size_t, std::size_t) { return kNaN; }));
    const FieldStats got = kernels::field_statistics_on_ranks(
        *own_rows(field([](std::size_t, std::size_t, std::size_t) { return kNaN; })), {}, world(), quiet());
    EXPECT_EQ(got.count, 0u);
    EXPECT_EQ(got.nan_count, kDims[0] * kDims[1] * kDims[2]);
    EXPECT_EQ(got.first_nonfinite, 0u);
}

TEST(FieldStatisticsMpi, ConstantFields) {
    for (bool f32 : {false, true})
        for (double c : {0.0, -2.5, 7e-3}) {
            SCOPED_TRACE(std::string(f32 ? "float32 " : "float64 ") + std::to_string(c));
            check(field([c](std::size_t, std::size_t, std::size_t) { return c; }, f32));
            check(field([c](std::size_t, std::size_t, std::size_t) { return c; }, f32), {0.0, 100.0, 4, true});
        }
}

TEST(FieldStatisticsMpi, HugeAndTinyMagnitudes) {
    for (double scale : {1e300, -1e300, 1e-300, 4e-320}) {
        SCOPED_TRACE(scale);
        check(field([scale](std::size_t i, std::size_t j, std::size_t k) { return scale * wavy(i, j, k); }));
        check(field([scale](std::size_t i, std::size_t j, std::size_t k) { return scale * wavy(i, j, k); }),
              {0.0, 100.0, 11, true});
    }
    // Both ends at once: max - min overflows, the histogram's range is halved.
    auto wide = [](std::size_t i, std::size_t j, std::size_t k) {
        const double v = wavy(i, j, k);
        return v > 0.5 ? 0.8e308 * v : v < -0.5 ? 0.8e308 * v : 1e-300 * v;
    };
    check(field(wide), {0.0, 100.0, 32, true});
    check(field(wide));
    for (float scale : {2e38f, 1e-38f, 1e-44f}) {
        SCOPED_TRACE(scale);
        check(field([scale](std::size_t i, std::size_t j, std::size_t k) { return scale * wavy(i, j, k); }, true));
    }
}

// Exact percentiles of every kind, with tiny refinement steps (many passes) and the defaults.
TEST(FieldStatisticsMpi, PercentilesOfEveryKindWithAnyRefinement) {
    auto mixed = [](std::size_t i, std::size_t j, std::size_t k) {
        if ((i * 31 + j * 7 + k) % 23 == 0) return 0.0;
        if ((i + j + k) % 41 == 5) return kNaN;
        return std::round(wavy(i, j, k) * 40) / 40;  // duplicates
    };
    const std::vector<kernels::PercentileQuery> queries = {
        {PercentileOf::Value, {0, 0.1, 1, 25, 33.3, 50, 66.7, 99, 99.9, 100}},
        {PercentileOf::Magnitude, {0, 50, 99, 100}},
        {PercentileOf::NonzeroMagnitude, {0, 1, 50, 100}},
        {PercentileOf::Positive, {0, 10, 90, 100}},
    };
    for (bool f32 : {false, true})
        for (auto how : {kernels::Refinement{2, 1}, kernels::Refinement{16, 3}, kernels::Refinement{}}) {
            SCOPED_TRACE(std::string(f32 ? "float32" : "float64") + " bins " + std::to_string(how.bins) +
                         " gather " + std::to_string(how.gather_limit));
            auto whole = field(mixed, f32);
            std::size_t passes = 0;
            const auto got = kernels::field_percentiles_on_ranks(*own_rows(whole), queries, world(), how, &passes);
            const auto want = kernels::field_percentiles(*whole, queries, quiet());
            ASSERT_EQ(got.size(), want.size());
            for (std::size_t q = 0; q < want.size(); ++q) {
                ASSERT_EQ(got[q].size(), want[q].size()) << "query " << q;
                for (std::size_t i = 0; i < want[q].size(); ++i) expect_exact(got[q][i], want[q][i], "percentile");
            }
            // 2 bins a pass halve a bracket: up to 32 or 64 counting passes, and one that gathers.
            const std::size_t key_bits = f32 ? 32 : 64;
            EXPECT_LE(passes, how.bins == 2 ? key_bits + 1 : how.bins == 16 ? key_bits / 4 + 1 : key_bits / 12 + 2);
        }
}

// 2.1 M samples, past the serial kernel's direct selection (it samples brackets there), with the
// default refinement: the passes a percentile takes, printed for the record.
TEST(FieldStatisticsMpi, LargeFieldsAndThePassesTheyTake) {
    for (bool f32 : {false, true}) {
        SCOPED_TRACE(f32 ? "float32" : "float64");
        auto whole = field(
            [](std::size_t i, std::size_t j, std::size_t k) {
                const double noise = static_cast<double>((i * 7919 + j * 104729 + k * 1299709) % 10007) / 10007.0;
                return wavy(i, j, k) * 3e-7 + 1e-9 * noise;
            },
            f32, {129, 128, 127});
        check(whole, {0.0, 100.0, 1000, true});
        std::size_t passes = 0;
        kernels::field_percentiles_on_ranks(*own_rows(whole), {{PercentileOf::Value, {1, 50, 99}}}, world(), {}, &passes);
        EXPECT_LE(passes, f32 ? 4u : 7u);
        // For the record (oversubscribed ranks make it noisy): all statistics of the whole field
        // serially, and of the rows on the ranks.
        const auto own = own_rows(whole);
        const auto t0 = std::chrono::steady_clock::now();
        kernels::field_statistics(*whole, {}, quiet());
        const auto t1 = std::chrono::steady_clock::now();
        world().barrier();
        const auto t2 = std::chrono::steady_clock::now();
        kernels::field_statistics_on_ranks(*own, {}, world(), quiet());
        const auto t3 = std::chrono::steady_clock::now();
        const auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
        if (world().rank() == 0)
            std::printf("[ info ] %s, %zu samples on %d rank(s): %zu passes (counting + gathering) per percentile set;"
                        " serial %.1f ms, on the ranks %.1f ms\n",
                        f32 ? "float32" : "float64", whole->size(), world().size(), passes, ms(t1 - t0), ms(t3 - t2));
    }
}

// ---- The node through the executor ---------------------------------------------------------


using test::run_graph;

TEST(FieldStatisticsMpi, TheNodeOnRanksGivesTheSerialOutputsOnEveryRank) {
    SharedDir dir;
    for (bool f32 : {false, true}) {
        SCOPED_TRACE(f32 ? "float32" : "float64");
        // NaN and Inf in the last rank's rows: the warning names the whole grid's voxel.
        auto whole = field(
            [](std::size_t i, std::size_t j, std::size_t k) {
                return i == 16 && j == 4 ? (k == 1 ? kNaN : k == 5 ? kInf : wavy(i, j, k)) : wavy(i, j, k);
            },
            f32);
        if (world().rank() == 0)
            test::run_node("WriteHDF5", {{"field", Value{whole}}},
                           {{"file", std::string("f.h5")}, {"field_name", std::string("/f")}}, {}, dir.path());
        world().barrier();
        // Two consumers: Gradient asks for ghost rows, which the statistics must not count twice.
        const Graph g = test::graph_from(R"("nodes": [
            {"id": "read", "type": "ReadHDF5", "params": {"file": "f.h5", "dataset": "/f"}},
            {"id": "grad", "type": "Gradient", "params": {"order": "4"}},
            {"id": "stats", "type": "FieldStatistics", "params": {"low_percentile": 3, "high_percentile": 97, "bins": 19}}],
          "links": [{"from": "read.field", "to": "stats.field"}, {"from": "read.field", "to": "grad.field"}])",
                                         dir.path());
        const RunResult dist = run_graph(g, dir.path(), true);
        ASSERT_TRUE(dist.ok()) << dist.find("stats")->error;
        const NodeRecord* stats = dist.find("stats");
        EXPECT_EQ(stats->distributed, world().size() > 1);
        EXPECT_FALSE(stats->on_rank_zero);
        // Every rank holds the outputs, the same ones.
        std::string mine;
        for (const auto& [port, v] : stats->outputs) {
            mine += port;
            if (auto d = std::get_if<double>(&v)) mine.append(reinterpret_cast<const char*>(d), sizeof *d);
            if (auto n = std::get_if<std::int64_t>(&v)) mine.append(reinterpret_cast<const char*>(n), sizeof *n);
            if (auto h = value_as<Histogram>(v)) {
                mine.append(reinterpret_cast<const char*>(h->edges.data()), h->edges.size() * sizeof(double));
                mine.append(reinterpret_cast<const char*>(h->counts.data()), h->counts.size() * sizeof(std::uint64_t));
                mine += h->unit;
            }
        }
        const auto all = world().allgather(mine);
        for (std::size_t r = 1; r < all.size(); ++r) EXPECT_EQ(all[r], all[0]) << "rank " << r;
        if (world().rank() == 0) {
            const RunResult serial = run_graph(g, dir.path(), false);
            ASSERT_TRUE(serial.ok());
            const NodeRecord* want = serial.find("stats");
            ASSERT_EQ(stats->outputs.size(), want->outputs.size());
            const double peak = std::max(std::abs(std::get<double>(want->outputs.at("min"))),
                                         std::abs(std::get<double>(want->outputs.at("max"))));
            for (const auto& [port, v] : want->outputs) {
                const Value& got = stats->outputs.at(port);
                if (auto d = std::get_if<double>(&v)) {
                    const double g2 = std::get<double>(got);
                    if (port == "mean") expect_close(g2, *d, std::max(std::abs(*d), peak), "mean", worst().mean);
                    else if (port == "std") expect_close(g2, *d, *d, "std", worst().std);
                    else expect_exact(g2, *d, port.c_str());
                } else if (auto n = std::get_if<std::int64_t>(&v)) {
                    EXPECT_EQ(std::get<std::int64_t>(got), *n) << port;
                } else if (auto h = value_as<Histogram>(v)) {
                    auto gh = value_as<Histogram>(got);
                    ASSERT_TRUE(gh);
                    EXPECT_EQ(gh->edges, h->edges);
                    EXPECT_EQ(gh->counts, h->counts);
                    EXPECT_EQ(gh->below, h->below);
                    EXPECT_EQ(gh->above, h->above);
                    EXPECT_EQ(gh->unit, h->unit);
                }
            }
            EXPECT_EQ(std::get<std::int64_t>(stats->outputs.at("nonfinite_count")), 2);
            // The same warning as the serial run's, from rank 0.
            EXPECT_EQ(stats->warnings, want->warnings);
        }
        world().barrier();
    }
}

TEST(FieldStatisticsMpi, WorstMomentDifferencesSeen) {
    // The largest relative mean/std difference from the serial kernel over the tests above
    // (run in order), on the rank that saw it.
    double w[2] = {worst().mean, worst().std};
    world().allreduce(w, 2, ReduceOp::Max);
    if (world().rank() == 0)
        std::printf("[ info ] on %d rank(s): mean within %.3g, std within %.3g (relative) of the serial kernel\n",
                    world().size(), w[0], w[1]);
    EXPECT_LE(w[0], kMomentsRel);
    EXPECT_LE(w[1], kMomentsRel);
}

}  // namespace
}  // namespace pf
