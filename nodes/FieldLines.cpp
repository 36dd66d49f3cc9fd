// FieldLines: lines of a vector field (e.g. E in V/m, the paper's Fig. 6) as Polylines, for viewing.
// Seeds: a lattice of about seed_count points over the box, seed_count random points drawn with
// probability ~ |F| per voxel (counter-based RNG: the same for any thread count), or given points.
// Each line solves dx/ds = F/|F| (s = arc length, m) on a trilinear interpolation of the components,
// forward then backward (budget: half of max_length/max_steps, then the rest); vertices run along F.
// Knobs: rk45 (Dormand-Prince, local error <= tolerance x step length: smaller costs more vertices)
// or rk4 (fixed step); steps in units of the smallest cell. A line stops on leaving the box (last
// segment clipped to the face), where |F| < min_magnitude, at max_length or max_steps, where F turns
// back > 90 deg in one step (sink, source, null), or on closing: coming within closure_distance of
// its seed (or of the forward end, for the backward half) after being max(4, 2 x closure_distance)
// cells away (first vertex = last). NaN/Inf: a step may not sample a cell with a NaN/Inf corner; the
// line ends before it (rk45 homes in to min_step, as at the |F| threshold). One-sample axes: F taken
// constant along them, lines stay in the sampled plane (those components count in |F| only). Lines
// of one vertex are dropped; vertex_scalars "seed" maps lines to seeds. Cost: ~6 (rk45) or 4 (rk4)
// samples per step plus rejected steps, parallel over seeds; random seeding: one pass over the field.
//
// backend (cpu / opencl / auto, device): on an OpenCL device one work-item traces one seed, in an
// OpenCL C copy of the CPU tracer (nodes/support/field_lines.cpp: double inside when the device
// has it, float otherwise); seeds are made on the host as above. A field already on that device
// (e.g. from Gradient with backend opencl) is read there: lattice and point seeding copy nothing
// to the host or the device (min_relative's max |F| is a reduction on the device); random seeding
// copies the field to the host for its |F| weights. Each seed writes its vertices into a slot of
// up to max_steps vertices (64 MiB of slots a batch, at least 256 a seed); lines that fitted are
// compacted on the device, longer ones traced again into slots of their exact length; a line over
// the device's largest allocation is a TooLarge error, never cut short. Output on the host, as
// the CPU's. Agreement (tests/nodes/FieldLinesOpenCL_test.cpp): on PoCL 3.1 (x86-64, double) the
// 363,124 vertices of the tests' analytic fields, both integrators and directions, are bit for
// bit the CPU's, with the same vertex counts, magnitudes, closed and dropped lines. The float
// kernel traces the same curves, not the same vertices: test circles (radius <= 1.5 m) within
// 2.2e-6 m of their radius, rk4 vertices within 1.1e-5 m of the CPU's, rk45 steps elsewhere along
// them. Progress and cancellation between batches of seeds. 1000 lattice seeds on a 64^3 float32
// dipole, 2 busy cores: rk45 0.14-0.17 s CPU (TBB), 0.27-0.30 s PoCL; rk4 0.22-0.30 s and
// 0.35-0.54 s (PoCL checks the kernel; a GPU is the point).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "core/node_type.hpp"
#include "nodes/support/field_lines.hpp"
#include "nodes/support/opencl/cl_runtime.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kSeeds = "seeds";
constexpr const char* kLines = "lines";
constexpr const char* kLineCount = "line_count";
constexpr const char* kVertexCount = "vertex_count";
constexpr const char* kSeeding = "seeding";
constexpr const char* kLattice = "lattice";
constexpr const char* kRandom = "random";
constexpr const char* kPoints = "points";
constexpr const char* kSeedCount = "seed_count";
constexpr const char* kSeed = "seed";
constexpr const char* kDirection = "direction";
constexpr const char* kBoth = "both";
constexpr const char* kForward = "forward";
constexpr const char* kBackward = "backward";
constexpr const char* kIntegrator = "integrator";
constexpr const char* kRK45 = "rk45";
constexpr const char* kRK4 = "rk4";
constexpr const char* kTolerance = "tolerance";
constexpr const char* kMinStep = "min_step";
constexpr const char* kMaxStep = "max_step";
constexpr const char* kStep = "step";
constexpr const char* kMinMagnitude = "min_magnitude";
constexpr const char* kMinRelative = "min_relative";
constexpr const char* kMaxLength = "max_length";
constexpr const char* kMaxSteps = "max_steps";
constexpr const char* kClosureDistance = "closure_distance";

NodeDecl declare() {
    NodeDecl d;
    d.type = "FieldLines";
    d.label = "Field lines";
    d.category = "Analysis";
    d.doc = "Lines of a vector field from lattice, |F|-weighted random or given seeds, by RK45 or RK4.";
    d.inputs = {
        port(kField, ValueType::VectorField3D, "vector field to trace (e.g. E)", "V/m"),
        optional_port(kSeeds, ValueType::Particles, "seed points (their positions) for seeding = points; "
                                                    "ignored otherwise", "m"),
    };
    d.outputs = {
        port(kLines, ValueType::Polylines,
             "one line per seed that moves, in seed order; vertex_scalars magnitude (|F|, field's unit) and seed "
             "(index of the line's seed among the seeds used)", "m"),
        port(kLineCount, ValueType::Integer, "number of lines"),
        port(kVertexCount, ValueType::Integer, "number of vertices of all lines"),
    };
    d.params = {
        enum_param(kSeeding, kLattice, {kLattice, kRandom, kPoints},
                   "lattice: regular lattice of about seed_count points over the box; random: seed_count points "
                   "with probability proportional to |F|; points: the positions of input seeds (at most "
                   "seed_count, every k-th when there are more; points outside the box give no line)"),
        integer_param(kSeedCount, 200, 1, 1e6, "number of seeds (lattice: about; random: exactly; points: at most)"),
        integer_param(kSeed, 0, 0, 9.007199254740992e15, "random seeding: random-number seed"),
        enum_param(kDirection, kBoth, {kBoth, kForward, kBackward},
                   "trace along F, against F, or both (one line through the seed)"),
        enum_param(kIntegrator, kRK45, {kRK45, kRK4},
                   "rk45: adaptive Dormand-Prince 5(4) (tolerance, min_step, max_step); rk4: fixed step"),
        number_param(kTolerance, 1e-6, 1e-12, 0.1, "",
                     "rk45: local position error allowed per step, relative to the step length; smaller costs "
                     "more vertices"),
        number_param(kMinStep, 0.01, 1e-6, 100.0, "", "rk45: smallest step, in units of the smallest cell size"),
        number_param(kMaxStep, 2.0, 1e-6, 100.0, "", "rk45: largest step, in units of the smallest cell size"),
        number_param(kStep, 0.25, 1e-6, 100.0, "", "rk4: the fixed step, in units of the smallest cell size"),
        number_param(kMinMagnitude, 0.0, 0.0, std::nullopt, "V/m",
                     "lines stop where |F| is below this (in the field's unit); 0 = min_relative x max |F|"),
        number_param(kMinRelative, 1e-4, 0.0, 1.0, "",
                     "when min_magnitude is 0: the stopping |F| as a fraction of the field's largest |F|"),
        number_param(kMaxLength, 0.0, 0.0, std::nullopt, "m",
                     "longest line (both directions together); 0 = twice the box diagonal"),
        integer_param(kMaxSteps, 100000, 1, 1e8, "most integration steps of a line (both directions together)"),
        number_param(kClosureDistance, 0.5, 0.0, 100.0, "",
                     "a line that comes back this close to its seed (in units of the smallest cell size) is "
                     "closed and stops; 0 = never"),
        opencl::backend_param(),
        opencl::device_param(),
    };
    return d;
}

}  // namespace

namespace kernels {

// The OpenCL C of the device backend: trace_field_lines (nodes/support/field_lines.cpp) step for
// step, one work-item per seed. The same operations in the same order, contraction to FMA off,
// std::min / max / clamp written as their comparisons, so in double (FL_DOUBLE: the device has
// it) the lines equal the CPU's; without double (FL_DOUBLE undefined) the same in float.
// REAL is the samples' type. Each work-item writes its forward then its backward vertices (the
// seed not included) into its slot while they fit, and always their counts.
constexpr const char* kFieldLinesSource = R"CLC(
#pragma OPENCL FP_CONTRACT OFF
#ifdef FL_DOUBLE
typedef double real;
#define LIT(x) x
#else
typedef float real;
#define LIT(x) x##f
#endif
#define Q(a, b) ((real)(a) / (real)(b))
#define MIN(a, b) ((b) < (a) ? (b) : (a))
#define MAX(a, b) ((a) < (b) ? (b) : (a))
inline real clamp_r(real v, real lo, real hi) {  // std::clamp: min(max(v, lo), hi)
    const real m = MAX(v, lo);
    return MIN(m, hi);
}

// Dormand-Prince 5(4); kE: 5th minus 4th order weights.
__constant real kA[7][6] = {
    {0, 0, 0, 0, 0, 0},
    {Q(1, 5), 0, 0, 0, 0, 0},
    {Q(3, 40), Q(9, 40), 0, 0, 0, 0},
    {Q(44, 45), Q(-56, 15), Q(32, 9), 0, 0, 0},
    {Q(19372, 6561), Q(-25360, 2187), Q(64448, 6561), Q(-212, 729), 0, 0},
    {Q(9017, 3168), Q(-355, 33), Q(46732, 5247), Q(49, 176), Q(-5103, 18656), 0},
    {Q(35, 384), 0, Q(500, 1113), Q(125, 192), Q(-2187, 6784), Q(11, 84)},
};
__constant real kE[7] = {Q(71, 57600), 0, Q(-71, 16695), Q(71, 1920), Q(-17253, 339200), Q(22, 525), Q(-1, 40)};

typedef struct {
    __global const REAL* c[3];
    real lo[3], hi[3], inv[3];
    ulong dims[3], stride[3];
    int flat[3];
} Field;

typedef struct {
    real cell, min_magnitude, close2, away2, hmin, hmax, h0, tolerance, max_length;
    ulong max_steps;
    int adaptive, forward, backward;
} Consts;

typedef struct {
    real dir[3];
    real mag;
    int finite, moves;
} Sample;

typedef struct {
    real length;
    ulong steps;
    ulong count;    // vertices of this half
    int closed, budget;
    float last[4];  // its last vertex and magnitude
} Half;

inline real dot3(const real* a, const real* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline real dist2(const real* a, const real* b) {
    const real d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    return dot3(d, d);
}
inline real segment_dist2(const real* p, const real* a, const real* b) {
    const real ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    const real l2 = dot3(ab, ab);
    const real t = l2 > 0 ? clamp_r(dot3(ap, ab) / l2, LIT(0.0), LIT(1.0)) : LIT(0.0);
    const real q[3] = {a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]};
    return dist2(p, q);
}
inline int inside(const real* p, const Field* F) {
    for (int x = 0; x < 3; ++x)
        if (!(p[x] >= F->lo[x] && p[x] <= F->hi[x])) return 0;
    return 1;
}

// Trilinear interpolation of the components, the point clamped onto the box (Sampler).
Sample sample_at(const Field* F, const real* p) {
    ulong base = 0;
    real w[3];
    ulong d[3];
    for (int a = 0; a < 3; ++a) {
        if (F->flat[a]) {
            w[a] = 0;
            d[a] = 0;
            continue;
        }
        const real top = (real)(F->dims[a] - 1);
        const real u = clamp_r((p[a] - F->lo[a]) * F->inv[a], LIT(0.0), top);
        const ulong i0 = (ulong)u, last = F->dims[a] - 2;
        const ulong i = MIN(i0, last);
        w[a] = u - (real)i;
        d[a] = F->stride[a];
        base += i * F->stride[a];
    }
    Sample s;
    s.dir[0] = s.dir[1] = s.dir[2] = 0;
    s.mag = 0;
    s.finite = 0;
    s.moves = 0;
    real v[3];
    for (int c = 0; c < 3; ++c) {
        __global const REAL* q = F->c[c] + base;
#define AT(o) ((real)q[o])
        const real x00 = AT(0) + w[2] * (AT(d[2]) - AT(0));
        const real x01 = AT(d[1]) + w[2] * (AT(d[1] + d[2]) - AT(d[1]));
        const real x10 = AT(d[0]) + w[2] * (AT(d[0] + d[2]) - AT(d[0]));
        const real x11 = AT(d[0] + d[1]) + w[2] * (AT(d[0] + d[1] + d[2]) - AT(d[0] + d[1]));
#undef AT
        const real y0 = x00 + w[1] * (x01 - x00), y1 = x10 + w[1] * (x11 - x10);
        v[c] = y0 + w[0] * (y1 - y0);
    }
    s.finite = isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
    if (!s.finite) return s;
    s.mag = sqrt(dot3(v, v));
    for (int a = 0; a < 3; ++a)
        if (F->flat[a]) v[a] = 0;
    const real n = sqrt(dot3(v, v));
    s.moves = n > 0;
    if (s.moves)
        for (int a = 0; a < 3; ++a) s.dir[a] = v[a] / n;
    return s;
}

inline void dir_of(const Sample* s, real sign, real* out) {
    for (int x = 0; x < 3; ++x) out[x] = sign * s->dir[x];
}

inline void push(Half* out, __global float4* slot, ulong first, ulong cap, float x, float y, float z, float m) {
    const ulong at = first + out->count;
    if (at < cap) slot[at] = (float4)(x, y, z, m);
    ++out->count;
    out->last[0] = x;
    out->last[1] = y;
    out->last[2] = z;
    out->last[3] = m;
}

// trace_half: from `seed` (field s0) along sign * F within the budgets; `other` (when has_other):
// the forward end (x, y, z, |F|) a backward half may close onto.
void trace_half(const Field* F, const Consts* K, const real* seed, const Sample* s0, const real sign,
                const real max_length, const ulong max_steps, const int has_other, const real* other,
                __global float4* slot, const ulong first, const ulong cap, Half* out) {
    const real hmin = K->hmin, hmax = K->hmax;
    real h = K->h0;
    real y[3] = {seed[0], seed[1], seed[2]};
    real f0[3];
    dir_of(s0, sign, f0);
    real away2 = 0;
    const real end = max_length * (LIT(1.0) - LIT(1e-12));
    const real hmin_slack = hmin * (LIT(1.0) + LIT(1e-9));
    real kk[7][3];
    while (out->steps < max_steps && out->length < end) {
        const real rest = max_length - out->length;
        const real hh = MIN(h, rest);
        real yn[3] = {0, 0, 0};
        Sample sn;
        real err = 0;
        for (int x = 0; x < 3; ++x) kk[0][x] = f0[x];
        if (K->adaptive) {
            int bad = 0;
            for (int st = 1; st < 7 && !bad; ++st) {
                real p[3] = {y[0], y[1], y[2]};
                for (int j = 0; j < st; ++j) {
                    const real c = hh * kA[st][j];
                    for (int x = 0; x < 3; ++x) p[x] = p[x] + c * kk[j][x];
                }
                const Sample s = sample_at(F, p);
                bad = !s.finite;
                dir_of(&s, sign, kk[st]);
                if (st == 6) {
                    for (int x = 0; x < 3; ++x) yn[x] = p[x];
                    sn = s;
                }
            }
            if (bad) {  // a stage sampled a cell with a NaN/Inf corner: home in on it, then stop
                if (hh > hmin_slack) {
                    const real q = LIT(0.25) * hh;
                    h = MAX(hmin, q);
                    continue;
                }
                return;
            }
            real e[3] = {0, 0, 0};
            for (int j = 0; j < 7; ++j) {
                const real c = hh * kE[j];
                for (int x = 0; x < 3; ++x) e[x] = e[x] + c * kk[j][x];
            }
            err = sqrt(dot3(e, e));
            if (err > K->tolerance * hh && hh > hmin_slack) {
                const real g = LIT(0.9) * sqrt(sqrt(K->tolerance * hh / err));
                const real q = hh * MAX(LIT(0.2), g);
                h = MAX(hmin, q);
                continue;  // rejected
            }
        } else {
            real p[3];
            for (int x = 0; x < 3; ++x) p[x] = y[x] + (LIT(0.5) * hh) * kk[0][x];
            const Sample s1 = sample_at(F, p);
            dir_of(&s1, sign, kk[1]);
            for (int x = 0; x < 3; ++x) p[x] = y[x] + (LIT(0.5) * hh) * kk[1][x];
            const Sample s2 = sample_at(F, p);
            dir_of(&s2, sign, kk[2]);
            for (int x = 0; x < 3; ++x) p[x] = y[x] + hh * kk[2][x];
            const Sample s3 = sample_at(F, p);
            dir_of(&s3, sign, kk[3]);
            if (!s1.finite || !s2.finite || !s3.finite) return;
            for (int x = 0; x < 3; ++x) yn[x] = y[x];
            for (int j = 0; j < 4; ++j) {
                const real c = hh * (j == 0 || j == 3 ? LIT(1.0) : LIT(2.0)) / 6;
                for (int x = 0; x < 3; ++x) yn[x] = yn[x] + c * kk[j][x];
            }
            sn = sample_at(F, yn);
            if (!sn.finite) return;
        }
        const int leaves = !inside(yn, F);
        real step = hh;
        if (leaves) {  // clip_to_box: where y -> yn leaves, snapped onto the face
            real t = 1;
            for (int x = 0; x < 3; ++x) {
                if (yn[x] > F->hi[x] && yn[x] != y[x]) {
                    const real u = (F->hi[x] - y[x]) / (yn[x] - y[x]);
                    t = MIN(t, u);
                }
                if (yn[x] < F->lo[x] && yn[x] != y[x]) {
                    const real u = (F->lo[x] - y[x]) / (yn[x] - y[x]);
                    t = MIN(t, u);
                }
            }
            t = clamp_r(t, LIT(0.0), LIT(1.0));
            real c[3];
            for (int x = 0; x < 3; ++x) c[x] = clamp_r(y[x] + t * (yn[x] - y[x]), F->lo[x], F->hi[x]);
            step = sqrt(dist2(c, y));
            sn = sample_at(F, c);
            for (int x = 0; x < 3; ++x) yn[x] = c[x];
            if (!sn.finite || step <= LIT(1e-9) * K->cell) return;
        }
        if (K->close2 > 0 && away2 > K->away2) {
            const int home = segment_dist2(seed, y, yn) <= K->close2;
            if (home || (has_other && segment_dist2(other, y, yn) <= K->close2)) {
                const real* p = home ? seed : other;
                const float m = home ? (float)s0->mag : (float)other[3];
                out->length += sqrt(dist2(p, y));
                push(out, slot, first, cap, (float)p[0], (float)p[1], (float)p[2], m);
                out->closed = 1;
                ++out->steps;
                return;
            }
        }
        if (sn.mag < K->min_magnitude) {  // the weak-field point is not kept
            if (K->adaptive && hh > hmin_slack) {
                const real q = LIT(0.25) * hh;
                h = MAX(hmin, q);  // home in on where |F| falls below the threshold
                continue;
            }
            return;
        }
        push(out, slot, first, cap, (float)yn[0], (float)yn[1], (float)yn[2], (float)sn.mag);
        out->length += step;
        ++out->steps;
        const real d2 = dist2(seed, yn);
        away2 = MAX(away2, d2);
        real fn[3];
        dir_of(&sn, sign, fn);
        // Stop: left the box, the in-box field vanished, or it turned back (a sink, source or null).
        if (leaves || !sn.moves || dot3(fn, f0) < 0) return;
        for (int x = 0; x < 3; ++x) {
            y[x] = yn[x];
            f0[x] = fn[x];
        }
        if (K->adaptive) {
            const real grow = err > 0 ? LIT(0.9) * sqrt(sqrt(K->tolerance * hh / err)) : LIT(5.0);
            const real q = hh * clamp_r(grow, LIT(0.2), LIT(5.0));
            h = clamp_r(q, hmin, hmax);
        }
    }
    out->budget = 1;
}

// One line per work-item. rp: lo[3] hi[3] inv[3] cell min_magnitude close2 away2 hmin hmax h0
// tolerance max_length; ip: dims[3] stride[3] flat[3] adaptive forward backward max_steps.
// Out: counts (forward, backward vertices; 0, 0: no line), closed, |F| at the seed.
__kernel void field_lines(__global const REAL* fx, __global const REAL* fy, __global const REAL* fz,
                          __global const real* rp, __global const ulong* ip, __global const real* seeds,
                          __global const ulong* slot_start, __global const uint* slot_cap, __global float4* slots,
                          __global uint* counts, __global int* closed, __global float* seed_mag, uint n) {
    const uint id = get_global_id(0);
    if (id >= n) return;
    Field F;
    F.c[0] = fx;
    F.c[1] = fy;
    F.c[2] = fz;
    for (int a = 0; a < 3; ++a) {
        F.lo[a] = rp[a];
        F.hi[a] = rp[3 + a];
        F.inv[a] = rp[6 + a];
        F.dims[a] = ip[a];
        F.stride[a] = ip[3 + a];
        F.flat[a] = ip[6 + a] != 0;
    }
    Consts K;
    K.cell = rp[9];
    K.min_magnitude = rp[10];
    K.close2 = rp[11];
    K.away2 = rp[12];
    K.hmin = rp[13];
    K.hmax = rp[14];
    K.h0 = rp[15];
    K.tolerance = rp[16];
    K.max_length = rp[17];
    K.adaptive = ip[9] != 0;
    K.forward = ip[10] != 0;
    K.backward = ip[11] != 0;
    K.max_steps = ip[12];
    counts[2 * id] = 0;
    counts[2 * id + 1] = 0;
    closed[id] = 0;
    seed_mag[id] = 0;
    const real seed[3] = {seeds[3 * id], seeds[3 * id + 1], seeds[3 * id + 2]};
    if (!inside(seed, &F)) return;
    const Sample s0 = sample_at(&F, seed);
    if (!s0.finite || !s0.moves || s0.mag < K.min_magnitude) return;
    seed_mag[id] = (float)s0.mag;
    const int both = K.forward && K.backward;
    const ulong fsteps = both ? (K.max_steps + 1) / 2 : K.max_steps;
    const real flen = both ? LIT(0.5) * K.max_length : K.max_length;
    __global float4* slot = slots + slot_start[id];
    const ulong cap = slot_cap[id];
    Half fwd, bwd;
    fwd.length = bwd.length = 0;
    fwd.steps = bwd.steps = 0;
    fwd.count = bwd.count = 0;
    fwd.closed = bwd.closed = 0;
    fwd.budget = bwd.budget = 0;
    const real none[4] = {0, 0, 0, 0};
    if (K.forward) trace_half(&F, &K, seed, &s0, LIT(1.0), flen, fsteps, 0, none, slot, 0, cap, &fwd);
    if (K.backward && !fwd.closed) {
        // A loop longer than the forward half's budget closes where the backward half meets its end.
        const int open_loop = fwd.budget && fwd.count > 0;
        real end[4] = {0, 0, 0, 0};
        if (open_loop)
            for (int x = 0; x < 4; ++x) end[x] = (real)fwd.last[x];
        trace_half(&F, &K, seed, &s0, LIT(-1.0), K.max_length - fwd.length, K.max_steps - fwd.steps, open_loop, end,
                   slot, fwd.count, cap, &bwd);
    }
    counts[2 * id] = (uint)fwd.count;
    counts[2 * id + 1] = (uint)bwd.count;
    closed[id] = fwd.closed || bwd.closed;
}

// The vertices of the lines that fitted their slots, end to end: `count[i]` from slots[from[i]]
// to out[to[i]].
__kernel void compact_lines(__global const float4* slots, __global const ulong* from, __global const ulong* to,
                            __global const uint* count, __global float4* out, uint n) {
    const uint id = get_global_id(0);
    if (id >= n) return;
    for (uint k = 0; k < count[id]; ++k) out[to[id] + k] = slots[from[id] + k];
}

// Largest finite |F| of the samples [id * per, (id + 1) * per) (field_line_max_magnitude).
__kernel void max_magnitude(__global const REAL* x, __global const REAL* y, __global const REAL* z, ulong n,
                            ulong per, __global real* out, uint items) {
    const uint id = get_global_id(0);
    if (id >= items) return;
    real m = 0;
    const ulong b = (ulong)id * per, e = MIN(n, b + per);
    for (ulong i = b; i < e; ++i) {
        const real a = x[i], c = y[i], d = z[i];
        const real v = sqrt(a * a + c * c + d * d);
        if (isfinite(v)) m = MAX(m, v);
    }
    out[id] = m;
}
)CLC";

namespace {

using opencl::Buffer;
using opencl::Device;
using opencl::DeviceArray;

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
    const char* force = std::getenv("PLASMAFLOW_FIELDLINES_FLOAT_KERNEL");
    return d.info().fp64 && !(force && *force && std::string(force) != "0");
}

cl_program field_lines_program(Device& d, Precision p, bool dbl) {
    return d.program("field_lines", kFieldLinesSource, d.real_options(p) + (dbl ? " -DFL_DOUBLE=1" : ""));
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
        opencl::Kernel k(d_, program_, "field_lines");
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
        opencl::Kernel k(d_, program_, "compact_lines");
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
                                      const FieldLinePhases& ph, FieldLineStats* stats) {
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
    opencl::Kernel k(d, field_lines_program(d, c[0].precision, dbl), "max_magnitude");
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

}  // namespace kernels

namespace {

// Positions of `p` (at most `limit`, every k-th); points within a rounding slack of the box
// (half a spacing on one-sample axes) are moved onto it, the others counted in `outside` and
// kept (they give no line), so that the line's "seed" is the point's index among those used.
std::vector<Vec3> seeds_from_points(const Particles& p, const Grid3& g, std::size_t limit, std::size_t& outside) {
    Vec3 lo, hi;
    kernels::field_line_box(g, lo, hi);
    const std::size_t n = p.count(), stride = std::max<std::size_t>(1, (n + limit - 1) / limit);
    std::vector<Vec3> out;
    outside = 0;
    for (std::size_t i = 0; i < n && out.size() < limit; i += stride) {
        Vec3 x{p.position[0][i], p.position[1][i], p.position[2][i]};
        bool in = true;
        for (std::size_t a = 0; a < 3; ++a) {
            const double slack = g.dims[a] < 2 ? 0.5 * g.spacing[a] : 1e-9 * g.spacing[a];
            in = in && x[a] >= lo[a] - slack && x[a] <= hi[a] + slack;
        }
        if (in)
            for (std::size_t a = 0; a < 3; ++a) x[a] = std::clamp(x[a], lo[a], hi[a]);
        else
            ++outside;
        out.push_back(x);
    }
    return out;
}

void compute(ComputeContext& ctx) {
    auto device = opencl::choose_backend(ctx);
    const std::string& seeding = ctx.string(kSeeding);
    // The CPU, and random seeding (|F| per voxel), read the samples on the host; lattice and
    // point seeding on a device use them where they are (a field computed there is not copied).
    auto field = !device || seeding == kRandom ? ctx.input<VectorField3D>(kField)
                                               : ctx.device_input<VectorField3D>(kField);
    const Grid3& g = field->grid();
    const auto count = static_cast<std::size_t>(ctx.integer(kSeedCount));
    kernels::FieldLineOptions opt;
    const std::string& direction = ctx.string(kDirection);
    opt.forward = direction != kBackward;
    opt.backward = direction != kForward;
    opt.integrator = ctx.string(kIntegrator) == kRK4 ? kernels::FieldLineIntegrator::RK4
                                                     : kernels::FieldLineIntegrator::RK45;
    opt.tolerance = ctx.number(kTolerance);
    opt.min_step = ctx.number(kMinStep);
    opt.max_step = ctx.number(kMaxStep);
    opt.step = ctx.number(kStep);
    opt.max_length = ctx.number(kMaxLength);
    opt.max_steps = static_cast<std::size_t>(ctx.integer(kMaxSteps));
    opt.closure_distance = ctx.number(kClosureDistance);
    if (opt.min_step > opt.max_step)
        throw ctx.error(ErrorCode::BadParameter, kMinStep,
                        "min_step " + plain_to_string(opt.min_step) + " exceeds max_step " +
                            plain_to_string(opt.max_step));
    ctx.progress(0.0);

    std::vector<Vec3> seeds;
    if (seeding == kPoints) {
        auto points = ctx.optional_input<Particles>(kSeeds);
        if (!points) throw ctx.error(ErrorCode::BadInput, kSeeds, "seeding = points needs the seeds input connected");
        std::size_t outside = 0;
        seeds = seeds_from_points(*points, g, count, outside);
        if (outside > 0)
            ctx.warn(std::to_string(outside) + " seed points lie outside the field's box and give no line");
    } else if (seeding == kRandom) {
        seeds = kernels::field_line_random_seeds(*field, count, static_cast<std::uint64_t>(ctx.integer(kSeed)));
    } else {
        seeds = kernels::field_line_lattice_seeds(g, count);
    }
    ctx.progress(0.05);
    // On a device: the components there (copied when the field is on the host only).
    std::array<opencl::DeviceArray, 3> comps;
    if (device)
        opencl::run_on_device(ctx, [&] {
            device->require(field->precision(), "the field's precision");
            for (int c = 0; c < 3; ++c) comps[static_cast<std::size_t>(c)] = opencl::on_device(*device, *field, c, ctx);
        });
    const double min_magnitude = ctx.number(kMinMagnitude);
    const double max_f = device && field->host_pending() ? opencl::run_on_device(ctx, [&] {
        return kernels::field_line_max_magnitude_on_device(*device, comps, field->size());
    })
                                                         : kernels::field_line_max_magnitude(*field);
    opt.min_magnitude = min_magnitude > 0 ? min_magnitude : ctx.number(kMinRelative) * max_f;
    ctx.progress(0.1);

    const kernels::FieldLinePhases ph{[&](double f) { ctx.progress(0.1 + 0.9 * f); }, [&] { return ctx.cancelled(); }};
    kernels::FieldLineStats stats;
    auto lines = std::make_shared<Polylines>(
        device ? opencl::run_on_device(ctx, [&] {
            return kernels::trace_field_lines_on_device(*device, comps, g, seeds, opt, ph, &stats);
        })
               : kernels::trace_field_lines(*field, seeds, opt, ph, &stats));
    ctx.check_cancelled();
    if (stats.too_many > 0)
        throw ctx.error(ErrorCode::TooLarge, kMaxSteps,
                        std::to_string(stats.too_many) + " vertices exceed the 2^32 - 1 a Polylines can index",
                        {}, "lower seed_count or max_steps, or raise the steps (tolerance, max_step, step)");
    if (!(max_f > 0)) ctx.warn("the field is zero, NaN or Inf everywhere: no lines");
    ctx.set_output(kLineCount, static_cast<std::int64_t>(lines->line_count()));
    ctx.set_output(kVertexCount, static_cast<std::int64_t>(lines->vertices.size()));
    ctx.set_output(kLines, std::shared_ptr<const Polylines>(std::move(lines)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(FieldLines, pf::declare, pf::compute)
