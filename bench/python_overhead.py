"""What the Python module costs (same run, this machine):
  1. the efield graph (read -> potential -> gradient -> write) on a 64^3 density: a Python
     Graph.run (a fresh graph each time, so nothing comes from the cache) against the CLI running
     the same graph file on the same input, as a new process, median of 5;
  2. handing a 241 x 401 x 401 float32 field (155 MB) from the engine to numpy and back.
Run: PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import plasmaflow as pf

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CLI = os.environ.get("PLASMAFLOW_CLI_EXE", os.path.join(ROOT, "build", "cli", "plasmaflow"))
EFIELD = os.path.join(ROOT, "graphs", "efield.json")


def median(f, n=5):
    f()
    return statistics.median(f() for _ in range(n))


def main():
    tmp = tempfile.mkdtemp(prefix="pf_bench_py_")
    subprocess.run([CLI, "run", os.path.join(ROOT, "graphs", "wakefield.json"), "--set", "wake.dims=[64,64,64]",
                    "--output", "write", "--out", tmp], check=True, capture_output=True)
    rho = os.path.join(tmp, "wakefield.h5")

    def cli():
        t0 = time.perf_counter()
        r = subprocess.run([CLI, "run", EFIELD, "--set", f"read.file={rho}", "--set", "read.dataset=/rho",
                            "--threads", "2", "--out", os.path.join(tmp, "cli")], check=True, capture_output=True,
                           text=True)
        wall = time.perf_counter() - t0
        cli.engine = float(re.search(r"done in ([0-9.]+) s", r.stdout).group(1))
        return wall

    def python():
        g = pf.load(EFIELD)
        g.set("read.file", rho)
        g.set("read.dataset", "/rho")
        t0 = time.perf_counter()
        r = g.run(threads=2, out_dir=os.path.join(tmp, "py"), progress=False)
        wall = time.perf_counter() - t0
        python.engine = r.wall_seconds
        return wall

    t_cli, t_py = median(cli), median(python)
    print("| efield graph, 64^3, 2 threads (median of 5) | wall (s) | executor (s) | ratio |")
    print("|---|---|---|---|")
    print(f"| CLI, new process (reference) | {t_cli:.3f} | {cli.engine:.3f} | 1.00 |")
    print(f"| Python Graph.run | {t_py:.3f} | {python.engine:.3f} | {t_py / t_cli:.2f} |")
    print(f"\nPython call overhead beyond the executor: {1e3 * (t_py - python.engine):.2f} ms")

    g = pf.Graph()
    g.add("SyntheticWakefield", "wake", {})
    r = g.run(progress=False)
    t0 = time.perf_counter()
    field = r["wake.rho"]
    to_numpy = time.perf_counter() - t0
    assert field.nbytes == 241 * 401 * 401 * 4
    t0 = time.perf_counter()
    ptr = pf._engine.engine_data_pointer(pf.Field(np.asarray(field), spacing=field.spacing))
    to_engine = time.perf_counter() - t0
    assert ptr == field.ctypes.data, "the engine got a copy"
    t0 = time.perf_counter()
    np.array(field)
    copy = time.perf_counter() - t0
    print(f"\n| 241 x 401 x 401 float32 ({field.nbytes / 1e6:.0f} MB) | time |")
    print("|---|---|")
    print(f"| engine -> numpy view (Result['wake.rho']) | {1e6 * to_numpy:.1f} us |")
    print(f"| numpy -> engine field, no copy (Field + conversion) | {1e6 * to_engine:.1f} us |")
    print(f"| for scale: one numpy copy of it (np.array) | {1e3 * copy:.1f} ms |")


if __name__ == "__main__":
    sys.exit(main())
