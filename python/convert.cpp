#include "python/convert.hpp"

#include <pybind11/stl.h>

#include <cmath>
#include <cstring>

#include "core/validate.hpp"

namespace pf::python {

namespace {

py::module_ package() { return py::module_::import("plasmaflow"); }

// Keeps a Python object alive from C++; the last owner may be an engine thread, so the
// reference is dropped with the GIL held.
std::shared_ptr<void> keep_alive(py::object obj) {
    return std::shared_ptr<void>(new py::object(std::move(obj)), [](void* p) {
        if (!Py_IsInitialized()) return;  // at interpreter exit nothing can be released any more
        py::gil_scoped_acquire gil;
        delete static_cast<py::object*>(p);
    });
}

// A read-only view of `n` elements at `data` with `shape`, whose base keeps `owner` alive.
template <class T, class Owner>
py::array view(const T* data, std::vector<py::ssize_t> shape, std::shared_ptr<const Owner> owner) {
    auto* holder = new std::shared_ptr<const Owner>(std::move(owner));
    py::capsule base(holder, [](void* p) { delete static_cast<std::shared_ptr<const Owner>*>(p); });
    py::array a(py::dtype::of<T>(), std::move(shape), {}, data, base);
    a.attr("setflags")(py::arg("write") = false);  // the engine's data is immutable (and cached)
    return a;
}

template <class Owner>
py::array samples_view(const SampleBuffer& b, const Grid3& g, std::shared_ptr<const Owner> owner) {
    const std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(g.dims[0]), static_cast<py::ssize_t>(g.dims[1]),
                                            static_cast<py::ssize_t>(g.dims[2])};
    return std::visit([&](const auto& s) -> py::array { return view(s.data(), shape, owner); }, b);
}

py::tuple vec3(const Vec3& v) { return py::make_tuple(v[0], v[1], v[2]); }

Vec3 vec3_from(const py::handle& obj, const char* what, const std::string& node, const std::string& key) {
    try {
        auto seq = obj.cast<std::vector<double>>();
        if (seq.size() == 3) return {seq[0], seq[1], seq[2]};
    } catch (const py::cast_error&) {
    }
    raise_error(std::string(what) + " must be 3 numbers (x, y, z)", node, key);
}

// The samples of a numpy array as a SampleBuffer, without copying when it is C-contiguous,
// aligned and native float32/float64; other layouts are copied with a warning.
SampleBuffer samples_from(const py::handle& obj, Grid3& grid, const std::string& node, const std::string& key) {
    py::module_ np = py::module_::import("numpy");
    py::array a = py::reinterpret_borrow<py::array>(np.attr("asanyarray")(obj));
    const std::string kind = py::str(a.dtype().attr("kind"));
    const std::size_t item = a.dtype().itemsize();
    if (kind != "f" || (item != 4 && item != 8))
        raise_error("wrong dtype " + std::string(py::str(a.dtype())) +
                        ": fields are float32 or float64 (convert with array.astype(numpy.float32))",
                    node, key, {}, "DTypeError");
    if (a.ndim() != 3)
        raise_error("wrong rank: a field is a 3D array (nx, ny, nz), got " + std::to_string(a.ndim()) + " dimensions",
                    node, key);
    const bool native = py::bool_(a.dtype().attr("isnative"));
    const int flags = a.flags();
    if (!native || !(flags & py::array::c_style) || !(flags & 0x0100 /* NPY_ARRAY_ALIGNED */)) {
        PyErr_WarnEx(package().attr("CopyWarning").ptr(),
                     ("plasmaflow: input '" + key + "' of " + node +
                      " is not a C-contiguous, aligned, native-endian array; it is copied (numpy.ascontiguousarray "
                      "avoids this)")
                         .c_str(),
                     1);
        a = py::reinterpret_borrow<py::array>(
            np.attr("ascontiguousarray")(a, py::arg("dtype") = item == 4 ? "float32" : "float64"));
    }
    for (int d = 0; d < 3; ++d) grid.dims[static_cast<std::size_t>(d)] = static_cast<std::size_t>(a.shape(d));
    const std::size_t n = grid.size();
    auto owner = keep_alive(py::reinterpret_borrow<py::object>(a));
    // The engine never writes its inputs (fields are const once made), so read-only arrays (the
    // engine's own results, say) are fine; the pointer is only non-const for SampleArray's sake.
    void* data = const_cast<void*>(a.data());
    if (item == 4) return SampleArray<float>::external(static_cast<float*>(data), n, owner);
    return SampleArray<double>::external(static_cast<double*>(data), n, owner);
}

// Attributes of a plasmaflow.Field (or defaults for a bare array wrapped by the user).
struct FieldAttrs {
    Vec3 spacing{1, 1, 1}, origin{0, 0, 0};
    std::string unit, name;
};

FieldAttrs attrs_of(const py::handle& obj, const std::string& node, const std::string& key) {
    FieldAttrs f;
    f.spacing = vec3_from(obj.attr("spacing"), "spacing", node, key);
    f.origin = vec3_from(obj.attr("origin"), "origin", node, key);
    f.unit = py::str(obj.attr("unit"));
    f.name = py::str(obj.attr("name"));
    for (double s : f.spacing)
        if (!(s > 0.0) || !std::isfinite(s)) raise_error("spacing must be positive and finite (metres)", node, key);
    return f;
}

std::shared_ptr<const ScalarField3D> scalar_from(const py::handle& obj, const std::string& node, const std::string& key) {
    if (!py::isinstance(obj, package().attr("Field")))
        raise_error("expects a plasmaflow.Field (a numpy array with its grid: plasmaflow.Field(array, spacing=[dx, dy, "
                    "dz])), got " + std::string(py::str(py::type::of(obj).attr("__name__"))),
                    node, key, {}, "DTypeError");
    const FieldAttrs f = attrs_of(obj, node, key);
    Grid3 g;
    g.spacing = f.spacing;
    g.origin = f.origin;
    SampleBuffer s = samples_from(obj, g, node, key);
    auto field = std::make_shared<ScalarField3D>(g, std::move(s), f.name, f.unit);
    if (auto d = dimension_from_unit(f.unit)) field->set_dimension(d);
    return field;
}

std::shared_ptr<const VectorField3D> vector_from(const py::handle& obj, const std::string& node, const std::string& key) {
    if (!py::isinstance(obj, package().attr("VectorField")))
        raise_error("expects a plasmaflow.VectorField (three Fields x, y, z on one grid)", node, key, {}, "DTypeError");
    const FieldAttrs f = attrs_of(obj, node, key);
    Grid3 g;
    g.spacing = f.spacing;
    g.origin = f.origin;
    std::array<SampleBuffer, 3> c;
    Dims3 dims{};
    for (int a = 0; a < 3; ++a) {
        Grid3 ga = g;
        c[static_cast<std::size_t>(a)] = samples_from(obj.attr(a == 0 ? "x" : a == 1 ? "y" : "z"), ga, node, key);
        if (a > 0 && ga.dims != dims) raise_error("the components have different shapes", node, key);
        dims = ga.dims;
    }
    g.dims = dims;
    if (c[0].index() != c[1].index() || c[0].index() != c[2].index())
        raise_error("the components differ in precision", node, key, {}, "DTypeError");
    auto v = std::make_shared<VectorField3D>(g, std::move(c), f.name, f.unit);
    if (auto d = dimension_from_unit(f.unit)) v->set_dimension(d);
    return v;
}

std::vector<double> doubles(const py::handle& obj) {
    return py::module_::import("numpy").attr("asarray")(obj, "float64").attr("ravel")().cast<std::vector<double>>();
}

template <class T>
std::vector<std::array<T, 3>> triples(const py::handle& obj, const char* dtype, const std::string& node,
                                      const std::string& key, const char* what) {
    py::array a = py::module_::import("numpy").attr("ascontiguousarray")(obj, dtype);
    if (a.ndim() != 2 || a.shape(1) != 3) raise_error(std::string(what) + " must be an (n, 3) array", node, key);
    std::vector<std::array<T, 3>> out(static_cast<std::size_t>(a.shape(0)));
    if (!out.empty()) std::memcpy(out.data(), a.data(), out.size() * sizeof(out[0]));
    return out;
}

}  // namespace

void raise_error(const std::string& message, const std::string& node, const std::string& key, const std::string& file,
                 const char* kind) {
    py::object cls = package().attr(kind);
    std::string where;
    if (!node.empty()) where += "node '" + node + "'";
    if (!key.empty()) where += std::string(where.empty() ? "" : ", ") + "'" + key + "'";
    if (!file.empty()) where += std::string(where.empty() ? "" : ", ") + "file '" + file + "'";
    py::object e = cls(where.empty() ? message : where + ": " + message);
    e.attr("node") = node;
    e.attr("key") = key;
    e.attr("file") = file;
    PyErr_SetObject(cls.ptr(), e.ptr());
    throw py::error_already_set();
}

Value param_from_python(const py::handle& obj, const ParamDecl& pd, const std::string& node) {
    Value v;
    if (py::isinstance<py::bool_>(obj)) {
        v = obj.cast<bool>();
    } else if (py::isinstance<py::int_>(obj)) {
        v = obj.cast<std::int64_t>();
    } else if (py::isinstance<py::float_>(obj) ||
               (py::hasattr(obj, "__float__") && !py::isinstance<py::str>(obj) && !py::hasattr(obj, "__len__"))) {
        v = obj.cast<double>();  // also numpy scalars
    } else if (py::isinstance<py::str>(obj) || py::isinstance(obj, py::module_::import("os").attr("PathLike"))) {
        v = std::string(py::str(py::module_::import("os").attr("fspath")(obj)));
    } else if (py::hasattr(obj, "__len__") && py::len(obj) == 3) {
        bool ints = true;
        for (auto item : obj) ints = ints && py::isinstance<py::int_>(item) && !py::isinstance<py::bool_>(item);
        if (ints) {
            auto x = obj.cast<std::vector<std::int64_t>>();
            v = Int3{x[0], x[1], x[2]};
        } else {
            auto x = obj.cast<std::vector<double>>();
            v = Vec3{x[0], x[1], x[2]};
        }
    } else {
        raise_error("cannot use a " + std::string(py::str(py::type::of(obj).attr("__name__"))) + " as a " +
                        std::string(value_type_name(pd.type)) + " parameter",
                    node, pd.key);
    }
    auto coerced = coerce_plain(v, pd.type);
    if (!coerced)
        raise_error("expected " + std::string(value_type_name(pd.type)) + ", got " + plain_to_string(v), node, pd.key);
    if (std::string why = check_param_value(pd, *coerced); !why.empty()) raise_error(why, node, pd.key);
    return *coerced;
}

Value input_from_python(const py::handle& obj, const PortDecl& port, const std::string& node) {
    const std::string& key = port.key;
    switch (port.type) {
        case ValueType::ScalarField3D: return Value{scalar_from(obj, node, key)};
        case ValueType::VectorField3D: return Value{vector_from(obj, node, key)};
        case ValueType::Particles: {
            auto p = std::make_shared<Particles>();
            py::dict d = py::reinterpret_borrow<py::dict>(obj);
            for (int a = 0; a < 3; ++a) {
                const char* axis = a == 0 ? "x" : a == 1 ? "y" : "z";
                if (!d.contains(axis)) raise_error(std::string("particles need arrays x, y and z (m)"), node, key);
                p->position[static_cast<std::size_t>(a)] = doubles(d[axis]);
            }
            py::dict units = py::hasattr(obj, "units") ? py::dict(obj.attr("units")) : py::dict();
            for (auto [k, v] : d) {
                const std::string name = py::str(k);
                if (name == "x" || name == "y" || name == "z") continue;
                p->attributes[name] = ParticleAttribute{doubles(v), units.contains(k) ? std::string(py::str(units[k])) : ""};
            }
            if (py::hasattr(obj, "species")) p->species = py::str(obj.attr("species"));
            if (py::hasattr(obj, "charge")) p->charge = obj.attr("charge").cast<double>();
            if (py::hasattr(obj, "mass")) p->mass = obj.attr("mass").cast<double>();
            return Value{std::shared_ptr<const Particles>(std::move(p))};
        }
        case ValueType::TriangleMesh: {
            auto m = std::make_shared<TriangleMesh>();
            m->vertices = triples<float>(obj.attr("vertices"), "float32", node, key, "vertices");
            m->triangles = triples<std::uint32_t>(obj.attr("triangles"), "uint32", node, key, "triangles");
            if (py::hasattr(obj, "normals") && !obj.attr("normals").is_none())
                m->normals = triples<float>(obj.attr("normals"), "float32", node, key, "normals");
            return Value{std::shared_ptr<const TriangleMesh>(std::move(m))};
        }
        case ValueType::Number:
            if (py::isinstance<py::int_>(obj) || py::isinstance<py::float_>(obj)) return obj.cast<double>();
            break;
        case ValueType::Integer:
            if (py::isinstance<py::int_>(obj)) return obj.cast<std::int64_t>();
            break;
        case ValueType::String:
            if (py::isinstance<py::str>(obj)) return std::string(py::str(obj));
            break;
        default: break;
    }
    raise_error("this input takes a " + std::string(value_type_name(port.type)) + "; given a " +
                    std::string(py::str(py::type::of(obj).attr("__name__"))),
                node, key, {}, "DTypeError");
}

py::object plain_to_python(const Value& v) {
    if (auto d = std::get_if<double>(&v)) return py::float_(*d);
    if (auto i = std::get_if<std::int64_t>(&v)) return py::int_(*i);
    if (auto b = std::get_if<bool>(&v)) return py::bool_(*b);
    if (auto s = std::get_if<std::string>(&v)) return py::str(*s);
    if (auto a = std::get_if<Vec3>(&v)) return py::make_tuple((*a)[0], (*a)[1], (*a)[2]);
    if (auto a = std::get_if<Int3>(&v)) return py::make_tuple((*a)[0], (*a)[1], (*a)[2]);
    return py::none();
}

py::object to_python(const Value& v) {
    py::module_ pkg = package();
    const auto n = [](std::size_t x) { return static_cast<py::ssize_t>(x); };
    if (auto f = value_as<ScalarField3D>(v))
        return pkg.attr("Field").attr("_from_engine")(samples_view(f->samples(), f->grid(), f), vec3(f->grid().spacing),
                                                       vec3(f->grid().origin), f->unit(), f->name());
    if (auto f = value_as<VectorField3D>(v))
        return pkg.attr("VectorField").attr("_from_engine")(
            samples_view(f->component(0), f->grid(), f), samples_view(f->component(1), f->grid(), f),
            samples_view(f->component(2), f->grid(), f), vec3(f->grid().spacing), vec3(f->grid().origin), f->unit(),
            f->name());
    if (auto p = value_as<Particles>(v)) {
        py::dict arrays, units;
        for (int a = 0; a < 3; ++a) {
            const auto& c = p->position[static_cast<std::size_t>(a)];
            const char* axis = a == 0 ? "x" : a == 1 ? "y" : "z";
            arrays[axis] = view(c.data(), {n(c.size())}, p);
            units[axis] = "m";
        }
        for (const auto& [name, attr] : p->attributes) {
            arrays[py::str(name)] = view(attr.values.data(), {n(attr.values.size())}, p);
            units[py::str(name)] = attr.unit;
        }
        return pkg.attr("Particles").attr("_from_engine")(arrays, units, p->species, p->charge, p->mass);
    }
    if (auto m = value_as<TriangleMesh>(v)) {
        py::dict scalars;
        for (const auto& [name, values] : m->vertex_scalars) scalars[py::str(name)] = view(values.data(), {n(values.size())}, m);
        py::object normals = m->normals.empty() ? py::object(py::none())
                                                : py::object(view(m->normals.data()->data(), {n(m->normals.size()), 3}, m));
        return pkg.attr("Mesh").attr("_from_engine")(view(m->vertices.data()->data(), {n(m->vertices.size()), 3}, m),
                                                      view(m->triangles.data()->data(), {n(m->triangles.size()), 3}, m),
                                                      normals, scalars);
    }
    if (auto l = value_as<Polylines>(v)) {
        py::dict scalars;
        for (const auto& [name, values] : l->vertex_scalars) scalars[py::str(name)] = view(values.data(), {n(values.size())}, l);
        return pkg.attr("Lines").attr("_from_engine")(view(l->vertices.data()->data(), {n(l->vertices.size()), 3}, l),
                                                       view(l->offsets.data(), {n(l->offsets.size())}, l), scalars);
    }
    if (auto im = value_as<Image>(v))
        return pkg.attr("Image").attr("_from_engine")(view(im->rgba.data(), {n(im->height), n(im->width), 4}, im));
    if (auto h = value_as<Histogram>(v))
        return pkg.attr("Histogram").attr("_from_engine")(view(h->edges.data(), {n(h->edges.size())}, h),
                                                           view(h->counts.data(), {n(h->counts.size())}, h), h->unit,
                                                           h->below, h->above);
    return plain_to_python(v);
}

std::uintptr_t engine_data_pointer(const py::handle& field) {
    auto f = scalar_from(field, "plasmaflow", "field");
    return std::visit([](const auto& s) { return reinterpret_cast<std::uintptr_t>(s.data()); }, f->samples());
}

}  // namespace pf::python
