// What a node will produce, and what its consumers need of it: the two passes that run before
// compute (as VTK's information and update-extent passes do, in this engine's own terms).
//
// 1. Information, downstream: a node says what its outputs will be without computing them (a
//    field's grid, unit, dimension; a particle set's count and bounds). Readers read metadata only.
// 2. Request, upstream: each consumer says what it needs of each field input, a FieldRequest: a
//    box in metres and the coarsest sample spacing it can use. A node with several consumers
//    takes the union of the boxes and the finest of the spacings, then says what it needs of its
//    own inputs. Readers turn their request into an HDF5 hyperslab and stride.
//
// The default everywhere is the full extent at full resolution: a node that provides neither
// hook gets it and asks it of its inputs, so no result changes unless some node asks for less.
// A node may receive more than it asked (a bigger box, finer samples: another consumer needed
// them), never less; nodes locate what they need by position, not by index.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <variant>

#include "core/communicator.hpp"
#include "core/data_types.hpp"
#include "core/value.hpp"

namespace pf {

// An axis-aligned box of positions, closed: [lo, hi] per axis, metres.
struct Box3 {
    Vec3 lo{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};
    Vec3 hi{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};

    static Box3 everything() { return {}; }
    bool is_everything() const;
    bool contains(const Box3& other) const;
    Box3 united(const Box3& other) const;
    Box3 intersected(const Box3& other) const;
    Box3 grown(const Vec3& margin) const;
    bool operator==(const Box3&) const = default;
};

// The box a grid's samples span.
Box3 bounds_of(const Grid3& g);

// What a field output will be.
struct FieldInfo {
    Grid3 grid;
    std::optional<Precision> precision;
    std::string name;
    std::string unit;
    std::optional<UnitDimension> dimension;
    bool vector = false;  // a VectorField3D (three components on the grid)
};

// What a particle output will be: count, and bounds when the file says them (patches).
struct ParticleInfo {
    std::uint64_t count = 0;
    std::optional<Box3> bounds;
};

using PortInfo = std::variant<std::monostate, FieldInfo, ParticleInfo>;
using PortInfoMap = std::map<std::string, PortInfo, std::less<>>;

FieldInfo field_info_of(const ScalarField3D& f);
FieldInfo field_info_of(const VectorField3D& f);

// What a consumer needs of a field: the samples inside `box`, spaced at most `max_spacing`
// apart per axis (0 = the finest there is).
struct FieldRequest {
    Box3 box;
    Vec3 max_spacing{0, 0, 0};  // m

    static FieldRequest full() { return {}; }
    bool is_full() const { return box.is_everything() && max_spacing == Vec3{0, 0, 0}; }
    // Union of boxes, finest spacing: what serves both.
    FieldRequest merged(const FieldRequest& other) const;
    // True when what serves this request serves `other` too (a bigger box, finer spacing).
    bool covers(const FieldRequest& other) const;
    // Text for cache keys and reports; "full" for the full request.
    std::string key() const;
    bool operator==(const FieldRequest&) const = default;
};

// The same request in a canonical form for a field of grid `g`: the box of the samples it chooses
// (an axis chosen whole: unbounded) and the spacing of its stride (0 for stride 1). Requests that
// choose the same samples share one text, so asking for the whole field explicitly and asking for
// nothing share one cache entry, and so does a camera that moved a little.
FieldRequest normalized(const FieldRequest& r, const Grid3& g);

// Which samples of a grid serve a request: begin + i * stride, i < count, per axis. The stride is
// the largest whole number of samples within max_spacing, and the lattice is anchored at sample
// 0 (begin is a multiple of stride), so the samples chosen for a request do not depend on where
// its box starts: a subset of a cached selection is exactly what a fresh read would give.
// A box that misses the grid selects the nearest samples (never nothing).
struct SampleSelection {
    Dims3 begin{0, 0, 0};
    Dims3 count{0, 0, 0};
    Dims3 stride{1, 1, 1};

    bool is_all(const Grid3& g) const;
    std::size_t size() const { return count[0] * count[1] * count[2]; }
};
SampleSelection select_samples(const Grid3& g, const FieldRequest& r);
// Every sample of `g` inside `box` (stride 1; the edges with the same round-off tolerance); the
// nearest samples when none is inside (never nothing). What a crop keeps, where select_samples
// gives what covers a box.
SampleSelection samples_inside(const Grid3& g, const Box3& box);
// The lattice of the selected samples.
Grid3 selected_grid(const Grid3& g, const SampleSelection& s);

// A field cut to a selection (the same object when the selection is all of it); metadata kept.
std::shared_ptr<const ScalarField3D> restrict_field(const std::shared_ptr<const ScalarField3D>& f,
                                                    const SampleSelection& s);
std::shared_ptr<const VectorField3D> restrict_field(const std::shared_ptr<const VectorField3D>& f,
                                                    const SampleSelection& s);

// Serving a request from a cached result computed for a request that covers it: each field output
// is cut to the samples a fresh computation would have produced. `full_grid` is the output's grid
// without any request (its information), which anchors the stride; when unknown, the cached
// field's own grid does.
Value serve_request(const Value& cached, const FieldRequest& r, const Grid3* full_grid);

// Copies of samples between the host and a device (the OpenCL backend) made while one node ran.
struct DeviceTransfers {
    std::uint64_t to_device = 0, to_device_bytes = 0;
    std::uint64_t to_host = 0, to_host_bytes = 0;
    bool any() const { return to_device || to_host; }
};

// A node's view of the two passes, kept by the executor and reached through ComputeContext.
struct NodeDataFlow {
    PortInfoMap input_info;   // per linked input port: what the upstream output said it will be
    PortInfoMap output_info;  // set by the node's describe hook
    FieldRequest request;     // on this node's field outputs
    std::map<std::string, FieldRequest, std::less<>> input_requests;  // set by the request hook
    std::uint64_t bytes_read = 0;  // readers: bytes of samples read from files
    bool bytes_noted = false;
    DeviceTransfers transfers;  // copies made by this node (input() to the host, device nodes to the device)
    // MPI runs: the ranks, and whether this node runs on slabs (else on rank 0 alone, or serial).
    const Communicator* communicator = nullptr;
    bool distributed = false;
};

}  // namespace pf
