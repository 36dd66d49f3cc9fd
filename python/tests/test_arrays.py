"""numpy in and out without copies; lifetimes; bad input; cancellation; declarations."""
import gc
import threading
import time
import warnings

import numpy as np
import pytest

import plasmaflow as pf
from conftest import smooth_field


def field(dtype=np.float64, n=(20, 24, 28)):
    return pf.Field(smooth_field(n, dtype), spacing=(1e-7, 2e-7, 1.5e-7), origin=(0, -1e-6, 2e-6),
                    unit="C/m^3", name="rho")


def test_a_numpy_field_enters_the_engine_without_a_copy():
    a = smooth_field(dtype=np.float32)
    f = pf.Field(a, spacing=(1e-7,) * 3)
    assert np.shares_memory(f, a)
    assert pf._engine.engine_data_pointer(f) == a.ctypes.data


def test_gradient_of_a_numpy_field_comes_back_as_views_of_the_engines_buffer():
    f = field()
    out = pf.compute("Gradient", field=f, order="2")
    E = out["gradient"]
    assert isinstance(E, pf.VectorField) and E.x.shape == f.shape and E.x.dtype == np.float64
    # A view, not a copy: read-only, with the engine's buffer (held by a capsule) as its base.
    for c in (E.x, E.y, E.z):
        assert not c.flags.writeable and not c.flags.owndata
        base = c
        while isinstance(base, np.ndarray):
            base = base.base
        assert type(base).__name__ == "PyCapsule"
    # Values: -grad of the field, a centred difference inside.
    expected = -np.array(np.gradient(np.asarray(f), 1e-7, 2e-7, 1.5e-7, edge_order=2))
    assert np.allclose(E.x[1:-1, 1:-1, 1:-1], expected[0][1:-1, 1:-1, 1:-1], rtol=1e-10, atol=1e-3)
    assert E.spacing == f.spacing and E.origin == f.origin and E.unit == "C/m^3/m"


def test_views_outlive_the_graph_and_its_results():
    g = pf.Graph()
    g.add("SyntheticWakefield", "wake", {"dims": [12, 16, 16]})
    r = g.run(progress=False)
    rho = r["wake.rho"]
    copy = np.array(rho)
    del r, g
    gc.collect()
    assert np.array_equal(rho, copy) and rho.name == "rho" and rho.unit == "C/m^3"


def test_inputs_of_the_wrong_kind_are_clear_errors():
    with pytest.raises(pf.DTypeError, match="node 'Gradient', 'field': wrong dtype int64"):
        pf.compute("Gradient", field=pf.Field(np.zeros((4, 4, 4), np.int64)))
    with pytest.raises(pf.Error, match="wrong rank"):
        pf.compute("Gradient", field=pf.Field(np.zeros((4, 4)), spacing=(1, 1, 1)))
    with pytest.raises(pf.DTypeError, match="plasmaflow.Field"):
        pf.compute("Gradient", field=np.zeros((4, 4, 4)))
    with pytest.raises(pf.Error, match="unknown node type 'Gradiant'"):
        pf.compute("Gradiant", field=field())
    with pytest.raises(pf.Error) as e:
        pf.compute("Gradient", field=field(), order="3")
    assert e.value.node == "Gradient" and e.value.key == "order"
    with pytest.raises(pf.Error, match="no input or parameter 'fields'"):
        pf.compute("Gradient", fields=field())
    with pytest.raises(pf.Error, match="input 'field' is required"):
        pf.compute("Gradient")
    with pytest.raises(pf.Error, match="spacing must be positive"):
        pf.compute("Gradient", field=pf.Field(np.zeros((4, 4, 4)), spacing=(0, 1, 1)))


def test_a_non_contiguous_array_is_copied_with_a_warning():
    base = smooth_field((40, 24, 28))
    strided = pf.Field(base[::2], spacing=(1e-7,) * 3)
    with pytest.warns(pf.CopyWarning, match="not a C-contiguous"):
        a = pf.compute("Gradient", field=strided)["gradient"]
    b = pf.compute("Gradient", field=pf.Field(np.ascontiguousarray(base[::2]), spacing=(1e-7,) * 3))["gradient"]
    assert np.array_equal(a.x, b.x)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pf.compute("Gradient", field=field())  # contiguous: no warning


def test_the_potential_of_a_numpy_density():
    rho = field(np.float32)
    out = pf.compute("PotentialFromDensity", density=rho, boundary="free")
    V = out["potential"]
    assert V.dtype == np.float32 and V.unit == "V" and V.shape == rho.shape
    # V = k * integral of rho / r: a negative charge blob has a negative potential, deepest inside.
    assert V[10, 12, 14] < 0 and V.min() == pytest.approx(V[9:12, 11:14, 13:16].min())


def test_a_run_is_cancelled_from_another_thread():
    token = pf.CancelToken()
    rho = pf.Field(smooth_field((48, 48, 48)), spacing=(1e-7,) * 3, unit="C/m^3")
    threading.Timer(0.3, token.cancel).start()
    t0 = time.monotonic()
    with pytest.raises(pf.Cancelled):
        pf.compute("PotentialFromDensity", density=rho, method="direct", cancel=token)
    assert time.monotonic() - t0 < 20  # the direct sum alone takes minutes
    assert token.cancelled
    # A graph run too.
    g = pf.Graph()
    g.add("SyntheticWakefield", "wake", {"dims": [48, 48, 48]})
    g.add("PotentialFromDensity", "potential", {"method": "direct"})
    g.connect("wake.rho", "potential.density")
    token = pf.CancelToken()
    threading.Timer(0.5, token.cancel).start()
    with pytest.raises(pf.Cancelled):
        g.run(cancel=token, progress=False)


def test_progress_goes_to_a_callback():
    seen = []
    pf.compute("PotentialFromDensity", density=field(), progress=lambda node, f: seen.append((node, f)))
    assert seen and all(node == "PotentialFromDensity" for node, _ in seen)
    assert all(0.0 <= f <= 1.0 for _, f in seen)


def test_declarations_and_help():
    decls = pf.nodes()
    g = decls["Gradient"]
    assert g.category and g.doc
    assert [p["key"] for p in g.inputs] == ["field"]
    order = {p["key"]: p for p in g.params}["order"]
    assert order["options"] == ["2", "4"] and order["default"] == "2"
    assert "Gradient" in type(g).__doc__ and "order" in type(g).__doc__
    pot = {p["key"]: p for p in decls["PotentialFromDensity"].params}
    assert pot["boundary"]["default"] == "free"
    assert len(decls) >= 23


def test_particles_and_meshes_as_inputs(tmp_path):
    wake = pf.compute("SyntheticWakefield", dims=[16, 20, 20])
    electrons = wake["electrons"]
    kept = pf.compute("ParticleSelect", particles=electrons, every=2)["particles"]
    assert len(kept["x"]) == (len(electrons["x"]) + 1) // 2
    mesh = pf.compute("Isosurface", field=wake["rho"], mode="value", value=-1e6)["mesh"]
    written = pf.compute("WriteMesh", mesh=mesh, file=str(tmp_path / "m.ply"))["file"]
    back = pf.compute("ReadMesh", file=written)["mesh"]
    assert np.array_equal(back.triangles, mesh.triangles) and np.array_equal(back.vertices, mesh.vertices)


def test_the_gil_is_released_while_a_node_computes():
    # A Python thread counts while the node runs, and stops the node after 20 counts. Were the
    # GIL held during the compute, the thread could not count, and the direct sum (minutes)
    # would run to the test's timeout.
    token = pf.CancelToken()
    ticks = []

    def count():
        while len(ticks) < 20:
            ticks.append(1)
            time.sleep(0.001)
        token.cancel()

    rho = pf.Field(smooth_field((48, 48, 48)), spacing=(1e-7,) * 3, unit="C/m^3")
    t = threading.Thread(target=count)
    t.start()
    with pytest.raises(pf.Cancelled):
        pf.compute("PotentialFromDensity", density=rho, method="direct", cancel=token)
    t.join()
    assert len(ticks) == 20
