// The OpenCL C of the device backend: trace_field_lines (kernels/field_lines/field_lines.cpp) step for
// step, one work-item per seed. The same operations in the same order, contraction to FMA off,
// std::min / max / clamp written as their comparisons, so in double (FL_DOUBLE: the device has
// it) the lines equal the CPU's; without double (FL_DOUBLE undefined) the same in float.
// REAL is the samples' type. Each work-item writes its forward then its backward vertices (the
// seed not included) into its slot while they fit, and always their counts.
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
