"""plasmaflow: the node-graph engine for plasma PIC data, from Python and Jupyter.

    import plasmaflow as pf
    g = pf.load("graphs/efield.json")
    g.set("read.file", "rho.h5")
    r = g.run(outputs=["field"])          # only what "field" needs; a second run reuses the cache
    E = r["field.gradient"]               # a VectorField: E.x, E.y, E.z are numpy views, V/m
    V = pf.compute("PotentialFromDensity", density=pf.Field(rho, spacing=[1e-7] * 3))["potential"]

Fields are numpy arrays with `spacing`, `origin` (m), `unit` and `name`; the engine reads them
and returns its results without copying (results are read-only views that keep the engine's
buffer alive). SI units throughout.
"""
import os
import sys
import warnings

import numpy as _np

from . import _plasmaflow as _engine

__version__ = _engine.version
__commit__ = _engine.commit
__all__ = ["load", "Graph", "compute", "nodes", "compare_files", "Field", "VectorField", "Particles", "Mesh", "Lines", "Image",
           "Histogram", "CancelToken", "Error", "DTypeError", "Cancelled", "CopyWarning", "NodeWarning"]


class Error(ValueError):
    """An engine error: `node`, `key` (the port or parameter) and `file` say where."""
    node = ""
    key = ""
    file = ""


class DTypeError(Error, TypeError):
    """Data of the wrong type or dtype for a port."""


class Cancelled(Error):
    """The run was cancelled (CancelToken.cancel)."""


class CopyWarning(UserWarning):
    """An input array had to be copied (not C-contiguous, unaligned or byte-swapped)."""


class NodeWarning(UserWarning):
    """A warning a node gave while it ran."""


CancelToken = _engine.CancelToken


def _vec3(v, what):
    t = tuple(float(x) for x in v)
    if len(t) != 3:
        raise ValueError(f"{what} must be 3 numbers (x, y, z), got {v!r}")
    return t


class Field(_np.ndarray):
    """A scalar field: a 3D numpy array (nx, ny, nz), C order, axis 0 = x, with its grid.

    Field(array, spacing=(dx, dy, dz), origin=(x0, y0, z0), unit="C/m^3", name="rho") views
    `array` without copying it (float32 or float64). Sample (i, j, k) sits at
    origin + (i, j, k) * spacing, in metres.
    """

    def __new__(cls, data, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), unit="", name=""):
        obj = _np.asarray(data).view(cls)
        obj.spacing = _vec3(spacing, "spacing")
        obj.origin = _vec3(origin, "origin")
        obj.unit = str(unit)
        obj.name = str(name)
        return obj

    def __array_finalize__(self, obj):
        self.spacing = getattr(obj, "spacing", (1.0, 1.0, 1.0))
        self.origin = getattr(obj, "origin", (0.0, 0.0, 0.0))
        self.unit = getattr(obj, "unit", "")
        self.name = getattr(obj, "name", "")

    @classmethod
    def _from_engine(cls, array, spacing, origin, unit, name):
        return cls(array, spacing, origin, unit, name)

    def __repr__(self):
        return (f"Field({self.name or '?'} [{self.unit}], shape {self.shape}, {self.dtype}, "
                f"spacing {self.spacing} m, origin {self.origin} m)")


class VectorField:
    """A vector field: components `x`, `y`, `z` (Fields on one grid, zero-copy views).

    numpy.asarray(v) stacks them into a (3, nx, ny, nz) array (a copy).
    """

    def __init__(self, x, y, z, spacing=None, origin=None, unit=None, name=None):
        ref = x if isinstance(x, Field) else None
        spacing = spacing if spacing is not None else (ref.spacing if ref is not None else (1.0, 1.0, 1.0))
        origin = origin if origin is not None else (ref.origin if ref is not None else (0.0, 0.0, 0.0))
        self.unit = unit if unit is not None else (ref.unit if ref is not None else "")
        self.name = name if name is not None else (ref.name if ref is not None else "")
        self.spacing, self.origin = _vec3(spacing, "spacing"), _vec3(origin, "origin")
        self.x, self.y, self.z = (Field(c, self.spacing, self.origin, self.unit, self.name) for c in (x, y, z))

    @classmethod
    def _from_engine(cls, x, y, z, spacing, origin, unit, name):
        return cls(x, y, z, spacing, origin, unit, name)

    def __getitem__(self, c):
        return (self.x, self.y, self.z)[c]

    def __len__(self):
        return 3

    def __array__(self, dtype=None):
        return _np.stack([self.x, self.y, self.z]).astype(dtype or self.x.dtype, copy=False)

    @property
    def shape(self):
        return self.x.shape

    def __repr__(self):
        return f"VectorField({self.name or '?'} [{self.unit}], shape 3 x {self.shape}, {self.x.dtype})"


class Particles(dict):
    """Particles: a dict of 1D numpy arrays, x, y, z (m) and attributes (px, py, pz in kg m/s,
    weight, ...), with `units` (a dict), `species`, `charge` (C) and `mass` (kg)."""

    def __init__(self, arrays=(), units=None, species="", charge=0.0, mass=0.0):
        super().__init__(arrays)
        self.units = dict(units or {})
        self.species, self.charge, self.mass = species, float(charge), float(mass)

    @classmethod
    def _from_engine(cls, arrays, units, species, charge, mass):
        return cls(arrays, units, species, charge, mass)

    def __repr__(self):
        n = len(self["x"]) if "x" in self else 0
        return f"Particles({self.species or '?'}: {n} particles, arrays {sorted(self)})"


class Mesh:
    """A triangle mesh: `vertices` (n, 3) float32 in m, `triangles` (m, 3) uint32, `normals`
    (n, 3) or None, `vertex_scalars` (a dict of arrays)."""

    def __init__(self, vertices, triangles, normals=None, vertex_scalars=None):
        self.vertices, self.triangles, self.normals = vertices, triangles, normals
        self.vertex_scalars = dict(vertex_scalars or {})

    @classmethod
    def _from_engine(cls, vertices, triangles, normals, scalars):
        return cls(vertices, triangles, normals, scalars)

    def __repr__(self):
        return f"Mesh({len(self.vertices)} vertices, {len(self.triangles)} triangles)"


class Lines:
    """Polylines (field lines): `vertices` (n, 3) float32 in m; line l is vertices
    [offsets[l], offsets[l+1]); `vertex_scalars` (a dict of arrays, e.g. |E|)."""

    def __init__(self, vertices, offsets, vertex_scalars=None):
        self.vertices, self.offsets = vertices, offsets
        self.vertex_scalars = dict(vertex_scalars or {})

    @classmethod
    def _from_engine(cls, vertices, offsets, scalars):
        return cls(vertices, offsets, scalars)

    def __len__(self):
        return max(len(self.offsets) - 1, 0)

    def line(self, l):
        return self.vertices[self.offsets[l]:self.offsets[l + 1]]

    def __repr__(self):
        return f"Lines({len(self)} lines, {len(self.vertices)} vertices)"


class Image(_np.ndarray):
    """An image: an (h, w, 4) uint8 RGBA array, top row first; shows itself in Jupyter."""

    def __new__(cls, data):
        return _np.asarray(data).view(cls)

    @classmethod
    def _from_engine(cls, array):
        return cls(array)

    def _repr_png_(self):
        return _engine.encode_png(_np.ascontiguousarray(self, dtype=_np.uint8))


class Histogram:
    """A histogram: `edges` (bins + 1, in `unit`), `counts`, and the `below`/`above` counts."""

    def __init__(self, edges, counts, unit="", below=0, above=0):
        self.edges, self.counts, self.unit, self.below, self.above = edges, counts, unit, below, above

    @classmethod
    def _from_engine(cls, edges, counts, unit, below, above):
        return cls(edges, counts, unit, below, above)

    def __repr__(self):
        return f"Histogram({len(self.counts)} bins over [{self.edges[0]:.4g}, {self.edges[-1]:.4g}] {self.unit})"


class _TextBar:
    """A one-line progress bar on stderr (a terminal, or a notebook's output area)."""

    def __init__(self):
        self.done = {}

    def __call__(self, node, fraction):
        self.done[node] = fraction
        total = sum(self.done.values()) / max(len(self.done), 1)
        bar = "#" * int(30 * total)
        sys.stderr.write(f"\r[{bar:<30}] {node:<16.16} {100 * fraction:5.1f}%")
        if fraction >= 1.0 and all(f >= 1.0 for f in self.done.values()):
            sys.stderr.write("\n")
        sys.stderr.flush()


def _progress(progress):
    if progress is True or (progress is None and sys.stderr is not None and sys.stderr.isatty()):
        return _TextBar()
    return progress if callable(progress) else None


class Graph(_engine.Graph):
    """A graph of nodes (the CLI's JSON format), with its own cache across runs."""

    def run(self, outputs=None, threads=None, out_dir=None, progress=None, cancel=None):
        """Runs what `outputs` (node ids; default: every sink) need and returns a Result,
        indexable by "node.port". Writers write relative paths into `out_dir` (default "out").
        `progress`: a callable (node, fraction), True for a text bar, False for none (default:
        a bar when stderr is a terminal). Ctrl-C, or `cancel.cancel()` from another thread,
        stops the run. A failing node raises Error (with .node, .key, .file, .result)."""
        if isinstance(outputs, str):
            outputs = [outputs]
        return super().run(outputs, threads, None if out_dir is None else os.fspath(out_dir), _progress(progress),
                           cancel)

    def save(self, path):
        """Saves the graph (the CLI's JSON format), atomically."""
        super().save(os.fspath(path))

    def __repr__(self):
        return f"plasmaflow.Graph({len(self.node_ids)} nodes: {', '.join(self.node_ids)})"


def compare_files(a, b):
    """Compares two output files (PNG, HDF5, PLY/OBJ/OFF) as `plasmaflow reproduce` does:
    returns ("identical" | "within tolerance" | "different", the figures)."""
    return _engine.compare_files(os.fspath(a), os.fspath(b))


def load(path):
    """Loads a graph file (JSON); relative input paths are relative to its folder."""
    g = Graph()
    g._load(os.fspath(path))
    return g


def compute(node_type, threads=None, progress=False, cancel=None, **arguments):
    """Runs one node on in-memory data and returns its outputs as a dict:

        compute("PotentialFromDensity", density=rho_field, boundary="free")["potential"]

    Keyword arguments are the node's inputs (Fields, VectorFields, Particles, Meshes) and
    parameters (numbers, strings, 3-sequences), as `nodes()[node_type]` documents them."""
    return _engine.compute(node_type, arguments, threads, _progress(progress), cancel)


class NodeInfo:
    """A node type's declaration: `type`, `category`, `doc`, `inputs`, `outputs`, `params`."""

    def __repr__(self):
        return f"<plasmaflow node {self.type} ({self.category}): {self.doc}>"


def _doc_text(d):
    lines = [f"{d['type']} ({d['category']}): {d['doc']}", "", "Inputs:"]
    for p in d["inputs"]:
        lines.append(f"  {p['key']}: {p['type']}{' (optional)' if p['optional'] else ''}"
                     f"{' [' + p['unit'] + ']' if p['unit'] else ''} - {p['doc']}")
    lines += ["", "Outputs:"]
    for p in d["outputs"]:
        lines.append(f"  {p['key']}: {p['type']}{' [' + p['unit'] + ']' if p['unit'] else ''} - {p['doc']}")
    lines += ["", "Parameters:"]
    for p in d["params"]:
        rng = ""
        if p["min"] is not None or p["max"] is not None:
            rng = f", range [{'' if p['min'] is None else p['min']}, {'' if p['max'] is None else p['max']}]"
        opts = f", one of {', '.join(p['options'])}" if p["options"] else ""
        unit = f" [{p['unit']}]" if p["unit"] else ""
        lines.append(f"  {p['key']}: {p['type']} = {p['default']!r}{unit}{rng}{opts} - {p['doc']}")
    return "\n".join(lines)


def nodes():
    """Every node type's declaration, by type name; help(nodes()["Gradient"]) shows its doc."""
    out = {}
    for d in _engine.declarations():
        cls = type(d["type"], (NodeInfo,), {"__doc__": _doc_text(d)})
        info = cls()
        for k, v in d.items():
            setattr(info, k, v)
        out[d["type"]] = info
    return out
