#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "kernels/statistics/field_statistics.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace field_statistics_test {

// The integers -15..8 in a shuffled order on a 2x3x4 grid (v = (5 * idx) % 24 - 15).
double shuffled(std::size_t i, std::size_t j, std::size_t k) {
    return static_cast<double>((5 * (12 * i + 4 * j + k)) % 24) - 15.0;
}

NodeRun stats(std::shared_ptr<const ScalarField3D> f, std::map<std::string, Value> params = {}) {
    return run_node("FieldStatistics", {{"field", std::move(f)}}, std::move(params));
}

std::int64_t integer(const NodeRun& r, const std::string& port) { return std::get<std::int64_t>(r.outputs.at(port)); }

// Reference values in long double (range to 1e4932, so squares of 1e308 fit) and numpy 'linear' percentiles.
struct Reference {
    std::vector<long double> sorted;
    long double mean = 0, std = 0;
    explicit Reference(const ScalarField3D& f) {
        for (std::size_t i = 0; i < f.size(); ++i)
            if (std::isfinite(f.value(i))) sorted.push_back(f.value(i));
        std::sort(sorted.begin(), sorted.end());
        for (auto x : sorted) mean += x;
        mean /= static_cast<long double>(sorted.size());
        for (auto x : sorted) std += (x - mean) * (x - mean);
        std = std::sqrt(std / static_cast<long double>(sorted.size()));
    }
    double percentile(double p) const {
        const double h = p / 100.0 * static_cast<double>(sorted.size() - 1);
        const auto k = static_cast<std::size_t>(std::floor(h));
        const long double t = h - static_cast<double>(k);
        if (k + 1 >= sorted.size()) return static_cast<double>(sorted[k]);
        return static_cast<double>(sorted[k] + (sorted[k + 1] - sorted[k]) * t);
    }
};

// |got - want| <= rel * max(|want|, scale): errors are judged against the data's magnitude.
void expect_rel(double got, double want, double rel, const char* what, double scale = 0) {
    EXPECT_TRUE(std::isfinite(got)) << what << " = " << got;
    EXPECT_LE(std::abs(got - want), rel * std::max(std::abs(want), scale))
        << what << ": got " << got << ", want " << want;
}

void expect_matches_reference(const NodeRun& r, const ScalarField3D& f, double rel) {
    Reference ref(f);
    const double lo = static_cast<double>(ref.sorted.front()), hi = static_cast<double>(ref.sorted.back());
    const double scale = std::max(std::abs(lo), std::abs(hi));
    EXPECT_EQ(r.number("min"), lo);
    EXPECT_EQ(r.number("max"), hi);
    expect_rel(r.number("mean"), static_cast<double>(ref.mean), rel, "mean", scale);
    expect_rel(r.number("std"), static_cast<double>(ref.std), rel, "std", scale);
    expect_rel(r.number("median"), ref.percentile(50), rel, "median", scale);
    expect_rel(r.number("low"), ref.percentile(1), rel, "low", scale);
    expect_rel(r.number("high"), ref.percentile(99), rel, "high", scale);
    EXPECT_EQ(integer(r, "count"), static_cast<std::int64_t>(ref.sorted.size()));
}

TEST(FieldStatistics, KnownAnswersOnAShuffledRamp) {
    auto r = stats(make_field({2, 3, 4}, shuffled));
    EXPECT_EQ(r.number("min"), -15.0);
    EXPECT_EQ(r.number("max"), 8.0);
    EXPECT_DOUBLE_EQ(r.number("mean"), -3.5);
    EXPECT_DOUBLE_EQ(r.number("std"), 6.922186552431729);  // sqrt((24^2 - 1) / 12)
    EXPECT_DOUBLE_EQ(r.number("median"), -3.5);            // numpy.median
    EXPECT_NEAR(r.number("low"), -14.77, 1e-12);           // numpy.percentile(v, 1)
    EXPECT_NEAR(r.number("high"), 7.77, 1e-12);            // numpy.percentile(v, 99)
    EXPECT_NEAR(r.number("abs_high"), 14.77, 1e-12);       // numpy.percentile(abs(v), 99)
    EXPECT_EQ(integer(r, "count"), 24);
    EXPECT_EQ(integer(r, "nonfinite_count"), 0);
    EXPECT_TRUE(r.warnings.empty());

    auto q = stats(make_field({2, 3, 4}, shuffled), {{"low_percentile", 10.0}, {"high_percentile", 75.0}});
    EXPECT_NEAR(q.number("low"), -12.7, 1e-12);
    EXPECT_NEAR(q.number("high"), 2.25, 1e-12);
    EXPECT_NEAR(q.number("abs_high"), 9.25, 1e-12);
    EXPECT_DOUBLE_EQ(q.number("median"), -3.5);

    auto ends = stats(make_field({2, 3, 4}, shuffled), {{"low_percentile", 0.0}, {"high_percentile", 100.0}});
    EXPECT_EQ(ends.number("low"), -15.0);
    EXPECT_EQ(ends.number("high"), 8.0);
    EXPECT_EQ(ends.number("abs_high"), 15.0);
}

TEST(FieldStatistics, EvenAndOddCountsAndASingleSample) {
    auto odd = stats(make_field({1, 1, 5}, [](auto, auto, auto k) { return static_cast<double>(k * k); }));
    EXPECT_EQ(odd.number("median"), 4.0);
    EXPECT_NEAR(odd.number("low"), 0.04, 1e-15);  // h = 0.04 between 0 and 1
    EXPECT_NEAR(odd.number("high"), 16 - 0.04 * 7, 1e-12);
    auto one = stats(make_field({1, 1, 1}, [](auto, auto, auto) { return -2.5; }));
    for (const char* k : {"min", "max", "mean", "median", "low", "high"}) EXPECT_EQ(one.number(k), -2.5) << k;
    EXPECT_EQ(one.number("std"), 0.0);
    EXPECT_EQ(one.number("abs_high"), 2.5);
}

TEST(FieldStatistics, ConstantFieldHasZeroStdAndEqualPercentiles) {
    // 84000 samples: more than one chunk of the parallel reduction.
    auto r = stats(make_field({70, 40, 30}, [](auto, auto, auto) { return 0.1; }));
    EXPECT_EQ(r.number("std"), 0.0);
    for (const char* k : {"min", "max", "mean", "median", "low", "high", "abs_high"}) EXPECT_EQ(r.number(k), 0.1) << k;
    auto h = r.get<Histogram>("histogram");
    ASSERT_TRUE(h);
    EXPECT_EQ(h->below + h->above, 0u);
    EXPECT_EQ(std::count_if(h->counts.begin(), h->counts.end(), [](auto c) { return c == 84000; }), 1);
    EXPECT_LT(h->edges.front(), 0.1);
    EXPECT_GT(h->edges.back(), 0.1);
}

TEST(FieldStatistics, Float32AndFloat64GiveTheSameAnswers) {
    auto f64 = make_field({9, 10, 11}, [](auto i, auto j, auto k) { return std::sin(0.3 * i + 0.7 * j) * 8 + 0.25 * k; });
    auto f32 = to_float32(*f64);
    auto a = stats(f32), b = stats(to_float32(*f64));
    expect_matches_reference(a, *f32, 1e-12);
    for (const char* k : {"min", "max", "mean", "std", "median", "low", "high", "abs_high"})
        EXPECT_EQ(a.number(k), b.number(k)) << k;  // deterministic
    auto c = stats(f64);
    expect_matches_reference(c, *f64, 1e-12);
    for (const char* k : {"mean", "std", "median"}) EXPECT_NEAR(a.number(k), c.number(k), 1e-5) << k;
}

TEST(FieldStatistics, HugeAndTinyMagnitudesNeitherOverflowNorUnderflow) {
    for (double s : {1e-30, 1e30}) {  // float32: squares of 1e30 overflow float, of 1e-30 underflow it
        auto f = to_float32(*make_field({2, 3, 4}, [s](auto i, auto j, auto k) { return s * shuffled(i, j, k); }));
        SCOPED_TRACE(s);
        auto r = stats(f);
        expect_matches_reference(r, *f, 1e-12);
        expect_rel(r.number("std"), s * 6.922186552431729, 1e-6, "std");
    }
    for (double s : {1e-30, 1e30, 1e200, 1e-200, 1e300, 1e-310}) {  // float64, 1e-310 is subnormal
        auto f = make_field({2, 3, 4}, [s](auto i, auto j, auto k) { return s * shuffled(i, j, k); });
        SCOPED_TRACE(s);
        auto r = stats(f);
        expect_matches_reference(r, *f, s < 1e-300 ? 1e-9 : 1e-12);
        expect_rel(r.number("abs_high"), s * 14.77, s < 1e-300 ? 1e-9 : 1e-12, "abs_high");
    }
    // Values near the float64 limit: max - min, the naive sum and numpy's b - a overflow.
    auto edge = make_field({1, 2, 5}, [](auto, auto j, auto k) { return (j ? 1.7e308 : -1.7e308) * ((k + 1) / 5.0); });
    auto r = stats(edge);
    expect_matches_reference(r, *edge, 1e-12);
    expect_rel(r.number("std"), std::sqrt(0.2 * (1 + 4 + 9 + 16 + 25) / 25.0) * 1.7e308, 1e-12, "std");
    auto h = r.get<Histogram>("histogram");
    EXPECT_TRUE(std::all_of(h->edges.begin(), h->edges.end(), [](double e) { return std::isfinite(e); }));
    EXPECT_EQ(std::accumulate(h->counts.begin(), h->counts.end(), h->below + h->above), 10u);
    auto two = stats(make_field({1, 1, 2}, [](auto, auto, auto k) { return k ? 1.7e308 : -1.7e308; }));
    EXPECT_EQ(two.number("median"), 0.0);
    EXPECT_EQ(two.number("mean"), 0.0);
    EXPECT_EQ(two.number("std"), 1.7e308);
}

TEST(FieldStatistics, NonFiniteSamplesAreExcludedCountedAndWarnedAbout) {
    auto clean = make_field({3, 4, 5}, [](auto i, auto j, auto k) { return 20.0 * i + 5.0 * j + k; });
    auto dirty = make_field({3, 4, 5}, [](auto i, auto j, auto k) {
        if (i == 1 && j == 2 && k == 3) return kNaN;
        if (i == 2 && j == 0 && k == 0) return kInf;
        if (i == 2 && j == 3 && k == 4) return -kInf;
        return 20.0 * i + 5.0 * j + k;
    });
    for (auto f : {dirty, to_float32(*dirty)}) {
        auto r = stats(f);
        EXPECT_EQ(integer(r, "count"), 57);
        EXPECT_EQ(integer(r, "nonfinite_count"), 3);
        ASSERT_EQ(r.warnings.size(), 1u);
        EXPECT_EQ(r.warnings[0],
                  "3 of 60 samples are NaN or Inf (1 NaN, 2 Inf) and left out of every statistic; "
                  "first at voxel (1, 2, 3)");
        expect_matches_reference(r, *f, 1e-12);
        EXPECT_EQ(r.number("max"), 58.0);  // 59 is the -Inf voxel
        EXPECT_GT(r.number("std"), 0.0);
        auto h = r.get<Histogram>("histogram");
        EXPECT_EQ(std::accumulate(h->counts.begin(), h->counts.end(), h->below + h->above), 57u);
    }
    // The first bad voxel is found across chunks of the parallel scan.
    auto big = make_field({50, 50, 50}, [](auto i, auto j, auto k) {
        return (i == 45 && j == 1 && k == 1) || (i == 30 && j == 7 && k == 9) ? kNaN : 1.0 * k;
    });
    auto r = stats(big);
    ASSERT_EQ(r.warnings.size(), 1u);
    EXPECT_NE(r.warnings[0].find("2 of 125000 samples"), std::string::npos) << r.warnings[0];
    EXPECT_NE(r.warnings[0].find("first at voxel (30, 7, 9)"), std::string::npos) << r.warnings[0];
    EXPECT_EQ(integer(r, "count"), 124998);
    expect_matches_reference(r, *big, 1e-12);
}

std::shared_ptr<const ScalarField3D> absolute(const ScalarField3D& f) {
    std::vector<double> v(f.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::abs(f.value(i));
    return std::make_shared<const ScalarField3D>(f.grid(), std::move(v));
}

// Fields over 65536 samples take the bracketing path (a strided sample, then std::nth_element on
// the values inside the brackets); it must give the same order statistics as a full sort.
TEST(FieldStatistics, LargeFieldsGiveExactPercentiles) {
    auto noisy = make_field({60, 50, 40}, [](auto i, auto j, auto k) {
        const double h = std::sin(12.9898 * i + 78.233 * j + 37.719 * k) * 43758.5453;
        return 0.01 * static_cast<double>(i) + (h - std::floor(h)) - 0.7;
    });
    for (auto f : {noisy, to_float32(*noisy)}) {
        const Reference ref(*f), abs_ref(*absolute(*f));
        for (auto [lo, hi] : {std::pair{1.0, 99.0}, {0.0, 100.0}, {10.0, 75.0}, {50.0, 50.0}}) {
            SCOPED_TRACE(std::to_string(lo) + " " + std::to_string(hi));
            auto r = stats(f, {{"low_percentile", lo}, {"high_percentile", hi}});
            EXPECT_NEAR(r.number("low"), ref.percentile(lo), 1e-14);
            EXPECT_NEAR(r.number("high"), ref.percentile(hi), 1e-14);
            EXPECT_NEAR(r.number("median"), ref.percentile(50), 1e-14);
            EXPECT_NEAR(r.number("abs_high"), abs_ref.percentile(hi), 1e-14);
        }
    }
    // Mostly one value (brackets with equal ends) plus a tail.
    auto ties = make_field({50, 50, 50}, [](auto i, auto j, auto k) { return i < 40 ? 2.0 : -1.0 * (j + k); });
    auto r = stats(ties);
    expect_matches_reference(r, *ties, 1e-12);
    EXPECT_EQ(r.number("median"), 2.0);
    EXPECT_NEAR(r.number("abs_high"), Reference(*absolute(*ties)).percentile(99), 1e-12);  // inside the tail
    EXPECT_GT(r.number("abs_high"), 50.0);
}

TEST(FieldStatistics, PeriodicDataThatWouldMisleadAStridedSampleGivesExactPercentiles) {
    // 131072 samples, every even one small, every odd one huge: a sample taken at any even
    // stride would see only small values; the median lies between the two families.
    auto f = make_field({32, 64, 64}, [](auto i, auto j, auto k) {
        const double idx = static_cast<double>((i * 64 + j) * 64 + k);
        return k % 2 == 0 ? idx : 1e9 + idx;
    });
    std::vector<double> before(f->size());
    for (std::size_t i = 0; i < before.size(); ++i) before[i] = f->value(i);
    auto r = stats(f);
    expect_matches_reference(r, *f, 1e-12);
    EXPECT_DOUBLE_EQ(r.number("median"), 131070 + 0.5 * (1e9 + 1 - 131070));
    // The samples are read in place, and a selection over all of them works on a copy: the
    // input (shared with other nodes) is left as it was.
    for (std::size_t i = 0; i < before.size(); ++i) ASSERT_EQ(f->value(i), before[i]) << i;
    EXPECT_NEAR(r.number("abs_high"), Reference(*f).percentile(99), 1e-6);
}

// field_percentiles, every kind on a field larger than the direct-selection size, with samples
// each kind leaves out (NaN, +-Inf, zeros, negatives): the in-place ranking (left-out samples
// as -inf) equals numpy 'linear' on the sorted kept keys, and several queries in one call equal
// each query alone.
TEST(FieldPercentiles, EveryKindWithLeftOutSamplesIsExactAndQueriesTogetherEqualAlone) {
    auto f = make_field({40, 50, 60}, [](auto i, auto j, auto k) {
        const std::size_t idx = (i * 50 + j) * 60 + k;
        if (idx % 97 == 0) return kNaN;
        if (idx % 89 == 0) return idx % 2 ? kInf : -kInf;
        if (idx % 7 == 0) return 0.0;  // 1/7 zeros: NonzeroMagnitude leaves them out
        const double h = std::sin(12.9898 * i + 78.233 * j + 37.719 * k) * 43758.5453;
        return (h - std::floor(h)) * 10.0 - 3.0 + 1e-3 * static_cast<double>(i);  // both signs
    });
    using kernels::PercentileOf;
    const kernels::Progress ph{[](double) {}, [] { return false; }};
    const std::vector<double> ps{0.0, 0.5, 1.0, 25.0, 50.0, 99.0, 99.5, 100.0};
    const std::vector<std::pair<PercentileOf, std::function<bool(double)>>> kinds{
        {PercentileOf::Value, [](double v) { return std::isfinite(v); }},
        {PercentileOf::Magnitude, [](double v) { return std::isfinite(v); }},
        {PercentileOf::NonzeroMagnitude, [](double v) { return std::isfinite(v) && v != 0.0; }},
        {PercentileOf::Positive, [](double v) { return std::isfinite(v) && v > 0.0; }}};
    for (auto field : {f, to_float32(*f)}) {
        std::vector<kernels::PercentileQuery> all;
        std::vector<std::vector<double>> alone;
        for (const auto& [of, keep] : kinds) {
            std::vector<long double> keys;
            for (std::size_t i = 0; i < field->size(); ++i)
                if (const double v = field->value(i); keep(v))
                    keys.push_back(of == PercentileOf::Value || of == PercentileOf::Positive ? v : std::abs(v));
            std::sort(keys.begin(), keys.end());
            Reference ref(*field);
            ref.sorted = keys;
            const auto got = kernels::field_percentiles(*field, of, ps, ph);
            ASSERT_EQ(got.size(), ps.size());
            for (std::size_t i = 0; i < ps.size(); ++i)
                EXPECT_NEAR(got[i], ref.percentile(ps[i]), 1e-11) << "kind " << static_cast<int>(of) << " p " << ps[i];
            all.push_back({of, ps});
            alone.push_back(got);
        }
        const auto together = kernels::field_percentiles(*field, all, ph);
        ASSERT_EQ(together.size(), alone.size());
        for (std::size_t q = 0; q < alone.size(); ++q) EXPECT_EQ(together[q], alone[q]) << "query " << q;
    }
    // A kind no sample qualifies for gives no percentiles.
    auto negative = make_field({60, 50, 40}, [](auto i, auto, auto) { return -1.0 - static_cast<double>(i); });
    EXPECT_TRUE(kernels::field_percentiles(*negative, PercentileOf::Positive, {50.0}, ph).empty());
}

TEST(FieldStatistics, NoFiniteSampleIsAnErrorNamingTheInput) {
    for (double bad : {kNaN, kInf}) {
        try {
            stats(make_field({2, 2, 2}, [bad](auto, auto, auto) { return bad; }));
            FAIL() << "no error";
        } catch (const UserError& e) {
            EXPECT_EQ(e.code(), ErrorCode::BadInput);
            EXPECT_NE(e.format().find("input 'field'"), std::string::npos) << e.format();
            EXPECT_NE(e.format().find("no finite sample: all 8 are NaN or Inf"), std::string::npos) << e.format();
        }
    }
}

TEST(FieldStatistics, AnEmptyFieldIsAnError) {
    auto empty = std::make_shared<const ScalarField3D>(Grid3{{0, 4, 4}}, std::vector<float>{});
    try {
        stats(empty);
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(e.format().find("input 'field'"), std::string::npos) << e.format();
        EXPECT_NE(e.format().find("no samples"), std::string::npos) << e.format();
    }
}

TEST(FieldStatistics, HistogramCountsAndEdges) {
    auto f = make_field({2, 3, 4}, shuffled);
    auto mm = stats(f, {{"bins", std::int64_t{4}}, {"histogram_range", std::string("minmax")}}).get<Histogram>("histogram");
    ASSERT_TRUE(mm);
    EXPECT_EQ(mm->edges, (std::vector<double>{-15, -9.25, -3.5, 2.25, 8}));
    EXPECT_EQ(mm->counts, (std::vector<std::uint64_t>{6, 6, 6, 6}));  // the maximum is in the last bin
    EXPECT_EQ(mm->below + mm->above, 0u);
    EXPECT_EQ(mm->unit, "C/m^3");

    auto pc = stats(f, {{"bins", std::int64_t{4}}}).get<Histogram>("histogram");  // [p1, p99]
    ASSERT_EQ(pc->edges.size(), 5u);
    EXPECT_NEAR(pc->edges.front(), -14.77, 1e-12);
    EXPECT_NEAR(pc->edges.back(), 7.77, 1e-12);
    EXPECT_NEAR(pc->edges[2], -3.5, 1e-12);
    EXPECT_EQ(pc->counts, (std::vector<std::uint64_t>{5, 6, 6, 5}));
    EXPECT_EQ(pc->below, 1u);  // -15
    EXPECT_EQ(pc->above, 1u);  // 8

    auto big = make_field({40, 50, 60}, [](auto i, auto j, auto k) { return std::cos(0.1 * i * j) + 0.01 * k; });
    auto r = stats(big, {{"bins", std::int64_t{1000}}});
    auto h = r.get<Histogram>("histogram");
    ASSERT_EQ(h->counts.size(), 1000u);
    ASSERT_EQ(h->edges.size(), 1001u);
    EXPECT_EQ(std::accumulate(h->counts.begin(), h->counts.end(), h->below + h->above), 120000u);
    EXPECT_EQ(h->edges.front(), r.number("low"));
    EXPECT_EQ(h->edges.back(), r.number("high"));
    EXPECT_TRUE(std::is_sorted(h->edges.begin(), h->edges.end()));
    EXPECT_GE(h->below, 1100u);  // about 1% each side
    EXPECT_LE(h->below, 1300u);
}

TEST(FieldStatistics, BadParametersAreErrors) {
    auto f = make_field({2, 3, 4}, shuffled);
    try {
        stats(f, {{"low_percentile", 60.0}, {"high_percentile", 40.0}});
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(e.format().find("parameter 'low_percentile'"), std::string::npos) << e.format();
        EXPECT_NE(e.format().find("low_percentile 60 exceeds high_percentile 40"), std::string::npos) << e.format();
    }
    EXPECT_THROW(stats(f, {{"bins", std::int64_t{0}}}), UserError);
    EXPECT_THROW(stats(f, {{"high_percentile", 101.0}}), UserError);
    EXPECT_THROW(stats(f, {{"histogram_range", std::string("auto")}}), UserError);
    EXPECT_NO_THROW(stats(f, {{"low_percentile", 50.0}, {"high_percentile", 50.0}}));
}

}  // namespace field_statistics_test
}  // namespace
}  // namespace pf::test
