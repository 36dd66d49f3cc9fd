// For nz == 1: set the imaginary slot of each of `count` interleaved complex values to 0.
#ifdef PF_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real_t;
#else
typedef float real_t;
#endif
__kernel void pf_zero_imag(__global real_t* data, ulong count) {
    ulong i = get_global_id(0);
    if (i < count) data[2 * i + 1] = (real_t)0;
}
