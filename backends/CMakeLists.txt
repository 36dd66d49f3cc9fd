# Device backends, one folder each. A backend runs kernels' operations on a device; it takes plain
# data and a device spec, never a ComputeContext (the node side is nodes/common/opencl_node.hpp),
# and never includes core/node_type.hpp or nodes/ (tests/architecture).
add_subdirectory(opencl)
