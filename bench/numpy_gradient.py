#!/usr/bin/env python3
"""Reference for bench_gradient: numpy.gradient of a float32 array, best of 3, seconds on stdout.

Usage: numpy_gradient.py [nx ny nz]   (default 241 401 401, the paper's full grid)
The field is smooth (like a potential); the spacing is 1e-7 m on every axis. numpy computes in
float32 for float32 input, central differences inside and edge_order=1 (its default) at the edges.
numpy.gradient runs on one thread.
"""
import sys
import time

import numpy as np


def main():
    shape = tuple(int(a) for a in sys.argv[1:4]) if len(sys.argv) >= 4 else (241, 401, 401)
    i, j, k = np.ogrid[0:shape[0], 0:shape[1], 0:shape[2]]
    f = (np.sin(0.05 * i) * np.cos(0.03 * j) + 1e-3 * (k - shape[2] / 2.0) ** 2).astype(np.float32)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        g = np.gradient(f, 1e-7, 1e-7, 1e-7)
        best = min(best, time.perf_counter() - t0)
        del g
    print(f"{best:.6f}")


if __name__ == "__main__":
    main()
