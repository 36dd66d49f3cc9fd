// Values between Python and the engine. Fields go both ways without copying: a numpy array
// becomes the samples of a ScalarField3D (SampleArray::external, the array kept alive by a
// reference released under the GIL), and an engine field comes back as a read-only numpy view
// whose base holds the field's shared_ptr, so a view outlives the graph and the cache.
// Particles and meshes given as inputs are copied (the engine stores them as std::vectors);
// every output comes back as views.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "core/node_type.hpp"

namespace pf::python {

namespace py = pybind11;

// Raises plasmaflow.Error (a ValueError) with the node, the port or parameter and the file.
[[noreturn]] void raise_error(const std::string& message, const std::string& node = {}, const std::string& key = {},
                              const std::string& file = {}, const char* kind = "Error");

// A parameter value from Python (float, int, bool, str, a sequence of 3 numbers), converted to
// the declared type and checked against the declaration.
Value param_from_python(const py::handle& obj, const ParamDecl& decl, const std::string& node);
// An input port's data from Python (plasmaflow.Field, VectorField, Particles, Mesh, Lines, a number).
Value input_from_python(const py::handle& obj, const PortDecl& port, const std::string& node);
// An engine value as a Python object (plasmaflow.Field, ..., float, int, str).
py::object to_python(const Value& v);
// A plain value (a parameter's default, say) as a Python object.
py::object plain_to_python(const Value& v);

// The address of a field's samples in the engine, for the zero-copy tests.
std::uintptr_t engine_data_pointer(const py::handle& field);

}  // namespace pf::python
