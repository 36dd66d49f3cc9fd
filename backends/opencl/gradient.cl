// The same stencils on an OpenCL device: one work-item per sample, the three derivatives from
// per-position stencil tables built on the host by gradient_axis (so both backends apply the same
// weights in the same order; sums in double where the device has it).
#ifdef HAVE_FP64
typedef double acc_t;
#else
typedef float acc_t;
#endif
// st: per position of every axis (x positions, then y, then z) 9 ints: count, a[4], b[4]; w: 4 weights.
inline REAL derivative(__global const REAL* f, long at, long stride, __global const int* st, __global const acc_t* w,
                       ulong pos) {
    __global const int* s = st + 9 * pos;
    acc_t acc = 0;
    for (int t = 0; t < s[0]; ++t)
        acc += w[4 * pos + t] * ((acc_t)f[at + s[1 + t] * stride] - (acc_t)f[at + s[5 + t] * stride]);
    return (REAL)acc;
}
__kernel void gradient(__global const REAL* f, __global REAL* gx, __global REAL* gy, __global REAL* gz,
                       __global const int* st, __global const acc_t* w, ulong nx, ulong ny, ulong nz) {
    const ulong id = get_global_id(0);
    if (id >= nx * ny * nz) return;
    const ulong k = id % nz, j = (id / nz) % ny, i = id / (ny * nz);
    const long at = (long)id;
    gx[id] = derivative(f, at, (long)(ny * nz), st, w, i);
    gy[id] = derivative(f, at, (long)nz, st, w, nx + j);
    gz[id] = derivative(f, at, 1, st, w, nx + ny + k);
}
