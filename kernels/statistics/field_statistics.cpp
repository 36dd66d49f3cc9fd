// Exact statistics of a scalar field (see kernels/statistics/field_statistics.hpp and the method notes
// in nodes/FieldStatistics.cpp).
#include "kernels/statistics/field_statistics.hpp"

#include "core/sample_memory.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <memory>
#include <span>
#include <vector>


#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

namespace pf::kernels {
namespace {

constexpr std::size_t kChunk = std::size_t{1} << 16;

struct ChunkScan {
    std::size_t finite = 0, nan = 0, inf = 0, first_bad = std::numeric_limits<std::size_t>::max();
    double min = std::numeric_limits<double>::infinity(), max = -std::numeric_limits<double>::infinity(), maxabs = 0;
    std::size_t offset = 0;  // where this chunk's finite values start in the compact copy
    double sum = 0, m2 = 0;  // shifted, scaled: sum and sum of squared deviations from the chunk mean
};

template <class T>
void scan_chunk(const T* v, std::size_t n, std::size_t base, ChunkScan& c) {
    constexpr T big = std::numeric_limits<T>::max();
    T lo = std::numeric_limits<T>::infinity(), hi = -lo, mag = 0;
    std::size_t bad = 0;
    for (std::size_t i = 0; i < n; ++i) {  // branch-free so that it vectorises
        const T x = v[i], a = std::abs(x);
        const bool fin = a <= big;
        bad += !fin;
        lo = fin && x < lo ? x : lo;
        hi = fin && x > hi ? x : hi;
        mag = fin && a > mag ? a : mag;
    }
    c.finite = n - bad;
    c.min = lo, c.max = hi, c.maxabs = mag;
    for (std::size_t i = 0; bad > 0 && i < n; ++i)
        if (!std::isfinite(v[i])) {
            c.first_bad = std::min(c.first_bad, base + i);
            (std::isnan(v[i]) ? c.nan : c.inf) += 1;
        }
}

// Sum of (x * scale - shift) and of squared deviations from the chunk mean, four accumulators.
template <class T>
void chunk_moments(const T* v, std::size_t n, double scale, double shift, ChunkScan& c) {
    double s[4] = {0, 0, 0, 0};
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4)
        for (int l = 0; l < 4; ++l) s[l] += static_cast<double>(v[i + l]) * scale - shift;
    for (; i < n; ++i) s[0] += static_cast<double>(v[i]) * scale - shift;
    c.sum = (s[0] + s[1]) + (s[2] + s[3]);
    const double m = n ? c.sum / static_cast<double>(n) : 0.0;
    double q[4] = {0, 0, 0, 0};
    for (i = 0; i + 4 <= n; i += 4)
        for (int l = 0; l < 4; ++l) {
            const double d = static_cast<double>(v[i + l]) * scale - shift - m;
            q[l] += d * d;
        }
    for (; i < n; ++i) {
        const double d = static_cast<double>(v[i]) * scale - shift - m;
        q[0] += d * d;
    }
    c.m2 = (q[0] + q[1]) + (q[2] + q[3]);
}

// numpy's _lerp: a + (b-a)t, or b - (b-a)(1-t) for t >= 0.5; a convex sum if b-a overflows.
inline double lerp_numpy(double a, double b, double t) {
    const double d = b - a;
    if (!std::isfinite(d)) return a * (1.0 - t) + b * t;
    return t >= 0.5 ? b - d * (1.0 - t) : a + d * t;
}

// The two order-statistic ranks the p-th percentile of n values interpolates between.
inline std::pair<std::size_t, double> percentile_rank(double p, std::size_t n) {
    const double h = p / 100.0 * static_cast<double>(n - 1);
    const auto k = std::min(static_cast<std::size_t>(std::floor(h)), n - 1);
    return {k, h - static_cast<double>(k)};
}

// Splits the chunks of [0, n) over the arena's threads; f(chunk, begin, length).
template <class F>
void for_chunks(std::size_t n, const Progress& ph, F&& f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (n + kChunk - 1) / kChunk), [&](const auto& r) {
        for (std::size_t c = r.begin(); c != r.end() && !ph.cancelled(); ++c)
            f(c, c * kChunk, std::min(n, (c + 1) * kChunk) - c * kChunk);
    });
}

// Puts the order statistic (by `less`) of every rank in `ranks` (sorted, unique, in [lo, hi)) at its place.
template <class T, class Less>
void select_ranks(T* a, std::size_t lo, std::size_t hi, std::span<const std::size_t> ranks, Less less,
                  const Progress& ph) {
    while (!ranks.empty() && ranks.front() == lo) {  // smallest: a linear scan, not a selection
        std::iter_swap(a + lo, std::min_element(a + lo, a + hi, less));
        ranks = ranks.subspan(1), ++lo;
    }
    while (!ranks.empty() && ranks.back() == hi - 1) {
        std::iter_swap(a + hi - 1, std::max_element(a + lo, a + hi, less));
        ranks = ranks.first(ranks.size() - 1), --hi;
    }
    if (ranks.empty() || ph.cancelled()) return;
    const std::size_t mid = ranks.size() / 2, r = ranks[mid];
    std::nth_element(a + lo, a + r, a + hi, less);
    select_ranks(a, lo, r, ranks.first(mid), less, ph);
    select_ranks(a, r + 1, hi, ranks.subspan(mid + 1), less, ph);
}

constexpr std::size_t kDirect = std::size_t{1} << 16;  // up to this many values: std::nth_element on all

// The key a query ranks is detail::with_key's, with every sample it leaves out mapped to -inf,
// below every kept key: the kept keys' order statistic k is then the whole array's order statistic
// excluded + k, so the samples are ranked in place, with no compact copy of the kept ones.
using detail::with_key;

// percentiles_from_ranks() with the order statistics in the samples' own type.
template <class T>
std::vector<double> interpolate(const std::vector<double>& ps, std::size_t n, const std::vector<std::size_t>& ranks,
                                const std::vector<T>& v) {
    return percentiles_from_ranks(ps, n, ranks, std::vector<double>(v.begin(), v.end()));
}

// One query's state between the passes.
template <class T>
struct Query {
    PercentileOf of;
    std::vector<double> ps;
    struct Bracket {
        T lo, hi;  // lo > -inf, so the left-out samples count as under
        std::size_t under = 0, inside = 0;
        LargeArray<T> values;  // the keys inside, when it holds a sought rank: uninitialised, pass 2 fills it
        std::vector<std::size_t> local;  // the ranks sought in it, relative to `under`
        std::vector<T> found;
    };
    std::vector<Bracket> br;
    std::size_t excluded = 0, kept = 0;
    std::vector<std::size_t> ranks;  // among the kept values
    bool fallback = false;           // a bracket missed its rank: select on a compact copy
};

// Exact percentiles of several queries over a[0, n) (only read), in two passes over the samples
// for all of them together. Small inputs, and a query whose brackets miss (a sample unlike the
// data), take a compact copy of the kept keys and std::nth_element on it.
// Brackets: from a sorted sample of m keys, +-4 sqrt(m) sample ranks (over 8 sigma of a sample
// quantile) around each sought rank's estimate; pass 1 counts the left-out samples and the keys
// under and inside each bracket, pass 2 copies the keys inside the brackets that hold a rank (a
// few % of n each), and std::nth_element on those copies finds the ranks.
template <class T>
std::vector<std::vector<double>> multi_percentiles(const T* a, std::size_t n, const std::vector<PercentileQuery>& in,
                                                   const Progress& ph) {
    constexpr T minus_inf = -std::numeric_limits<T>::infinity();
    std::vector<Query<T>> qs;
    for (const auto& q : in) qs.push_back(Query<T>{q.of, q.ps, {}, 0, 0, {}, false});
    auto compact_select = [&](Query<T>& q) -> std::vector<double> {
        std::vector<T> keys;
        with_key<T>(q.of, [&](auto key) {
            for (std::size_t i = 0; i < n; ++i)
                if (const T k = key(a[i]); k != minus_inf) keys.push_back(k);
        });
        if (keys.empty() || ph.cancelled()) return {};
        const auto ranks = percentile_ranks(q.ps, keys.size());
        select_ranks(keys.data(), 0, keys.size(), ranks, std::less<T>(), ph);
        std::vector<T> v;
        for (std::size_t r : ranks) v.push_back(keys[r]);
        return interpolate(q.ps, keys.size(), ranks, v);
    };
    std::vector<std::vector<double>> out(qs.size());
    if (n <= kDirect) {
        for (std::size_t i = 0; i < qs.size(); ++i) out[i] = compact_select(qs[i]);
        return out;
    }
    const std::size_t m = std::clamp<std::size_t>(n / 64, 4096, 65536);
    const auto margin = 4 * static_cast<std::size_t>(std::sqrt(static_cast<double>(m)));
    // One sample per stratum of n / m values, at a hashed offset so that no grid period (a 256^3
    // grid has step 256: a plain stride would see a single z plane) can mislead it.
    std::vector<std::size_t> at_index(m);
    for (std::size_t i = 0, step = n / m; i < m; ++i) {
        std::uint64_t h = (i + 1) * 0x9E3779B97F4A7C15ull;  // splitmix64 finaliser
        h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull, h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
        at_index[i] = i * step + (h ^ (h >> 31)) % step;
    }
    for (auto& q : qs) {
        std::vector<T> s(m);
        with_key<T>(q.of, [&](auto key) {
            for (std::size_t i = 0; i < m; ++i) s[i] = key(a[at_index[i]]);
        });
        std::sort(s.begin(), s.end());
        const auto left_out = static_cast<std::size_t>(std::upper_bound(s.begin(), s.end(), minus_inf) - s.begin());
        const std::size_t kept_est = std::max<std::size_t>(1, (m - left_out) * (n / m));
        for (std::size_t r : percentile_ranks(q.ps, kept_est)) {
            const double whole = static_cast<double>(left_out) / static_cast<double>(m) * static_cast<double>(n) +
                                 static_cast<double>(r);
            const auto at = std::min(m - 1, static_cast<std::size_t>(whole / static_cast<double>(n) * static_cast<double>(m)));
            T lo = at < margin ? std::numeric_limits<T>::lowest() : s[at - margin];
            T hi = at + margin >= m ? std::numeric_limits<T>::max() : s[at + margin];
            lo = std::max(lo, std::numeric_limits<T>::lowest());  // the left-out -inf stay under
            hi = std::max(hi, lo);
            if (!q.br.empty() && lo <= q.br.back().hi) q.br.back().hi = std::max(q.br.back().hi, hi);
            else q.br.push_back({lo, hi, 0, 0, nullptr, {}, {}});
        }
    }
    // Pass 1: per chunk and query, the left-out samples; per bracket, the keys under and inside.
    std::size_t slots = 0;
    std::vector<std::size_t> first_slot;  // query q's counters start at first_slot[q]: excluded, then 2 per bracket
    for (const auto& q : qs) first_slot.push_back(slots), slots += 1 + 2 * q.br.size();
    const std::size_t chunks = (n + kChunk - 1) / kChunk;
    std::vector<std::size_t> count(chunks * slots);
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) {
        std::size_t* cnt = &count[c * slots];
        for (std::size_t qi = 0; qi < qs.size(); ++qi) {
            const auto& q = qs[qi];
            std::size_t* qc = cnt + first_slot[qi];
            with_key<T>(q.of, [&](auto key) {
                std::size_t x = 0;
                for (std::size_t i = b; i < b + len; ++i) x += key(a[i]) == minus_inf;
                qc[0] = x;
                for (std::size_t j = 0; j < q.br.size(); ++j) {
                    const T lo = q.br[j].lo, hi = q.br[j].hi;
                    std::size_t u = 0, w = 0;
                    for (std::size_t i = b; i < b + len; ++i) {
                        const T k = key(a[i]);
                        u += k < lo;
                        w += (k >= lo) & (k <= hi);
                    }
                    qc[1 + 2 * j] = u, qc[2 + 2 * j] = w;
                }
            });
        }
    });
    if (ph.cancelled()) return out;
    // Totals, and each chunk's offset into a bracket's copy (in place of its inside count).
    for (std::size_t qi = 0; qi < qs.size(); ++qi) {
        auto& q = qs[qi];
        for (std::size_t c = 0; c < chunks; ++c) {
            std::size_t* qc = &count[c * slots + first_slot[qi]];
            q.excluded += qc[0];
            for (std::size_t j = 0; j < q.br.size(); ++j) {
                q.br[j].under += qc[1 + 2 * j];
                const std::size_t w = qc[2 + 2 * j];
                qc[2 + 2 * j] = q.br[j].inside;
                q.br[j].inside += w;
            }
        }
        q.kept = n - q.excluded;
        if (q.kept == 0) continue;
        q.ranks = percentile_ranks(q.ps, q.kept);
        for (std::size_t r : q.ranks) {
            const std::size_t whole = q.excluded + r;
            auto it = std::find_if(q.br.begin(), q.br.end(), [&](const auto& b) {
                return whole >= b.under && whole < b.under + b.inside;
            });
            if (it == q.br.end()) {
                q.fallback = true;
                break;
            }
            it->local.push_back(whole - it->under);
        }
        for (auto& b : q.br)
            if (!q.fallback && !b.local.empty() && b.lo != b.hi && b.inside > 0)
                b.values = allocate_large<T>(b.inside, false);  // equal ends: the answer is lo
    }
    // Pass 2: the keys inside the brackets that hold a sought rank. A few % of the keys are inside:
    // per chunk, a byte mask of them (a loop that vectorises), then the mask read 8 bytes at a
    // time, where all-zero words cost one test, so the copy touches only the keys inside.
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) {
        alignas(64) std::uint8_t mask[kChunk + 8];  // 64 KiB on the worker's stack
        for (std::size_t qi = 0; qi < qs.size(); ++qi) {
            auto& q = qs[qi];
            const std::size_t* qc = &count[c * slots + first_slot[qi]];
            with_key<T>(q.of, [&](auto key) {
                for (std::size_t j = 0; j < q.br.size(); ++j) {
                    auto& br = q.br[j];
                    if (!br.values) continue;
                    const std::size_t next = c + 1 < chunks ? count[(c + 1) * slots + first_slot[qi] + 2 + 2 * j] : br.inside;
                    if (next == qc[2 + 2 * j]) continue;  // none of this chunk's keys is inside
                    const T lo = br.lo, hi = br.hi;
                    const T* src = a + b;
                    for (std::size_t i = 0; i < len; ++i) {
                        const T k = key(src[i]);
                        mask[i] = static_cast<std::uint8_t>((k >= lo) & (k <= hi));
                    }
                    std::fill(mask + len, mask + (len + 7) / 8 * 8, std::uint8_t{0});
                    T* dst = br.values.get() + qc[2 + 2 * j];
                    for (std::size_t w = 0; w < len; w += 8) {
                        std::uint64_t word;
                        std::memcpy(&word, mask + w, 8);
                        while (word) {
                            const int byte = std::countr_zero(word) / 8;
                            *dst++ = key(src[w + static_cast<std::size_t>(byte)]);
                            word &= word - 1;  // each byte is 0 or 1: this clears the lowest set one
                        }
                    }
                }
            });
        }
    });
    if (ph.cancelled()) return out;
    std::vector<typename Query<T>::Bracket*> work;
    for (auto& q : qs)
        for (auto& b : q.br)
            if (!b.local.empty()) work.push_back(&b);
    tbb::parallel_for(std::size_t{0}, work.size(), [&](std::size_t w) {
        auto& b = *work[w];
        if (b.values) select_ranks(b.values.get(), 0, b.inside, b.local, std::less<T>(), ph);
        for (std::size_t r : b.local) b.found.push_back(b.values ? b.values[r] : b.lo);
    });
    for (std::size_t qi = 0; qi < qs.size(); ++qi) {
        auto& q = qs[qi];
        if (q.kept == 0) continue;
        if (q.fallback) {
            out[qi] = compact_select(q);
            continue;
        }
        std::vector<T> v;  // in rank order: brackets are sorted, and so are their local ranks
        for (const auto& b : q.br) v.insert(v.end(), b.found.begin(), b.found.end());
        out[qi] = interpolate(q.ps, q.kept, q.ranks, v);
    }
    return out;
}

// Equal bins over [lo, hi]; values outside go to below/above. Bin b holds edges[b] <= v < edges[b+1]
// (the last bin also v == hi). kFiniteOnly: NaN and Inf are skipped (else a[] must be all finite).
template <bool kFiniteOnly = false, class T>
Histogram histogram(const T* a, std::size_t n, double lo, double hi, std::size_t bins, const Progress& ph) {
    if (!(hi > lo)) {
        const double w = lo == 0 ? 0.5 : std::abs(lo) * 0.5;
        lo -= w, hi += w;
    }
    Histogram h;
    h.edges.resize(bins + 1);
    const double half = std::isfinite(hi - lo) ? 1.0 : 0.5;  // avoid hi - lo overflowing
    const double lo_s = lo * half, per = static_cast<double>(bins) / (hi * half - lo_s);
    for (std::size_t b = 0; b < bins; ++b) {
        const double t = static_cast<double>(b) / static_cast<double>(bins);
        h.edges[b] = half == 1.0 ? lo + (hi - lo) * t : lo * (1.0 - t) + hi * t;
    }
    h.edges[0] = lo, h.edges[bins] = hi;
    const std::size_t limit = std::max<std::size_t>(1, (std::size_t{1} << 23) / (bins + 2));  // 64 MiB
    const std::size_t parts = std::min<std::size_t>(
        {static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()), limit, n / kChunk + 1});
    std::vector<std::vector<std::uint64_t>> partial(parts);
    tbb::parallel_for(std::size_t{0}, parts, [&](std::size_t p) {
        std::vector<std::uint64_t> c(bins + 2, 0);  // [0] below, [bins + 1] above
        const std::size_t begin = n * p / parts, end = n * (p + 1) / parts;
        for (std::size_t c0 = begin; c0 < end && !ph.cancelled(); c0 += kChunk)
            for (std::size_t i = c0; i < std::min(end, c0 + kChunk); ++i) {
                const double v = static_cast<double>(a[i]);
                if constexpr (kFiniteOnly)
                    if (!std::isfinite(v)) continue;
                std::size_t b;
                if (v < lo) b = 0;
                else if (v > hi) b = bins + 1;
                else {
                    b = std::min(static_cast<std::size_t>((v * half - lo_s) * per), bins - 1);
                    while (b > 0 && v < h.edges[b]) --b;
                    while (b + 1 < bins && v >= h.edges[b + 1]) ++b;
                    ++b;
                }
                ++c[b];
            }
        partial[p] = std::move(c);
    });
    h.counts.assign(bins, 0);
    for (const auto& c : partial) {
        if (c.empty()) continue;
        h.below += c[0], h.above += c[bins + 1];
        for (std::size_t b = 0; b < bins; ++b) h.counts[b] += c[b + 1];
    }
    return h;
}

// Counts, min, max, max|v| per chunk (each chunk's offset: where its finite values start in a
// compact copy of them), and over all.
template <class T>
SampleScan scan_chunks(const T* a, std::size_t n, const Progress& ph, std::vector<ChunkScan>& cs) {
    cs.assign((n + kChunk - 1) / kChunk, ChunkScan{});
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) { scan_chunk(a + b, len, b, cs[c]); });
    SampleScan s;
    for (auto& c : cs) {
        c.offset = s.count;
        s.count += c.finite, s.nan_count += c.nan, s.inf_count += c.inf;
        s.first_nonfinite = std::min(s.first_nonfinite, c.first_bad);
        s.min = std::min(s.min, c.min), s.max = std::max(s.max, c.max), s.max_abs = std::max(s.max_abs, c.maxabs);
    }
    return s;
}

// The finite values' moments chunk by chunk, as field_statistics() sums them from its compact copy.
template <class T>
Moments finite_moments(const T* a, std::size_t n, double scale, double shift, const Progress& ph) {
    std::vector<ChunkScan> cs((n + kChunk - 1) / kChunk);
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) {
        const T* v = a + b;
        std::size_t finite = 0;
        for (std::size_t i = 0; i < len; ++i) finite += std::isfinite(v[i]);
        cs[c].finite = finite;
        if (finite == len) return chunk_moments(v, len, scale, shift, cs[c]);
        std::vector<T> kept;
        kept.reserve(finite);
        std::copy_if(v, v + len, std::back_inserter(kept), [](T x) { return std::isfinite(x); });
        chunk_moments(kept.data(), finite, scale, shift, cs[c]);
    });
    Moments m;
    for (const auto& c : cs)
        if (c.finite) merge_moments(m, static_cast<double>(c.finite), c.sum / static_cast<double>(c.finite), c.m2);
    return m;
}

template <class T>
FieldStats field_statistics(const SampleArray<T>& src, const StatsOptions& opt, const Progress& ph) {
    FieldStats st;
    const std::size_t n = src.size();
    std::vector<ChunkScan> cs;
    // 1. Counts, min, max, max|v| per chunk.
    const SampleScan scan = scan_chunks(src.data(), n, ph, cs);
    ph.progress(0.2);
    st.count = scan.count, st.nan_count = scan.nan_count, st.inf_count = scan.inf_count;
    st.first_nonfinite = scan.first_nonfinite;
    st.min = scan.min, st.max = scan.max;
    if (st.count == 0) return st;
    // 2. Per-chunk moments of (v * scale - shift). The percentiles read the samples in place when
    //    all are finite (the usual case: no copy of the field to allocate and fault in); otherwise
    //    from a compact copy of the finite ones.
    const double scale = moment_scale(scan.max_abs);
    const double shift = st.min * scale;
    const bool all_finite = st.count == n;
    LargeArray<T> copy;
    if (!all_finite) copy = allocate_large<T>(st.count);
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) {
        if (all_finite) return chunk_moments(src.data() + b, len, scale, shift, cs[c]);
        T* dst = copy.get() + cs[c].offset;
        if (cs[c].finite == len) std::copy(src.data() + b, src.data() + b + len, dst);
        else std::copy_if(src.data() + b, src.data() + b + len, dst, [](T x) { return std::isfinite(x); });
        chunk_moments(dst, cs[c].finite, scale, shift, cs[c]);
    });
    const T* values = all_finite ? src.data() : copy.get();
    ph.progress(0.4);
    Moments moments;  // in chunk order
    for (const auto& c : cs)
        if (c.finite) merge_moments(moments, static_cast<double>(c.finite), c.sum / static_cast<double>(c.finite), c.m2);
    set_mean_and_std(st, moments, scale, shift);
    // 3. Percentiles of the values and of |v| (two passes for both), then the histogram.
    const auto p = multi_percentiles(values, st.count,
                                     {{PercentileOf::Value, {50.0, opt.low_percentile, opt.high_percentile}},
                                      {PercentileOf::Magnitude, {opt.high_percentile}}},
                                     ph);
    if (ph.cancelled()) return st;
    st.median = p[0][0], st.low = p[0][1], st.high = p[0][2];
    st.abs_high = p[1][0];
    ph.progress(0.8);
    st.histogram = opt.minmax_range ? histogram(values, st.count, st.min, st.max, opt.bins, ph)
                                    : histogram(values, st.count, st.low, st.high, opt.bins, ph);
    ph.progress(1.0);
    return st;
}

}  // namespace

SampleScan scan_samples(const ScalarField3D& field, const Progress& ph) {
    std::vector<ChunkScan> cs;
    return field.visit([&](const auto& v) { return scan_chunks(v.data(), v.size(), ph, cs); });
}

double moment_scale(double max_abs) {
    return max_abs > 0 ? std::ldexp(1.0, std::clamp(-std::ilogb(max_abs), -1000, 1000)) : 1.0;
}

void merge_moments(Moments& m, double count, double mean, double m2) {
    if (count == 0) return;
    const double tot = m.count + count, d = mean - m.mean;
    m.mean += d * (count / tot);
    m.m2 += m2 + d * d * (m.count * (count / tot));
    m.count = tot;
}

Moments finite_moments(const ScalarField3D& field, double scale, double shift, const Progress& ph) {
    return field.visit([&](const auto& v) { return finite_moments(v.data(), v.size(), scale, shift, ph); });
}

void set_mean_and_std(FieldStats& st, const Moments& m, double scale, double shift) {
    st.mean = std::clamp((m.mean + shift) / scale, st.min, st.max);
    st.std = std::sqrt(m.m2 / m.count) / scale;
}

std::vector<std::size_t> percentile_ranks(const std::vector<double>& ps, std::size_t n) {
    std::vector<std::size_t> ranks;
    for (double p : ps) {
        auto [k, t] = percentile_rank(p, n);
        ranks.push_back(k);
        if (t > 0 && k + 1 < n) ranks.push_back(k + 1);
    }
    std::sort(ranks.begin(), ranks.end());
    ranks.erase(std::unique(ranks.begin(), ranks.end()), ranks.end());
    return ranks;
}

std::vector<double> percentiles_from_ranks(const std::vector<double>& ps, std::size_t n,
                                           const std::vector<std::size_t>& ranks, const std::vector<double>& values) {
    auto at = [&](std::size_t r) {
        const auto i = std::lower_bound(ranks.begin(), ranks.end(), r) - ranks.begin();
        return values[static_cast<std::size_t>(i)];
    };
    std::vector<double> out;
    for (double p : ps) {
        auto [k, t] = percentile_rank(p, n);
        out.push_back(t > 0 && k + 1 < n ? lerp_numpy(at(k), at(k + 1), t) : at(k));
    }
    return out;
}

Histogram finite_histogram(const ScalarField3D& field, double lo, double hi, std::size_t bins, const Progress& ph) {
    return field.visit([&](const auto& v) { return histogram<true>(v.data(), v.size(), lo, hi, bins, ph); });
}

FieldStats field_statistics(const ScalarField3D& field, const StatsOptions& opt, const Progress& ph) {
    return field.visit([&](const auto& v) { return field_statistics(v, opt, ph); });
}

std::vector<std::vector<double>> field_percentiles(const ScalarField3D& field, const std::vector<PercentileQuery>& queries,
                                                   const Progress& ph) {
    return field.visit([&](const auto& src) { return multi_percentiles(src.data(), src.size(), queries, ph); });
}

std::vector<double> field_percentiles(const ScalarField3D& field, PercentileOf what, const std::vector<double>& ps,
                                      const Progress& ph) {
    return field_percentiles(field, {{what, ps}}, ph)[0];
}

}  // namespace pf::kernels
