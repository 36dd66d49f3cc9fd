"""Shared fixtures: the CLI, and small input files made by it (the project's own test data)."""
import os
import subprocess

import numpy as np
import pytest

SOURCE = os.environ.get("PLASMAFLOW_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PLASMAFLOW_CLI_EXE", os.path.join(SOURCE, "build", "cli", "plasmaflow"))


def graph(name):
    return os.path.join(SOURCE, "graphs", name)


def cli(*args, cwd=None):
    """Runs the plasmaflow CLI; returns its stdout, failing the test with its stderr."""
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.fixture(scope="session")
def density_file(tmp_path_factory):
    """The built-in wakefield's charge density at 24 x 32 x 32, written by the CLI (/rho)."""
    out = tmp_path_factory.mktemp("rho")
    cli("run", graph("wakefield.json"), "--set", "wake.dims=[24,32,32]", "--output", "write", "--out", out)
    return out / "wakefield.h5"


def smooth_field(n=(20, 24, 28), dtype=np.float64):
    """A smooth density-like field, a Gaussian blob, on a 0.1 um grid."""
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, k) for k in n], indexing="ij")
    return np.exp(-(x * x + 2 * y * y + 3 * z * z) * 4).astype(dtype) * -1e6
