#!/usr/bin/python3
"""Reference for bench_potential: the free-space (Hockney) potential of a Gaussian charge with
scipy.fft, written the straightforward way (rfftn/irfftn, workers=2, padded to next_fast_len of
2N-1 per axis). Used only by the benchmark. Prints one JSON line:
  {"seconds": convolution, "kernel_seconds": kernel transform, "peak_mb": ..., "max_rel_error": ...}
Usage: scipy_hockney.py NX NY NZ HX HY HZ
"""
import json
import resource
import sys
import time

import numpy as np
import scipy.fft as sfft
from scipy.special import erf

K = 8.9875517873681764e9  # 1 / (4 pi eps0), V m / C


def main():
    nx, ny, nz = (int(v) for v in sys.argv[1:4])
    h = np.array([float(v) for v in sys.argv[4:7]])
    dims = np.array([nx, ny, nz])
    sigma = 0.08 * float(np.min(dims * h))
    centre = 0.5 * (dims - 1) * h
    axes = [np.arange(n) * h[a] - centre[a] for a, n in enumerate(dims)]
    x, y, z = np.meshgrid(*axes, indexing="ij", sparse=True)
    r2 = (x * x + y * y + z * z).astype(np.float32)
    q = 1e-12
    rho = (q / ((2 * np.pi) ** 1.5 * sigma**3) * np.exp(-r2 / (2 * sigma * sigma))).astype(np.float32)

    shape = [sfft.next_fast_len(2 * n - 1, real=True) for n in dims]
    # Kernel on the doubled grid: distances with wrap-around (index i and shape - i are +-i cells).
    t0 = time.perf_counter()
    g_axes = []
    for a, n in enumerate(shape):
        i = np.arange(n)
        i = np.where(i < n // 2 + 1, i, i - n)
        g_axes.append((i * h[a]).astype(np.float32))
    gx, gy, gz = np.meshgrid(*g_axes, indexing="ij", sparse=True)
    dist = np.sqrt(gx * gx + gy * gy + gz * gz)
    dist[0, 0, 0] = 1.0
    green = (K / dist).astype(np.float32)
    green[0, 0, 0] = K * 2.38 / float(np.cbrt(h.prod()))  # cell-average of 1/r for a cube, approx.
    green_hat = sfft.rfftn(green, workers=2)
    del green, dist
    kernel_seconds = time.perf_counter() - t0

    t0 = time.perf_counter()
    rho_hat = sfft.rfftn(rho, s=shape, workers=2)
    rho_hat *= green_hat
    v = sfft.irfftn(rho_hat, s=shape, workers=2)[:nx, :ny, :nz] * float(h.prod())
    seconds = time.perf_counter() - t0

    r = np.sqrt(r2.astype(np.float64))
    r[r == 0] = 1e-300
    exact = K * q * erf(r / (np.sqrt(2) * sigma)) / r
    exact[r < 1e-200] = K * q * np.sqrt(2 / np.pi) / sigma
    err = float(np.max(np.abs(v - exact)) / np.max(np.abs(exact)))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"seconds": seconds, "kernel_seconds": kernel_seconds, "peak_mb": peak_mb,
                      "max_rel_error": err, "padded": shape}))


if __name__ == "__main__":
    main()
