// FieldStatistics over the ranks of an MPI run (see field_statistics_ranks.hpp).
#include "kernels/statistics/field_statistics_ranks.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

namespace pf::kernels {
namespace {

constexpr std::size_t kChunk = std::size_t{1} << 16;  // samples read per bracket before the next one's turn

// The same bits as an unsigned integer of T's width.
template <class T>
using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;

// Order-preserving keys: for finite or infinite x, y, x < y exactly when key(x) < key(y), and -0
// takes +0's key (they compare equal, so they are one value to rank). A positive value's bits
// with the sign bit set; a negative value's bits all flipped.
template <class T>
std::uint64_t key_of(T x) {
    using B = Bits<T>;
    constexpr B sign = B{1} << (8 * sizeof(B) - 1);
    const B b = std::bit_cast<B>(x == T(0) ? T(0) : x);
    return (b & sign) ? static_cast<B>(~b) : static_cast<B>(b | sign);
}

template <class T>
T value_of(std::uint64_t key) {
    using B = Bits<T>;
    constexpr B sign = B{1} << (8 * sizeof(B) - 1);
    const auto k = static_cast<B>(key);
    return std::bit_cast<T>((k & sign) ? static_cast<B>(k & ~sign) : static_cast<B>(~k));
}

// The keys of one query in [lo, hi], as the ranks count them in one pass: in bins of 2^shift keys
// (bin first + (key - lo) >> shift of the pass), or all of them gathered.
struct Bracket {
    std::size_t query = 0;
    std::uint64_t lo = 0, hi = 0;
    bool gather = false;
    int shift = 0;
    std::size_t bins = 0, first = 0;
};

// One sought order statistic: the rank-th smallest (0-based) of a query's kept keys on all ranks.
struct Target {
    std::size_t query = 0;
    std::uint64_t rank = 0;
    std::uint64_t lo = 0, hi = 0;   // its key lies in [lo, hi]
    std::uint64_t under = 0;        // kept keys under lo, on all ranks
    std::uint64_t inside = 0;       // kept keys in [lo, hi], on all ranks
    std::size_t bracket = 0;        // in the current pass
    bool found = false;
};

// This rank's part of a pass: per bin of the counting brackets, its keys' count and smallest and
// largest offset from the bracket's lo (so that a bracket shrinks to the keys it holds, and a bin
// of equal keys, a run of zeros say, ends the search at once); its keys in the gathering ones.
struct LocalPass {
    std::vector<std::int64_t> counts;
    std::vector<std::uint64_t> low, high;
    std::vector<std::vector<std::uint64_t>> keys;
};

template <class T>
LocalPass local_pass(const T* a, std::size_t n, const std::vector<PercentileQuery>& queries,
                     const std::vector<Bracket>& brackets, std::size_t bins) {
    const std::size_t parts =
        std::min(static_cast<std::size_t>(std::max(1, tbb::this_task_arena::max_concurrency())), n / kChunk + 1);
    std::vector<LocalPass> part(parts);
    tbb::parallel_for(std::size_t{0}, parts, [&](std::size_t p) {
        LocalPass& mine = part[p];
        mine.counts.assign(bins, 0);
        mine.low.assign(bins, std::numeric_limits<std::uint64_t>::max());
        mine.high.assign(bins, 0);
        mine.keys.resize(brackets.size());
        const std::size_t begin = n * p / parts, end = n * (p + 1) / parts;
        for (std::size_t c0 = begin; c0 < end; c0 += kChunk) {
            const std::size_t c1 = std::min(end, c0 + kChunk);
            for (std::size_t j = 0; j < brackets.size(); ++j) {
                const Bracket& br = brackets[j];
                // Unsigned differences: one comparison tells whether a key is in [lo, hi]. Left-out
                // samples have -inf's key, under every bracket (they start at lowest()'s key).
                const std::uint64_t lo = br.lo, span = br.hi - br.lo;
                detail::with_key<T>(queries[br.query].of, [&](auto key) {
                    if (br.gather) {
                        auto& out = mine.keys[j];
                        for (std::size_t i = c0; i < c1; ++i)
                            if (const std::uint64_t d = key_of(key(a[i])) - lo; d <= span) out.push_back(lo + d);
                        return;
                    }
                    std::int64_t* count = mine.counts.data() + br.first;
                    std::uint64_t* low = mine.low.data() + br.first;
                    std::uint64_t* high = mine.high.data() + br.first;
                    const int shift = br.shift;
                    for (std::size_t i = c0; i < c1; ++i)
                        if (const std::uint64_t d = key_of(key(a[i])) - lo; d <= span) {
                            const std::uint64_t b = d >> shift;
                            ++count[b];
                            low[b] = std::min(low[b], d);
                            high[b] = std::max(high[b], d);
                        }
                });
            }
        }
    });
    LocalPass all = std::move(part[0]);
    for (std::size_t p = 1; p < parts; ++p) {
        for (std::size_t b = 0; b < bins; ++b) {
            all.counts[b] += part[p].counts[b];
            all.low[b] = std::min(all.low[b], part[p].low[b]);
            all.high[b] = std::max(all.high[b], part[p].high[b]);
        }
        for (std::size_t j = 0; j < brackets.size(); ++j)
            all.keys[j].insert(all.keys[j].end(), part[p].keys[j].begin(), part[p].keys[j].end());
    }
    return all;
}

// Sums the counts and takes the extreme offsets over the ranks. The communicator reduces signed
// integers: offsets go through the order-preserving map u -> u - 2^63.
void reduce_bins(LocalPass& pass, const Communicator& comm) {
    const std::size_t bins = pass.counts.size();
    comm.allreduce(pass.counts.data(), bins, ReduceOp::Sum);
    constexpr std::uint64_t flip = std::uint64_t{1} << 63;
    for (auto* side : {&pass.low, &pass.high}) {
        std::vector<std::int64_t> v(bins);
        for (std::size_t b = 0; b < bins; ++b) v[b] = std::bit_cast<std::int64_t>((*side)[b] ^ flip);
        comm.allreduce(v.data(), bins, side == &pass.low ? ReduceOp::Min : ReduceOp::Max);
        for (std::size_t b = 0; b < bins; ++b) (*side)[b] = std::bit_cast<std::uint64_t>(v[b]) ^ flip;
    }
}

// Every rank's gathered keys of each gathering bracket, sorted: the same on every rank.
std::vector<std::vector<std::uint64_t>> gather_keys(const LocalPass& mine, const std::vector<Bracket>& brackets,
                                                    const Communicator& comm) {
    std::string bytes;
    for (std::size_t j = 0; j < brackets.size(); ++j) {
        if (!brackets[j].gather) continue;
        const std::uint64_t count = mine.keys[j].size();
        bytes.append(reinterpret_cast<const char*>(&count), sizeof count);
        bytes.append(reinterpret_cast<const char*>(mine.keys[j].data()), count * sizeof(std::uint64_t));
    }
    std::vector<std::vector<std::uint64_t>> keys(brackets.size());
    for (const std::string& from : comm.allgather(bytes)) {
        std::size_t at = 0;
        for (std::size_t j = 0; j < brackets.size(); ++j) {
            if (!brackets[j].gather) continue;
            std::uint64_t count = 0;
            if (at + sizeof count > from.size()) throw std::logic_error("gathered percentile keys: short message");
            std::memcpy(&count, from.data() + at, sizeof count);
            at += sizeof count;
            if (count > (from.size() - at) / sizeof(std::uint64_t))
                throw std::logic_error("gathered percentile keys: short message");
            const std::size_t had = keys[j].size();
            keys[j].resize(had + count);
            std::memcpy(keys[j].data() + had, from.data() + at, count * sizeof(std::uint64_t));
            at += count * sizeof(std::uint64_t);
        }
    }
    for (auto& k : keys) std::sort(k.begin(), k.end());
    return keys;
}

// The next pass's brackets: one per distinct unfinished bracket of the targets, gathered when it
// holds few enough keys, else counted in up to 2^bits bins.
std::vector<Bracket> next_brackets(std::vector<Target>& targets, const Refinement& how, int bits, std::size_t& bins) {
    std::vector<Bracket> brackets;
    bins = 0;
    for (Target& t : targets) {
        if (t.found) continue;
        auto same = std::find_if(brackets.begin(), brackets.end(),
                                 [&](const Bracket& b) { return b.query == t.query && b.lo == t.lo && b.hi == t.hi; });
        if (same == brackets.end()) {
            Bracket b;
            b.query = t.query, b.lo = t.lo, b.hi = t.hi;
            b.gather = t.inside <= how.gather_limit;
            if (!b.gather) {
                b.shift = std::max(0, static_cast<int>(std::bit_width(t.hi - t.lo)) - bits);
                b.bins = static_cast<std::size_t>((t.hi - t.lo) >> b.shift) + 1;
                b.first = bins;
                bins += b.bins;
            }
            brackets.push_back(b);
            same = brackets.end() - 1;
        }
        t.bracket = static_cast<std::size_t>(same - brackets.begin());
    }
    return brackets;
}

// Narrows a target to the keys in the bin of its bracket that holds its rank (the pass reduced
// over all ranks).
void narrow(Target& t, const Bracket& b, const LocalPass& pass) {
    const std::uint64_t offset = t.rank - t.under;
    std::uint64_t before = 0;
    for (std::size_t i = b.first; i < b.first + b.bins; ++i) {
        const auto c = static_cast<std::uint64_t>(pass.counts[i]);
        if (offset < before + c) {
            t.lo = b.lo + pass.low[i];
            t.hi = b.lo + pass.high[i];
            t.under += before;
            t.inside = c;
            t.found = t.lo == t.hi;
            return;
        }
        before += c;
    }
    throw std::logic_error("percentile refinement: a rank beyond the counted keys");
}

template <class T>
std::vector<std::vector<double>> percentiles_on_ranks(const T* a, std::size_t n, const std::vector<PercentileQuery>& queries,
                                                      const Communicator& comm, const Refinement& how,
                                                      std::size_t* passes) {
    const int bits = std::clamp(static_cast<int>(std::bit_width(std::max<std::size_t>(how.bins, 2))) - 1, 1, 20);
    // The first pass counts every query's kept keys (finite ones, from lowest() to max()): their
    // number, on all ranks, says which ranks the percentiles need.
    std::vector<Target> targets;
    for (std::size_t q = 0; q < queries.size(); ++q) {
        Target t;
        t.query = q;
        t.lo = key_of(std::numeric_limits<T>::lowest()), t.hi = key_of(std::numeric_limits<T>::max());
        t.inside = std::numeric_limits<std::uint64_t>::max();  // unknown yet: counted, never gathered
        targets.push_back(t);
    }
    std::vector<std::uint64_t> kept(queries.size(), 0);
    std::vector<std::vector<std::size_t>> ranks(queries.size());
    bool first = true;
    std::size_t count_passes = 0;
    while (true) {
        std::size_t bins = 0;
        const std::vector<Bracket> brackets = next_brackets(targets, how, bits, bins);
        if (brackets.empty()) break;
        LocalPass pass = local_pass(a, n, queries, brackets, bins);
        ++count_passes;
        // Every rank has the same brackets, so the same collectives follow.
        if (bins > 0) reduce_bins(pass, comm);
        const bool any_gather = std::any_of(brackets.begin(), brackets.end(), [](const Bracket& b) { return b.gather; });
        const auto gathered = any_gather ? gather_keys(pass, brackets, comm) : std::vector<std::vector<std::uint64_t>>{};
        if (first) {
            // The per-query targets become one per sought rank, all in the query's whole bracket.
            std::vector<Target> sought;
            for (const Target& whole : targets) {
                const Bracket& b = brackets[whole.bracket];
                std::uint64_t total = 0;
                for (std::size_t i = 0; i < b.bins; ++i) total += static_cast<std::uint64_t>(pass.counts[b.first + i]);
                kept[whole.query] = total;
                if (total == 0) continue;
                ranks[whole.query] = percentile_ranks(queries[whole.query].ps, static_cast<std::size_t>(total));
                for (std::size_t r : ranks[whole.query]) {
                    Target t = whole;
                    t.rank = r;
                    t.inside = total;
                    sought.push_back(t);
                }
            }
            targets = std::move(sought);
            first = false;
        }
        for (Target& t : targets) {
            if (t.found) continue;
            const Bracket& b = brackets[t.bracket];
            if (!b.gather) {
                narrow(t, b, pass);
                continue;
            }
            const auto& k = gathered[t.bracket];
            if (k.size() != t.inside || t.rank - t.under >= k.size())
                throw std::logic_error("percentile refinement: gathered keys disagree with the counts");
            t.lo = t.hi = k[static_cast<std::size_t>(t.rank - t.under)];
            t.found = true;
        }
    }
    if (passes) *passes = count_passes;
    std::vector<std::vector<double>> out(queries.size());
    std::size_t next = 0;  // targets are in query order, each query's in rank order
    for (std::size_t q = 0; q < queries.size(); ++q) {
        if (kept[q] == 0) continue;
        std::vector<double> values;
        for (std::size_t i = 0; i < ranks[q].size(); ++i) values.push_back(static_cast<double>(value_of<T>(targets[next++].lo)));
        out[q] = percentiles_from_ranks(queries[q].ps, static_cast<std::size_t>(kept[q]), ranks[q], values);
    }
    return out;
}

}  // namespace

std::vector<std::vector<double>> field_percentiles_on_ranks(const ScalarField3D& own_rows,
                                                            const std::vector<PercentileQuery>& queries,
                                                            const Communicator& comm, const Refinement& how,
                                                            std::size_t* passes) {
    // Keys of float32 and float64 samples differ: every rank must hold the same precision.
    const std::int64_t width = own_rows.precision() == Precision::Float32 ? 4 : 8;
    std::int64_t widths[2] = {width, -width};
    comm.allreduce(widths, 2, ReduceOp::Max);
    if (widths[0] != -widths[1])
        throw std::invalid_argument("field_percentiles_on_ranks: the ranks hold samples of different precisions");
    return own_rows.visit(
        [&](const auto& v) { return percentiles_on_ranks(v.data(), v.size(), queries, comm, how, passes); });
}

FieldStats field_statistics_on_ranks(const ScalarField3D& own_rows, const StatsOptions& opt, const Communicator& comm,
                                     const Progress& ph) {
    const Progress uncancelled{{}, [] { return false; }};
    const auto progress = [&](double f) {
        if (ph.progress) ph.progress(f);
    };
    FieldStats st;
    // 1. Counts, min, max, max|v|; the first non-finite sample's index in the whole grid, whose
    //    storage is the ranks' samples one after the other.
    const SampleScan scan = scan_samples(own_rows, uncancelled);
    const std::uint64_t own_size = own_rows.size();
    std::uint64_t offset = 0;
    const auto sizes = comm.allgather(std::string(reinterpret_cast<const char*>(&own_size), sizeof own_size));
    for (int r = 0; r < comm.rank(); ++r) {
        std::uint64_t s = 0;
        std::memcpy(&s, sizes[static_cast<std::size_t>(r)].data(), std::min(sizeof s, sizes[static_cast<std::size_t>(r)].size()));
        offset += s;
    }
    std::int64_t counts[3] = {static_cast<std::int64_t>(scan.count), static_cast<std::int64_t>(scan.nan_count),
                              static_cast<std::int64_t>(scan.inf_count)};
    comm.allreduce(counts, 3, ReduceOp::Sum);
    constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
    const bool bad = scan.first_nonfinite != std::numeric_limits<std::size_t>::max();
    const std::int64_t first = comm.allreduce(bad ? static_cast<std::int64_t>(offset + scan.first_nonfinite) : kNone,
                                              ReduceOp::Min);
    double extremes[3] = {scan.min, -scan.max, -scan.max_abs};
    comm.allreduce(extremes, 3, ReduceOp::Min);
    st.count = static_cast<std::uint64_t>(counts[0]);
    st.nan_count = static_cast<std::uint64_t>(counts[1]), st.inf_count = static_cast<std::uint64_t>(counts[2]);
    st.first_nonfinite = first == kNone ? std::numeric_limits<std::size_t>::max() : static_cast<std::size_t>(first);
    st.min = extremes[0], st.max = -extremes[1];
    const double max_abs = -extremes[2];
    progress(0.2);
    if (st.count == 0) return st;
    // 2. Mean and std: the same scale and shift on every rank (from the global max|v| and min),
    //    each rank's moments merged in rank order, so every rank gets the same bits.
    const double scale = moment_scale(max_abs), shift = st.min * scale;
    const Moments mine = finite_moments(own_rows, scale, shift, uncancelled);
    const double packed[3] = {mine.count, mine.mean, mine.m2};
    Moments all;
    for (const std::string& from : comm.allgather(std::string(reinterpret_cast<const char*>(packed), sizeof packed))) {
        double m[3] = {0, 0, 0};
        if (from.size() != sizeof m) throw std::logic_error("gathered moments: wrong message size");
        std::memcpy(m, from.data(), sizeof m);
        merge_moments(all, m[0], m[1], m[2]);
    }
    set_mean_and_std(st, all, scale, shift);
    progress(0.4);
    // 3. Percentiles of the values and of |v|, all found together.
    const auto p = field_percentiles_on_ranks(
        own_rows,
        {{PercentileOf::Value, {50.0, opt.low_percentile, opt.high_percentile}},
         {PercentileOf::Magnitude, {opt.high_percentile}}},
        comm);
    st.median = p[0][0], st.low = p[0][1], st.high = p[0][2];
    st.abs_high = p[1][0];
    progress(0.8);
    // 4. The histogram: every rank makes the same edges from the same range, counts its own samples.
    st.histogram = opt.minmax_range ? finite_histogram(own_rows, st.min, st.max, opt.bins, uncancelled)
                                    : finite_histogram(own_rows, st.low, st.high, opt.bins, uncancelled);
    auto& h = st.histogram;
    std::vector<std::int64_t> bins(h.counts.size() + 2);
    bins[0] = static_cast<std::int64_t>(h.below), bins.back() = static_cast<std::int64_t>(h.above);
    for (std::size_t b = 0; b < h.counts.size(); ++b) bins[b + 1] = static_cast<std::int64_t>(h.counts[b]);
    comm.allreduce(bins.data(), bins.size(), ReduceOp::Sum);
    h.below = static_cast<std::uint64_t>(bins[0]), h.above = static_cast<std::uint64_t>(bins.back());
    for (std::size_t b = 0; b < h.counts.size(); ++b) h.counts[b] = static_cast<std::uint64_t>(bins[b + 1]);
    progress(1.0);
    return st;
}

}  // namespace pf::kernels
