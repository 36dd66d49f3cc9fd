// The same on an OpenCL device: squares summed in double where the device has it (then the
// float32 result equals the CPU's); otherwise, and outside double's safe range, hypot, which
// neither overflows nor underflows.
__kernel void magnitude(__global const REAL* x, __global const REAL* y, __global const REAL* z, __global REAL* out,
                        ulong n) {
    const ulong id = get_global_id(0);
    if (id >= n) return;
#ifdef HAVE_FP64
    const double a = x[id], b = y[id], c = z[id];
    const double s = a * a + b * b + c * c;
    out[id] = (REAL)((s > 0x1p-900 && s < 0x1p900) ? sqrt(s) : hypot(hypot(a, b), c));
#else
    out[id] = hypot(hypot(x[id], y[id]), z[id]);
#endif
}
