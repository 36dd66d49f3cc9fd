// OpenCL C 1.2. REAL is the storage and transform precision (float or double); acc_t is double
// where the device has it, for the Green's function and the multipliers.
#ifdef HAVE_FP64
typedef double acc_t;
#else
typedef float acc_t;
#endif

// Compact n0 x n1 x n2 samples into the padded m0 x m1 x pz layout at offset (0, 0, 0).
__kernel void pad_copy(__global REAL* dst, __global const REAL* src, ulong n0, ulong n1, ulong n2, ulong m1,
                       ulong pz) {
    const ulong id = get_global_id(0);
    if (id >= n0 * n1 * n2) return;
    const ulong k = id % n2, j = (id / n2) % n1, i = id / (n1 * n2);
    dst[(i * m1 + j) * pz + k] = src[id];
}

// Position p of an axis of the odd extension of n samples (m = 2(n + 1)): the source index and
// the sign, or sign 0 for the zero planes p = 0 and p = n + 1.
inline int odd_source(ulong p, ulong n, ulong* q) {
    if (p == 0 || p == n + 1) return 0;
    if (p <= n) { *q = p - 1; return 1; }
    *q = 2 * (n + 1) - p - 1;
    return -1;
}

__kernel void pad_odd(__global REAL* dst, __global const REAL* src, ulong n0, ulong n1, ulong n2, ulong pz) {
    const ulong m0 = 2 * (n0 + 1), m1 = 2 * (n1 + 1), m2 = 2 * (n2 + 1);
    const ulong id = get_global_id(0);
    if (id >= m0 * m1 * m2) return;
    const ulong k = id % m2, j = (id / m2) % m1, i = id / (m1 * m2);
    ulong a = 0, b = 0, c = 0;
    const int s = odd_source(i, n0, &a) * odd_source(j, n1, &b) * odd_source(k, n2, &c);
    dst[(i * m1 + j) * pz + k] = s == 0 ? (REAL)0 : (REAL)s * src[(a * n1 + b) * n2 + c];
}

// Complex half spectrum times a real spectrum (the Green's function's), count complex values.
__kernel void multiply_real(__global REAL* buf, __global const REAL* spec, ulong count) {
    const ulong id = get_global_id(0);
    if (id >= count) return;
    buf[2 * id] *= spec[id];
    buf[2 * id + 1] *= spec[id];
}

// a *= b, complex, count values.
__kernel void multiply_complex(__global REAL* a, __global const REAL* b, ulong count) {
    const ulong id = get_global_id(0);
    if (id >= count) return;
    const REAL ar = a[2 * id], ai = a[2 * id + 1], br = b[2 * id], bi = b[2 * id + 1];
    a[2 * id] = ar * br - ai * bi;
    a[2 * id + 1] = ar * bi + ai * br;
}

// Poisson multipliers c0 / (kx2[i] + ky2[j] + kz2[k]) on the m0 x m1 x hz half spectrum, the k^2
// tables scaled to O(1) on the host; a negative entry marks a mode that is zero (k = 0, or the
// Nyquist plane of an odd extension).
__kernel void multiply_modes(__global REAL* buf, __global const REAL* kx2, __global const REAL* ky2,
                             __global const REAL* kz2, ulong m0, ulong m1, ulong hz, REAL c0) {
    const ulong id = get_global_id(0);
    if (id >= m0 * m1 * hz) return;
    const ulong k = id % hz, j = (id / hz) % m1, i = id / (m1 * hz);
    const REAL x = kx2[i], y = ky2[j], z = kz2[k];
    const REAL k2 = x + y + z;
    const REAL f = (x < 0 || y < 0 || z < 0 || k2 == 0) ? (REAL)0 : c0 / k2;
    buf[2 * id] *= f;
    buf[2 * id + 1] *= f;
}

// Antiderivative of 1/r (d^3F/dxdydz = 1/r, F = 0 when any coordinate is 0, odd in each).
inline acc_t as_term(acc_t a, acc_t b, acc_t c) {
    const acc_t rho = hypot(a, b);
    return rho == 0 ? (acc_t)0 : a * b * asinh(c / rho);
}
inline acc_t at_term(acc_t a, acc_t b, acc_t c, acc_t r) {
    return a == 0 ? (acc_t)0 : (acc_t)0.5 * a * a * atan(b * c / (a * r));
}
inline acc_t antiderivative(acc_t x, acc_t y, acc_t z) {
    const acc_t r = sqrt(x * x + y * y + z * z);
    if (r == 0) return 0;
    return as_term(x, y, z) + as_term(y, z, x) + as_term(z, x, y) - at_term(x, y, z, r) - at_term(y, z, x, r) -
           at_term(z, x, y, r);
}

// The stored kernel L <1/r> on the padded m0 x m1 x m2 grid (layout pz), in units of L: the
// spacings h are h / L, `self` is L times the self cell's mean of 1/r. Point: 1/|d|; integrated:
// the exact mean of 1/r over the cell, its multipole form beyond 24 cells (as on the CPU).
__kernel void green_fill(__global REAL* dst, ulong m0, ulong m1, ulong m2, ulong pz, acc_t hx, acc_t hy, acc_t hz,
                         acc_t self, int integrated) {
    const ulong id = get_global_id(0);
    if (id >= m0 * m1 * m2) return;
    const ulong k = id % m2, j = (id / m2) % m1, i = id / (m1 * m2);
    const ulong a = min(i, m0 - i), b = min(j, m1 - j), c = min(k, m2 - k);
    acc_t v;
    const acc_t dx = (acc_t)a * hx, dy = (acc_t)b * hy, dz = (acc_t)c * hz;
    const acc_t r2 = dx * dx + dy * dy + dz * dz;
    if (a == 0 && b == 0 && c == 0) {
        v = self;
    } else if (!integrated) {
        v = 1 / sqrt(r2);
    } else if (r2 > (acc_t)(24.0 * 24.0)) {
        const acc_t r = sqrt(r2), r5 = r2 * r2 * r;
        const acc_t q = hx * hx * (3 * dx * dx - r2) + hy * hy * (3 * dy * dy - r2) + hz * hz * (3 * dz * dz - r2);
        v = 1 / r + q / (24 * r5);
    } else {
        const acc_t lo[3] = {dx - hx / 2, dy - hy / 2, dz - hz / 2};
        const acc_t hi[3] = {dx + hx / 2, dy + hy / 2, dz + hz / 2};
        acc_t sum = 0;
        for (int e = 0; e < 8; ++e) {
            const int uppers = (e & 1) + ((e >> 1) & 1) + ((e >> 2) & 1);
            const acc_t f = antiderivative(e & 1 ? hi[0] : lo[0], e & 2 ? hi[1] : lo[1], e & 4 ? hi[2] : lo[2]);
            sum += ((3 - uppers) % 2) ? -f : f;
        }
        v = sum / (hx * hy * hz);
    }
    dst[(i * m1 + j) * pz + k] = (REAL)v;
}

// The real parts of a half spectrum (count complex values).
__kernel void take_real(__global REAL* spec, __global const REAL* buf, ulong count) {
    const ulong id = get_global_id(0);
    if (id >= count) return;
    spec[id] = buf[2 * id];
}

// out(i, j, k) = buf(i + o0, j + o1, k + o2) * mant * 2^expo; a non-finite result sets *bad.
__kernel void extract(__global REAL* out, __global const REAL* buf, ulong n0, ulong n1, ulong n2, ulong m1, ulong pz,
                      ulong o0, ulong o1, ulong o2, acc_t mant, int expo, __global int* bad) {
    const ulong id = get_global_id(0);
    if (id >= n0 * n1 * n2) return;
    const ulong k = id % n2, j = (id / n2) % n1, i = id / (n1 * n2);
    const REAL r = (REAL)ldexp((acc_t)buf[((i + o0) * m1 + j + o1) * pz + k + o2] * mant, expo);
    if (!isfinite(r)) atomic_or(bad, 1);
    out[id] = r;
}
