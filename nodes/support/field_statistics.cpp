// Exact statistics of a scalar field (see nodes/support/field_statistics.hpp and the method notes
// in nodes/FieldStatistics.cpp).
#include "nodes/support/field_statistics.hpp"

#include "core/sample_memory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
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
void for_chunks(std::size_t n, const Phases& ph, F&& f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (n + kChunk - 1) / kChunk), [&](const auto& r) {
        for (std::size_t c = r.begin(); c != r.end() && !ph.cancelled(); ++c)
            f(c, c * kChunk, std::min(n, (c + 1) * kChunk) - c * kChunk);
    });
}

// Puts the order statistic (by `less`) of every rank in `ranks` (sorted, unique, in [lo, hi)) at its place.
template <class T, class Less>
void select_ranks(T* a, std::size_t lo, std::size_t hi, std::span<const std::size_t> ranks, Less less,
                  const Phases& ph) {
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

// key(a[i]) at each rank (sorted, unique) of key order, exactly. Small inputs: std::nth_element on
// all. Large ones: brackets [lo, hi] around each rank from a sorted sample, one parallel pass
// counting values under/inside them, one copying the values inside, std::nth_element on those
// copies (a few % of n each); `a` is only read. If a bracket misses its rank (a sample unlike the
// data), std::nth_element on all. Selecting on all reorders: writable() gives a's values in memory
// that may be reordered (a itself, or a copy made only then).
template <class T, class Key, class Writable>
std::vector<T> order_statistics(const T* a, std::size_t n, const std::vector<std::size_t>& ranks, Key key,
                                const Phases& ph, Writable&& writable) {
    std::vector<T> out(ranks.size());
    auto by_key = [&](T x, T y) { return key(x) < key(y); };
    auto direct = [&] {
        T* w = writable();
        select_ranks(w, 0, n, ranks, by_key, ph);
        for (std::size_t i = 0; i < ranks.size(); ++i) out[i] = key(w[ranks[i]]);
        return out;
    };
    if (n <= kDirect) return direct();
    // Sample size m; a bracket spans +-4 sqrt(m) sample ranks, over 8 sigma of a sample quantile.
    const std::size_t m = std::clamp<std::size_t>(n / 64, 4096, 65536);
    const auto margin = 4 * static_cast<std::size_t>(std::sqrt(static_cast<double>(m)));
    // One sample per stratum of n / m values, at a hashed offset so that no grid period (a 256^3
    // grid has step 256: a plain stride would see a single z plane) can mislead it.
    std::vector<T> s(m);
    for (std::size_t i = 0, step = n / m; i < m; ++i) {
        std::uint64_t h = (i + 1) * 0x9E3779B97F4A7C15ull;  // splitmix64 finaliser
        h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull, h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
        s[i] = key(a[i * step + (h ^ (h >> 31)) % step]);
    }
    std::sort(s.begin(), s.end());
    struct Bracket {
        T lo, hi;
        std::vector<std::size_t> which;  // indices into ranks
        std::size_t under = 0, inside = 0;
        std::vector<T> values;
    };
    std::vector<Bracket> br;
    for (std::size_t i = 0; i < ranks.size(); ++i) {
        const auto at = static_cast<std::size_t>(static_cast<double>(ranks[i]) / static_cast<double>(n) * m);
        const T lo = at < margin ? std::numeric_limits<T>::lowest() : s[at - margin];
        const T hi = at + margin >= m ? std::numeric_limits<T>::max() : s[at + margin];
        if (!br.empty() && lo <= br.back().hi) br.back().hi = std::max(br.back().hi, hi);
        else br.push_back(Bracket{lo, hi, {}, 0, 0, {}});
        br.back().which.push_back(i);
    }
    const std::size_t nb = br.size(), chunks = (n + kChunk - 1) / kChunk;
    std::vector<std::size_t> under(chunks * nb), inside(chunks * nb);
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) {
        for (std::size_t j = 0; j < nb; ++j) {
            const T lo = br[j].lo, hi = br[j].hi;
            std::size_t u = 0, w = 0;
            for (std::size_t i = b; i < b + len; ++i) {
                const T k = key(a[i]);
                u += k < lo;
                w += (k >= lo) & (k <= hi);
            }
            under[c * nb + j] = u, inside[c * nb + j] = w;
        }
    });
    if (ph.cancelled()) return out;
    for (std::size_t c = 0; c < chunks; ++c)
        for (std::size_t j = 0; j < nb; ++j) {
            const std::size_t u = under[c * nb + j], w = inside[c * nb + j];
            under[c * nb + j] = br[j].inside;  // now: offset of chunk c's values in br[j].values
            br[j].under += u, br[j].inside += w;
        }
    for (const auto& b : br)
        for (std::size_t i : b.which)
            if (ranks[i] < b.under || ranks[i] >= b.under + b.inside) return direct();
    for (auto& b : br) b.values.resize(b.lo == b.hi ? 0 : b.inside);  // equal ends: the answer is lo
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) {
        for (std::size_t j = 0; j < nb; ++j) {
            if (br[j].values.empty() || inside[c * nb + j] == 0) continue;
            const T lo = br[j].lo, hi = br[j].hi;
            T *dst = br[j].values.data() + under[c * nb + j], *const end = dst + inside[c * nb + j], junk;
            for (std::size_t i = b; i < b + len; ++i) {  // branch-free: the bracket's values are mixed in
                const T k = key(a[i]);
                *(dst < end ? dst : &junk) = k;
                dst += (k >= lo) & (k <= hi);
            }
        }
    });
    tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t j) {
        Bracket& b = br[j];
        std::vector<std::size_t> local;
        for (std::size_t i : b.which) local.push_back(ranks[i] - b.under);
        if (!b.values.empty()) select_ranks(b.values.data(), 0, b.values.size(), local, std::less<T>(), ph);
        for (std::size_t q = 0; q < local.size(); ++q)
            out[b.which[q]] = b.values.empty() ? b.lo : b.values[local[q]];
    });
    return out;
}

// Exact percentiles (numpy 'linear') of key(a[i]), i in [0, n); see order_statistics for writable.
template <class T, class Key, class Writable>
std::vector<double> percentiles(const T* a, std::size_t n, const std::vector<double>& ps, Key key, const Phases& ph,
                                Writable&& writable) {
    std::vector<std::size_t> ranks;
    for (double p : ps) {
        auto [k, t] = percentile_rank(p, n);
        ranks.push_back(k);
        if (t > 0 && k + 1 < n) ranks.push_back(k + 1);
    }
    std::sort(ranks.begin(), ranks.end());
    ranks.erase(std::unique(ranks.begin(), ranks.end()), ranks.end());
    const std::vector<T> v = order_statistics(a, n, ranks, key, ph, writable);
    auto at = [&](std::size_t r) {
        const auto i = std::lower_bound(ranks.begin(), ranks.end(), r) - ranks.begin();
        return static_cast<double>(v[static_cast<std::size_t>(i)]);
    };
    std::vector<double> out;
    for (double p : ps) {
        auto [k, t] = percentile_rank(p, n);
        out.push_back(t > 0 && k + 1 < n ? lerp_numpy(at(k), at(k + 1), t) : at(k));
    }
    return out;
}

// Equal bins over [lo, hi]; values outside go to below/above. Bin b holds edges[b] <= v < edges[b+1]
// (the last bin also v == hi).
template <class T>
Histogram histogram(const T* a, std::size_t n, double lo, double hi, std::size_t bins, const Phases& ph) {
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

// Samples that a selection over all of them may reorder: `copy`, made from src's n samples the
// first time it is needed (a field's samples are shared with other nodes and never reordered).
template <class T>
T* writable_copy(const T* src, std::size_t n, LargeArray<T>& copy) {
    if (!copy) {
        copy = allocate_large<T>(n);
        std::copy(src, src + n, copy.get());
    }
    return copy.get();
}

template <class T>
FieldStats field_statistics(const SampleArray<T>& src, const StatsOptions& opt, const Phases& ph) {
    FieldStats st;
    const std::size_t n = src.size();
    std::vector<ChunkScan> cs((n + kChunk - 1) / kChunk);
    // 1. Counts, min, max, max|v| per chunk.
    for_chunks(n, ph, [&](std::size_t c, std::size_t b, std::size_t len) { scan_chunk(&src[b], len, b, cs[c]); });
    ph.progress(0.2);
    double maxabs = 0;
    st.min = std::numeric_limits<double>::infinity(), st.max = -st.min;
    st.first_nonfinite = std::numeric_limits<std::size_t>::max();
    for (auto& c : cs) {
        c.offset = st.count;
        st.count += c.finite, st.nan_count += c.nan, st.inf_count += c.inf;
        st.first_nonfinite = std::min(st.first_nonfinite, c.first_bad);
        st.min = std::min(st.min, c.min), st.max = std::max(st.max, c.max), maxabs = std::max(maxabs, c.maxabs);
    }
    if (st.count == 0) return st;
    // 2. Per-chunk moments of (v * scale - shift). The percentiles read the samples in place when
    //    all are finite (the usual case: no copy of the field to allocate and fault in); otherwise
    //    from a compact copy of the finite ones.
    const double scale = maxabs > 0 ? std::ldexp(1.0, std::clamp(-std::ilogb(maxabs), -1000, 1000)) : 1.0;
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
    auto writable = [&] { return writable_copy(src.data(), n, copy); };
    ph.progress(0.4);
    double cnt = 0, mean = 0, m2 = 0;  // Chan et al. merge, in chunk order
    for (const auto& c : cs) {
        if (c.finite == 0) continue;
        const double nb = static_cast<double>(c.finite), mb = c.sum / nb, tot = cnt + nb, d = mb - mean;
        mean += d * (nb / tot);
        m2 += c.m2 + d * d * (cnt * (nb / tot));
        cnt = tot;
    }
    st.mean = std::clamp((mean + shift) / scale, st.min, st.max);
    st.std = std::sqrt(m2 / cnt) / scale;
    // 3. Percentiles of the values and of |v|, then the histogram.
    const std::vector<double> ps{50.0, opt.low_percentile, opt.high_percentile};
    auto p = percentiles(values, st.count, ps, [](T x) { return x; }, ph, writable);
    st.median = p[0], st.low = p[1], st.high = p[2];
    ph.progress(0.6);
    // A selection may have reordered the copy: the same values, so the statistics below hold.
    if (copy) values = copy.get();
    st.abs_high = percentiles(values, st.count, {opt.high_percentile}, [](T x) { return std::abs(x); }, ph, writable)[0];
    ph.progress(0.8);
    if (copy) values = copy.get();
    st.histogram = opt.minmax_range ? histogram(values, st.count, st.min, st.max, opt.bins, ph)
                                    : histogram(values, st.count, st.low, st.high, opt.bins, ph);
    ph.progress(1.0);
    return st;
}

}  // namespace

FieldStats field_statistics(const ScalarField3D& field, const StatsOptions& opt, const Phases& ph) {
    return field.visit([&](const auto& v) { return field_statistics(v, opt, ph); });
}

std::vector<double> field_percentiles(const ScalarField3D& field, PercentileOf what, const std::vector<double>& ps,
                                      const Phases& ph) {
    return field.visit([&](const auto& src) -> std::vector<double> {
        using T = typename std::decay_t<decltype(src)>::value_type;
        auto keep = [what](T x) {
            if (!std::isfinite(x)) return false;
            if (what == PercentileOf::Positive) return x > T(0);
            return what != PercentileOf::NonzeroMagnitude || x != T(0);
        };
        const std::size_t n = static_cast<std::size_t>(std::count_if(src.begin(), src.end(), keep));
        if (n == 0) return {};
        // Every sample kept: read them in place (a copy only if a selection over all must reorder).
        LargeArray<T> copy;
        if (n != src.size()) {
            copy = allocate_large<T>(n);
            std::copy_if(src.begin(), src.end(), copy.get(), keep);
        }
        const T* values = copy ? copy.get() : src.data();
        auto writable = [&] { return writable_copy(src.data(), n, copy); };
        if (what == PercentileOf::Value || what == PercentileOf::Positive)
            return percentiles(values, n, ps, [](T x) { return x; }, ph, writable);
        return percentiles(values, n, ps, [](T x) { return std::abs(x); }, ph, writable);
    });
}

}  // namespace pf::kernels
