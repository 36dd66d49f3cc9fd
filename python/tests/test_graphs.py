"""Graphs from Python: the same results as the CLI, the cache between runs, building graphs."""
import json
import subprocess
import sys

import numpy as np
import pytest

import plasmaflow as pf
from conftest import CLI, cli, graph


def read(file, dataset):
    return pf.compute("ReadHDF5", file=str(file), dataset=dataset)["field"]


def test_the_efield_graph_gives_exactly_the_clis_v_and_e(density_file, tmp_path):
    cli("run", graph("efield.json"), "--set", f"read.file={density_file}", "--set", "read.dataset=/rho",
        "--threads", "2", "--out", tmp_path / "cli")
    g = pf.load(graph("efield.json"))
    g.set("read.file", str(density_file))
    g.set("read.dataset", "/rho")
    r = g.run(threads=2, out_dir=tmp_path / "py", progress=False)
    V, E = r["potential.potential"], r["field.gradient"]
    assert isinstance(V, pf.Field) and isinstance(E, pf.VectorField)
    assert V.unit == "V" and E.unit == "V/m"
    cli_v = read(tmp_path / "cli" / "efield.h5", "/V")
    assert V.shape == cli_v.shape == (24, 32, 32)
    assert np.array_equal(V, cli_v)
    assert V.spacing == pytest.approx(cli_v.spacing) and V.origin == pytest.approx(cli_v.origin)
    # /E is (3, nx, ny, nz): the Python run's file (written from the E above) against the CLI's,
    # dataset by dataset, with the comparison `plasmaflow reproduce` uses.
    agreement, detail = pf.compare_files(tmp_path / "cli" / "efield.h5", tmp_path / "py" / "efield.h5")
    assert agreement == "identical", detail
    assert np.array_equal(read(tmp_path / "py" / "efield.h5", "/V"), V)


def test_a_changed_parameter_reruns_only_its_dependants(density_file, tmp_path):
    g = pf.load(graph("efield.json"))
    g.set("read.file", str(density_file))
    g.set("read.dataset", "/rho")
    first = g.run(outputs=["field"], progress=False)
    assert {n["id"]: n["status"] for n in first.nodes} == {"read": "computed", "potential": "computed",
                                                          "field": "computed"}
    g.set("field.order", "4")
    second = g.run(outputs=["field"], progress=False)
    assert {n["id"]: n["status"] for n in second.nodes} == {"read": "cached", "potential": "cached",
                                                           "field": "computed"}
    report = json.loads(second.report())
    assert [n["from_cache"] for n in report["nodes"]] == [True, True, False]
    assert not np.array_equal(first["field.gradient"].x, second["field.gradient"].x)


def test_building_a_graph_in_python(tmp_path):
    g = pf.Graph()
    g.add("SyntheticWakefield", "wake", {"dims": [16, 20, 20]})
    g.add("FieldStatistics", "stats", {"bins": 32})
    g.add("WriteHDF5", "write", {"file": "stats.h5"})
    g.connect("wake.rho", "stats.field")
    g.connect("stats.histogram", "write.histogram")
    assert g.validate() == []
    # Refusals name the reason, and leave the graph as it was.
    with pytest.raises(pf.Error, match="stats.field"):
        g.connect("wake.electrons", "stats.field")
    with pytest.raises(pf.Error):
        g.connect("stats.histogram", "stats.field")  # a histogram is no field (and a cycle)
    with pytest.raises(pf.Error) as e:
        g.set("stats.bins", -3)
    assert e.value.node == "stats" and e.value.key == "bins"
    with pytest.raises(pf.Error, match="no parameter 'binz'"):
        g.set("stats.binz", 3)
    with pytest.raises(pf.Error, match="unknown node type"):
        g.add("NoSuchNode", "x", {})
    r = g.run(out_dir=tmp_path, progress=False)
    h = r["stats.histogram"]
    assert isinstance(h, pf.Histogram) and len(h.counts) == 32 and h.counts.sum() + h.below + h.above == 16 * 20 * 20
    assert (tmp_path / "stats.h5").exists()
    # save -> load gives the same graph.
    g.save(tmp_path / "g.json")
    assert pf.load(tmp_path / "g.json").to_json() == g.to_json()
    assert g.get("stats.bins") == 32


def test_a_renamed_key_still_works_with_a_warning():
    g = pf.Graph()
    with pytest.warns(UserWarning, match="'annotate' is now 'overlays'"):
        g.add("Slice", "s", {"annotate": False})
    assert g.get("s.overlays") is False
    with pytest.warns(UserWarning, match="'colormap' is now 'colour_map'"):
        g.set("s.colormap", "grey")
    assert g.get("s.colour_map") == "grey"
    assert [p for p in g.validate() if "annotate" in str(p) or "colormap" in str(p)] == []


def test_validate_returns_the_clis_problems_with_json_pointers(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "plasmaflow-graph", "version": 1,
                               "nodes": [{"id": "w", "type": "SyntheticWakefield"},
                                         {"id": "s", "type": "FieldStatistics", "params": {"bins": 2.5}}],
                               "links": []}))
    problems = pf.load(bad).validate()
    assert [(p.node, p.key, p.pointer) for p in problems] == [("s", "bins", "/nodes/1/params/bins"),
                                                              ("s", "field", "/nodes/1")]
    assert "expected integer" in problems[0].message
    # The same problems as the CLI's validate prints.
    r = subprocess.run([CLI, "validate", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2
    for p in problems:
        assert p.message in r.stderr and p.pointer in r.stderr
    g = pf.Graph()
    g.add("FieldStatistics", "s", {})
    problems = g.validate()
    assert len(problems) == 1
    p = problems[0]
    assert p.node == "s" and p.key == "field" and "input" in p.message
    assert str(p).startswith("node 's'")


def test_outputs_of_every_kind(tmp_path):
    g = pf.load(graph("wakefield.json"))
    g.set("wake.dims", [24, 32, 32])
    g.set("render.width", 64)
    g.set("render.height", 48)
    g.set("render.method", "raycast")
    r = g.run(outputs=["iso", "render", "stats", "lines", "wake"], progress=False)
    mesh = r["iso.mesh"]
    assert isinstance(mesh, pf.Mesh) and mesh.vertices.shape[1] == 3 and mesh.triangles.dtype == np.uint32
    assert mesh.triangles.max() < len(mesh.vertices)
    img = r["render.image"]
    assert isinstance(img, pf.Image) and img.shape == (48, 64, 4) and img.dtype == np.uint8
    assert img._repr_png_().startswith(b"\x89PNG")
    lines = r["lines.lines"]
    assert isinstance(lines, pf.Lines) and len(lines) > 0 and lines.offsets[-1] == len(lines.vertices)
    electrons = r["wake.electrons"]
    assert isinstance(electrons, pf.Particles) and {"x", "y", "z", "px", "weight"} <= set(electrons)
    assert electrons.units["x"] == "m" and electrons.species
    assert isinstance(r["stats.mean"], float)
    assert isinstance(r["wake.bunch_particles"], int)
    with pytest.raises(KeyError, match="no output 'nope'"):
        r["stats.nope"]
    with pytest.raises(KeyError, match="did not run"):
        r["write.file"]


def test_a_failing_node_raises_with_node_parameter_and_file(tmp_path):
    g = pf.load(graph("efield.json"))
    g.set("read.file", str(tmp_path / "missing.h5"))
    with pytest.raises(pf.Error) as e:
        g.run(progress=False)
    assert e.value.node == "read"
    assert "missing.h5" in e.value.file
    assert {n["id"]: n["status"] for n in e.value.result.nodes}["potential"] == "skipped"


def test_ctrl_c_cancels_a_run_and_raises_keyboard_interrupt(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(
        "import sys, time, numpy as np, plasmaflow as pf\n"
        "rho = pf.Field(np.ones((48, 48, 48)), spacing=(1e-7,) * 3, unit='C/m^3')\n"
        "print('started', flush=True)\n"
        "t0 = time.monotonic()\n"
        "try:\n"
        "    pf.compute('PotentialFromDensity', density=rho, method='direct')\n"
        "except KeyboardInterrupt:\n"
        "    print(f'interrupted after {time.monotonic() - t0:.1f} s', flush=True)\n"
        "    sys.exit(7)\n")
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    import signal
    import time
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 7, out
    assert "interrupted after" in out


def test_the_readmes_example_runs(density_file, tmp_path, monkeypatch):
    import os
    import re
    readme = open(os.path.join(os.path.dirname(graph("x")), "..", "README.md")).read()
    section = readme[readme.index("## Python and Jupyter"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    rho = pf.compute("ReadHDF5", file=str(density_file), dataset="/rho")["field"]
    np.save(tmp_path / "rho.npy", np.asarray(rho))
    monkeypatch.chdir(tmp_path)
    code = code.replace('"graphs/efield.json"', repr(graph("efield.json"))).replace('"rho.h5"', repr(str(density_file)))
    out = {}
    exec(compile(code, "README.md", "exec"), out)
    assert isinstance(out["E"], pf.VectorField) and out["E"].shape == (24, 32, 32)
    assert len(out["mesh"].triangles) > 0
    assert out["V"].shape == (24, 32, 32)


def test_writers_stay_inside_the_output_folder(tmp_path):
    g = pf.Graph()
    g.add("SyntheticWakefield", "wake", {"dims": [12, 12, 12]})
    g.add("WriteHDF5", "write", {"file": str(tmp_path / "elsewhere.h5")})
    g.connect("wake.rho", "write.field")
    with pytest.raises(pf.Error, match="outside the output folder"):
        g.run(out_dir=tmp_path / "out", progress=False)
    assert not (tmp_path / "elsewhere.h5").exists()
    g.set("write.file", "inside.h5")
    g.run(out_dir=tmp_path / "out", progress=False)
    assert (tmp_path / "out" / "inside.h5").exists()
