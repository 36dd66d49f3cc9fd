// The device driver of FieldLines: batches of seeds into slots, the kernel of field_lines.cl, the
// compaction of lines that fitted and the re-trace of longer ones into slots of their length.
#include "backends/opencl/field_lines.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include "backends/opencl/field_lines.cl.hpp"
#include "core/settings.hpp"

namespace pf::opencl {

using namespace kernels;

namespace {

// Slots of the first pass: at most this many bytes (and the device's largest allocation) for a
// batch, at least kMinSlot vertices a seed, at most kMaxBatch seeds a launch.
constexpr std::uint64_t kSlotBudget = 64ull << 20;
constexpr std::uint64_t kMinSlot = 256;
constexpr std::uint64_t kMaxBatch = 65536;
constexpr std::size_t kVertexBytes = 4 * sizeof(cl_float);  // x, y, z, |F|

Polylines empty_polylines() {
    Polylines p;
    p.vertex_scalars["magnitude"];
    p.vertex_scalars["seed"];
    return p;
}

// Double inside the kernels where the device has it; float otherwise, or for float32 samples when
// $PLASMAFLOW_FIELDLINES_FLOAT_KERNEL is set (tests of the path a device without double takes).
bool double_kernel(const Device& d, Precision p) {
    if (p == Precision::Float64) return true;
    const char* force = env_setting("PLASMAFLOW_FIELDLINES_FLOAT_KERNEL");
    return d.info().fp64 && !(force && *force && std::string(force) != "0");
}

cl_program field_lines_program(Device& d, Precision p, bool dbl) {
    return d.program("field_lines", cl_source::kFieldLines, d.real_options(p) + (dbl ? " -DFL_DOUBLE=1" : ""));
}

// Host values in the kernels' real type.
class Reals {
public:
    Reals(Device& d, const std::vector<double>& v, bool dbl, const char* what)
        : buffer_(d, std::max<std::size_t>(v.size(), 1) * (dbl ? sizeof(double) : sizeof(float)), what) {
        if (v.empty()) return;
        if (dbl) {
            d.write(buffer_, v.data(), v.size() * sizeof(double));
        } else {
            std::vector<float> f(v.begin(), v.end());
            d.write(buffer_, f.data(), f.size() * sizeof(float));
        }
    }
    const Buffer& buffer() const { return buffer_; }

private:
    Buffer buffer_;
};

template <class T>
void write_vector(Device& d, const Buffer& b, const std::vector<T>& v) {
    if (!v.empty()) d.write(b, v.data(), v.size() * sizeof(T));
}
template <class T>
std::vector<T> read_vector(Device& d, const Buffer& b, std::size_t n) {
    std::vector<T> v(n);
    if (n) d.read(b, v.data(), n * sizeof(T));
    return v;
}

// What one launch of field_lines gives per seed.
struct Launch {
    std::vector<cl_uint> counts;  // 2 per seed
    std::vector<cl_int> closed;
    std::vector<cl_float> seed_mag;
};

class DeviceTracer {
public:
    DeviceTracer(Device& d, const std::array<DeviceArray, 3>& c, const Grid3& g, const FieldLineOptions& opt)
        : d_(d), c_(c), dbl_(double_kernel(d, c[0].precision)),
          program_(field_lines_program(d, c[0].precision, dbl_)) {
        // The constants of trace() in field_lines.cpp, computed the same way.
        Vec3 lo, hi;
        field_line_box(g, lo, hi);
        const double cell = field_line_cell(g);
        double max_length = opt.max_length;
        if (max_length <= 0) {
            const Vec3 e{lo[0] - hi[0], lo[1] - hi[1], lo[2] - hi[2]};
            max_length = 2 * std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        }
        const double close = opt.closure_distance * cell;
        const double away = std::max(4.0, 2.0 * opt.closure_distance) * cell;
        const bool adaptive = opt.integrator == FieldLineIntegrator::RK45;
        const double hmin = opt.min_step * cell, hmax = opt.max_step * cell;
        const double h0 = adaptive ? std::min(hmax, std::max(hmin, 0.5 * cell)) : opt.step * cell;
        for (std::size_t a = 0; a < 3; ++a) rp_.push_back(lo[a]);
        for (std::size_t a = 0; a < 3; ++a) rp_.push_back(hi[a]);
        for (std::size_t a = 0; a < 3; ++a) rp_.push_back(1.0 / g.spacing[a]);
        for (double v : {cell, opt.min_magnitude, close * close, away * away, hmin, hmax, h0, opt.tolerance, max_length})
            rp_.push_back(v);
        const std::size_t stride[3] = {g.dims[1] * g.dims[2], g.dims[2], 1};
        for (std::size_t a = 0; a < 3; ++a) ip_.push_back(g.dims[a]);
        for (std::size_t a = 0; a < 3; ++a) ip_.push_back(stride[a]);
        for (std::size_t a = 0; a < 3; ++a) ip_.push_back(g.dims[a] < 2 ? 1 : 0);
        ip_.push_back(adaptive ? 1 : 0);
        ip_.push_back(opt.forward ? 1 : 0);
        ip_.push_back(opt.backward ? 1 : 0);
        ip_.push_back(opt.max_steps);
    }

    // Traces seeds[i] for i in `which`, seed k's vertices into slots[start[k], start[k] + cap[k]).
    Launch run(const std::vector<Vec3>& seeds, const std::vector<std::size_t>& which,
               const std::vector<cl_ulong>& start, const std::vector<cl_uint>& cap, const Buffer& slots) {
        const std::size_t n = which.size();
        std::vector<double> xyz;
        xyz.reserve(3 * n);
        for (std::size_t i : which)
            for (std::size_t a = 0; a < 3; ++a) xyz.push_back(seeds[i][a]);
        const Reals rp(d_, rp_, dbl_, "the field-line constants");
        const Reals sb(d_, xyz, dbl_, "the seeds");
        Buffer ib(d_, ip_.size() * sizeof(cl_ulong), "the field-line constants");
        write_vector(d_, ib, ip_);
        Buffer startb(d_, std::max<std::size_t>(n, 1) * sizeof(cl_ulong), "the line slots");
        Buffer capb(d_, std::max<std::size_t>(n, 1) * sizeof(cl_uint), "the line slots");
        write_vector(d_, startb, start);
        write_vector(d_, capb, cap);
        Buffer countb(d_, std::max<std::size_t>(n, 1) * 2 * sizeof(cl_uint), "the line lengths");
        Buffer closedb(d_, std::max<std::size_t>(n, 1) * sizeof(cl_int), "the line flags");
        Buffer magb(d_, std::max<std::size_t>(n, 1) * sizeof(cl_float), "the seed magnitudes");
        Kernel k(d_, program_, "field_lines");
        k.arg(*c_[0].buffer).arg(*c_[1].buffer).arg(*c_[2].buffer).arg(rp.buffer()).arg(ib).arg(sb.buffer());
        k.arg(startb).arg(capb).arg(slots).arg(countb).arg(closedb).arg(magb).arg(cl_uint(n));
        k.enqueue(n);
        d_.finish();
        return {read_vector<cl_uint>(d_, countb, 2 * n), read_vector<cl_int>(d_, closedb, n),
                read_vector<cl_float>(d_, magb, n)};
    }

    // The `count[k]` vertices at slots[from[k]] of each k, end to end (k's first at to[k]).
    std::vector<cl_float4> compact(const Buffer& slots, const std::vector<cl_ulong>& from, const std::vector<cl_ulong>& to,
                                   const std::vector<cl_uint>& count, std::size_t total) {
        std::vector<cl_float4> out(total);
        if (total == 0) return out;
        const std::size_t n = from.size();
        Buffer fromb(d_, n * sizeof(cl_ulong), "the line offsets"), tob(d_, n * sizeof(cl_ulong), "the line offsets");
        Buffer countb(d_, n * sizeof(cl_uint), "the line lengths");
        Buffer outb(d_, total * kVertexBytes, "the field-line vertices");
        write_vector(d_, fromb, from);
        write_vector(d_, tob, to);
        write_vector(d_, countb, count);
        Kernel k(d_, program_, "compact_lines");
        k.arg(slots).arg(fromb).arg(tob).arg(countb).arg(outb).arg(cl_uint(n));
        k.enqueue(n);
        d_.finish();
        d_.read(outb, out.data(), total * kVertexBytes);
        return out;
    }

private:
    Device& d_;
    const std::array<DeviceArray, 3>& c_;
    bool dbl_;
    cl_program program_;
    std::vector<double> rp_;
    std::vector<cl_ulong> ip_;
};

}  // namespace

Polylines trace_field_lines_on_device(Device& d, const std::array<DeviceArray, 3>& c, const Grid3& g,
                                      const std::vector<Vec3>& seeds, const FieldLineOptions& opt,
                                      const Progress& ph, FieldLineStats* stats) {
    const std::size_t n = seeds.size();
    if (g.size() == 0 || n == 0) {
        if (stats) *stats = {0, n, 0};
        return empty_polylines();
    }
    d.require(c[0].precision, "the field's precision");
    const auto cancelled = [&] { return ph.cancelled && ph.cancelled(); };
    DeviceTracer tracer(d, c, g, opt);

    // Per seed: forward and backward vertex counts, closed, |F| at the seed, and where its
    // vertices are in `verts` (forward first, then backward, each in tracing order).
    std::vector<cl_uint> nf(n, 0), nb(n, 0);
    std::vector<char> closed(n, 0);
    std::vector<float> seed_mag(n, 0);
    std::vector<std::uint64_t> at(n, 0);
    std::vector<cl_float4> verts;
    std::vector<std::size_t> overflow;  // seeds whose lines did not fit their first slot

    // First pass: batches of seeds, a slot of K vertices each (every vertex a line can have when
    // that fits the budget); the lines that fitted are compacted on the device and read.
    const std::uint64_t budget = std::min<std::uint64_t>(d.max_allocation(), kSlotBudget);
    const std::uint64_t most = std::max<std::uint64_t>(opt.max_steps, 1);  // a line's vertices, the seed aside
    std::uint64_t batch = std::min<std::uint64_t>(n, kMaxBatch);
    std::uint64_t K = std::min(most, std::max(kMinSlot, budget / (kVertexBytes * batch)));
    K = std::max<std::uint64_t>(1, std::min<std::uint64_t>(K, budget / kVertexBytes));
    batch = std::clamp<std::uint64_t>(budget / (kVertexBytes * K), 1, std::min<std::uint64_t>(n, kMaxBatch));
    std::uint64_t total = 0;  // vertices of all lines, the seeds included (as trace_field_lines counts)
    const auto too_many = [&] { return total > std::numeric_limits<std::uint32_t>::max(); };
    {
        Buffer slots(d, batch * K * kVertexBytes, "the field-line slots");
        for (std::size_t first = 0; first < n; first += batch) {
            if (cancelled()) return empty_polylines();
            const std::size_t last = std::min<std::size_t>(n, first + batch), m = last - first;
            std::vector<std::size_t> which(m);
            std::vector<cl_ulong> start(m);
            for (std::size_t k = 0; k < m; ++k) which[k] = first + k, start[k] = k * K;
            const std::vector<cl_uint> cap(m, static_cast<cl_uint>(K));
            auto lock = d.lock();
            const Launch r = tracer.run(seeds, which, start, cap, slots);
            std::vector<cl_ulong> from, to;
            std::vector<cl_uint> count;
            std::uint64_t fitted = 0;
            for (std::size_t k = 0; k < m; ++k) {
                const std::size_t i = first + k;
                nf[i] = r.counts[2 * k];
                nb[i] = r.counts[2 * k + 1];
                closed[i] = r.closed[k] != 0;
                seed_mag[i] = r.seed_mag[k];
                const std::uint64_t v = std::uint64_t(nf[i]) + nb[i];
                if (v == 0) continue;
                total += v + 1;
                if (v > K) {
                    overflow.push_back(i);
                    continue;
                }
                from.push_back(start[k]);
                to.push_back(fitted);
                count.push_back(static_cast<cl_uint>(v));
                at[i] = verts.size() + fitted;
                fitted += v;
            }
            if (!too_many()) {
                std::vector<cl_float4> got = tracer.compact(slots, from, to, count, fitted);
                verts.insert(verts.end(), got.begin(), got.end());
            }
            lock.unlock();
            if (ph.progress) ph.progress(0.9 * static_cast<double>(last) / static_cast<double>(n));
        }
    }
    if (too_many()) {  // Polylines offsets are 32-bit
        if (stats) *stats = {0, 0, total};
        return empty_polylines();
    }

    // Second pass: the lines that overflowed, traced again (the same steps) into slots of their
    // exact length, as many a launch as the budget holds; a line alone over the device's largest
    // allocation is an error (TooLarge), never cut short.
    std::size_t redone = 0;
    for (std::size_t o = 0; o < overflow.size();) {
        if (cancelled()) return empty_polylines();
        std::vector<std::size_t> which;
        std::vector<cl_ulong> start;
        std::vector<cl_uint> cap;
        std::uint64_t size = 0;
        for (; o < overflow.size() && which.size() < kMaxBatch; ++o) {
            const std::size_t i = overflow[o];
            const std::uint64_t v = std::uint64_t(nf[i]) + nb[i];
            if (!which.empty() && (size + v) * kVertexBytes > budget) break;
            which.push_back(i);
            start.push_back(size);
            cap.push_back(static_cast<cl_uint>(v));
            size += v;
        }
        auto lock = d.lock();
        Buffer slots(d, size * kVertexBytes, "the vertices of the longest field lines");
        const Launch r = tracer.run(seeds, which, start, cap, slots);
        for (std::size_t k = 0; k < which.size(); ++k) {
            const std::size_t i = which[k];
            if (r.counts[2 * k] != nf[i] || r.counts[2 * k + 1] != nb[i])
                throw opencl::Error(d.where() + ": field line " + std::to_string(i) +
                                    " traced twice gave different vertex counts");
            at[i] = verts.size() + start[k];
        }
        const std::size_t old = verts.size();
        verts.resize(old + size);
        d.read(slots, verts.data() + old, size * kVertexBytes);
        lock.unlock();
        redone += which.size();
        if (ph.progress) ph.progress(0.9 + 0.1 * static_cast<double>(redone) / static_cast<double>(overflow.size()));
    }
    if (ph.progress) ph.progress(1.0);

    // Seed order, each line backward half reversed, the seed, the forward half (as on the CPU).
    Polylines out = empty_polylines();
    out.vertices.reserve(total);
    auto& mag = out.vertex_scalars["magnitude"];
    auto& index = out.vertex_scalars["seed"];
    mag.reserve(total);
    index.reserve(total);
    FieldLineStats st;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t v = std::uint64_t(nf[i]) + nb[i];
        if (v == 0) {
            ++st.dropped;
            continue;
        }
        st.closed += closed[i] ? 1 : 0;
        const auto put = [&](const cl_float4& q) {
            out.vertices.push_back({q.s[0], q.s[1], q.s[2]});
            mag.push_back(q.s[3]);
        };
        for (std::uint64_t k = nb[i]; k-- > 0;) put(verts[at[i] + nf[i] + k]);
        out.vertices.push_back({static_cast<float>(seeds[i][0]), static_cast<float>(seeds[i][1]),
                                static_cast<float>(seeds[i][2])});
        mag.push_back(seed_mag[i]);
        for (std::uint64_t k = 0; k < nf[i]; ++k) put(verts[at[i] + k]);
        index.insert(index.end(), v + 1, static_cast<float>(i));
        out.offsets.push_back(static_cast<std::uint32_t>(out.vertices.size()));
    }
    if (stats) *stats = st;
    return out;
}

double field_line_max_magnitude_on_device(Device& d, const std::array<DeviceArray, 3>& c, std::size_t n) {
    if (n == 0) return 0;
    d.require(c[0].precision, "the field's precision");
    const bool dbl = double_kernel(d, c[0].precision);
    const std::size_t items = std::clamp<std::size_t>((n + 255) / 256, 1, 65536);
    const std::size_t per = (n + items - 1) / items;
    auto lock = d.lock();
    Buffer out(d, items * (dbl ? sizeof(double) : sizeof(float)), "the largest magnitudes");
    Kernel k(d, field_lines_program(d, c[0].precision, dbl), "max_magnitude");
    k.arg(*c[0].buffer).arg(*c[1].buffer).arg(*c[2].buffer).arg(cl_ulong(n)).arg(cl_ulong(per)).arg(out);
    k.arg(cl_uint(items));
    k.enqueue(items);
    d.finish();
    double m = 0;
    const auto take = [&](double v) { m = std::max(m, v); };
    if (dbl) {
        for (double v : read_vector<double>(d, out, items)) take(v);
    } else {
        for (float v : read_vector<float>(d, out, items)) take(v);
    }
    return m;
}

}  // namespace pf::opencl
