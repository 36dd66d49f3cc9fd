// _plasmaflow: the compiled half of the `plasmaflow` Python package (python/plasmaflow/__init__.py
// is the other half: the data classes, progress bars, help texts).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "core/version.hpp"
#include "io/provenance/output_compare.hpp"
#include "python/graph_binding.hpp"
#include "io/png/png_io.hpp"

namespace py = pybind11;
using namespace pf::python;

PYBIND11_MODULE(_plasmaflow, m) {
    m.doc() = "plasmaflow's engine (use the `plasmaflow` package, not this module)";
    m.attr("version") = pf::plasmaflow_version();
    m.attr("commit") = pf::plasmaflow_commit();

    py::class_<CancelToken, std::shared_ptr<CancelToken>>(m, "CancelToken")
        .def(py::init<>())
        .def("cancel", &CancelToken::cancel, "Ask the run that uses this token to stop (any thread).")
        .def_property_readonly("cancelled", [](const CancelToken& t) { return t.flag.load(); });

    py::class_<pf::Problem>(m, "Problem")
        .def_readonly("node", &pf::Problem::node_id)
        .def_readonly("key", &pf::Problem::key)
        .def_readonly("pointer", &pf::Problem::json_pointer)
        .def_readonly("message", &pf::Problem::message)
        .def("__str__", &pf::Problem::format)
        .def("__repr__", [](const pf::Problem& p) { return "<Problem " + p.format() + ">"; });

    py::class_<PyResult>(m, "Result")
        .def("__getitem__", &PyResult::get)
        .def("__contains__", &PyResult::contains)
        .def_property_readonly("nodes", &PyResult::nodes)
        .def_property_readonly("ok", [](const PyResult& r) { return r.result->ok(); })
        .def_property_readonly("wall_seconds", [](const PyResult& r) { return r.result->wall_seconds; })
        .def("report", &PyResult::report, "The run report (JSON text), as `plasmaflow run --report` writes it.");

    py::class_<PyGraph>(m, "Graph")
        .def(py::init<>())
        .def("_load", [](PyGraph& self, const std::string& path) { self = PyGraph::load(path); })
        .def("save", &PyGraph::save)
        .def("to_json", &PyGraph::to_json)
        .def("set", &PyGraph::set)
        .def("get", &PyGraph::get)
        .def("add", &PyGraph::add)
        .def("connect", &PyGraph::connect)
        .def("validate", &PyGraph::validate)
        .def_property_readonly("node_ids", &PyGraph::node_ids)
        .def("run", &PyGraph::run, py::arg("outputs") = py::none(), py::arg("threads") = py::none(),
             py::arg("out_dir") = py::none(), py::arg("progress") = py::none(), py::arg("cancel") = nullptr);

    m.def("compute", &compute, py::arg("type"), py::arg("arguments"), py::arg("threads") = py::none(),
          py::arg("progress") = py::none(), py::arg("cancel") = nullptr);
    m.def("declarations", &declarations);
    m.def("compare_files", [](const std::string& a, const std::string& b) {
        try {
            const auto c = pf::kernels::compare_outputs(a, b);
            return py::make_tuple(pf::kernels::agreement_name(c.agreement), c.detail);
        } catch (const pf::UserError& e) {
            raise_error(e.message(), {}, {}, e.where().file);
        }
    });
    m.def("engine_data_pointer", &engine_data_pointer);
    m.def("encode_png", [](py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> a) {
        if (a.ndim() != 3 || a.shape(2) != 4) throw py::value_error("an image is an (h, w, 4) uint8 array");
        pf::Image img;
        img.height = static_cast<std::size_t>(a.shape(0));
        img.width = static_cast<std::size_t>(a.shape(1));
        img.rgba.assign(a.data(), a.data() + a.size());
        return py::bytes(pf::render::encode_png(img));
    });
}
