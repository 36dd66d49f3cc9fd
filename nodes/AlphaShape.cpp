// AlphaShape: the boundary surface of a point set (e.g. a particle species: the sheath electrons'
// shell, the injected bunch) as an indexed TriangleMesh, by a regularized 3D alpha shape: the solid
// is the union of the Delaunay tetrahedra with squared circumradius <= alpha (m^2), the mesh its
// REGULAR facets, wound counter-clockwise seen from outside (outward normals), vertices shared;
// plus the number of solid components (tetrahedra connected through facets). Why: unlike an
// isosurface of a deposited density it needs no grid or kernel width, and alpha is a length^2
// with a direct meaning (a probe sphere of radius sqrt(alpha) carves the outside).
// Method (kernels/alpha_shape/cgal/alpha_shape_impl.hpp, CGAL 5.5): Delaunay triangulation built from
// the whole range (spatial sort; CGAL's Parallel_tag with TBB from 100k points when the arena has
// >= 4 threads); each tetrahedron is solid when CGAL's exact compare_squared_radius_3 says r^2 <=
// alpha (the test Fixed_alpha_shape_3 applies to cells, without its edge and vertex
// classification, which took longer than the triangulation), so a list of alphas costs one
// triangulation plus one cheap pass per level; mode optimal takes the value from CGAL's
// Alpha_shape_3 (REGULARIZED, find_optimal_alpha). 1M wake electrons: see bench/README.md.
// Exact predicates (Epick kernel), so duplicates, coplanar/cospherical points and any scale work.
// Knobs: mode value | optimal (CGAL's smallest alpha giving one solid component with every point
// on or inside the solid, times optimal_scale: CGAL's minimum can pinch the solid, or for points
// on a surface make it a thin shell, so 1.5 - 2 gives a 2-manifold surface) | list (up to 4 alphas, one mesh per level of detail); max_points with
// seed (a uniform subsample without replacement, for a fast preview); triangulation; normals.
// Levels of detail: ports are fixed by declaration, so there are four mesh outputs (mesh = the
// first level, mesh_1..mesh_3 the next ones, empty when not asked): each level can go to its own
// writer or viewer without filtering, and the graph's types stay static. A vertex scalar
// "component" gives each vertex's solid component id (for colouring).
// Limits: points with NaN/Inf coordinates are skipped (one warning); fewer than 4 distinct points,
// or all of them coplanar, give an empty mesh and a warning. ~2.4 KB of memory per point while the
// triangulation lives. Progress and cancellation between phases (CGAL's own loops cannot stop).
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include "core/node_type.hpp"
#include "kernels/alpha_shape/alpha_shape.hpp"

namespace pf {
namespace {

constexpr const char* kPoints = "points";
constexpr const char* kMesh = "mesh";
constexpr const char* kLevelMeshes[] = {"mesh", "mesh_1", "mesh_2", "mesh_3"};
constexpr std::size_t kMaxLevels = 4;
constexpr const char* kComponents = "components";
constexpr const char* kAlphaUsed = "alpha_used";
constexpr const char* kPointsUsed = "points_used";
constexpr const char* kMode = "mode";
constexpr const char* kValue = "value";
constexpr const char* kOptimal = "optimal";
constexpr const char* kList = "list";
constexpr const char* kAlpha = "alpha";
constexpr const char* kAlphas = "alphas";
constexpr const char* kOptimalScale = "optimal_scale";
constexpr const char* kMaxPoints = "max_points";
constexpr const char* kSeed = "seed";
constexpr const char* kTriangulation = "triangulation";
enum class Mode { Value, Optimal, List };
const Choices<Mode> kModes{{kValue, Mode::Value}, {kOptimal, Mode::Optimal}, {kList, Mode::List}};
const Choices<kernels::TriangulationMode> kTriangulations{{"auto", kernels::TriangulationMode::Auto},
                                                          {"sequential", kernels::TriangulationMode::Sequential},
                                                          {"parallel", kernels::TriangulationMode::Parallel}};
constexpr const char* kComputeNormals = "compute_normals";

NodeDecl declare() {
    NodeDecl d;
    d.type = "AlphaShape";
    d.label = "Alpha shape";
    d.category = "Analysis";
    d.doc = "Boundary surface of a point set (regularized 3D alpha shape, CGAL) as an outward-oriented triangle mesh.";
    d.inputs = {port(kPoints, ValueType::Particles, "the points: particle positions in m", "m")};
    d.outputs = {
        port(kMesh, ValueType::TriangleMesh,
             "the boundary at alpha_used (list mode: the first alpha): vertices in m, outward normals, "
             "vertex scalar 'component'", "m"),
        port("mesh_1", ValueType::TriangleMesh, "list mode: the boundary at the second alpha (else empty)", "m"),
        port("mesh_2", ValueType::TriangleMesh, "list mode: the boundary at the third alpha (else empty)", "m"),
        port("mesh_3", ValueType::TriangleMesh, "list mode: the boundary at the fourth alpha (else empty)", "m"),
        port(kComponents, ValueType::Integer, "number of solid components of mesh"),
        port(kAlphaUsed, ValueType::Number, "the alpha of mesh (the optimal one in mode optimal)", "m^2"),
        port(kPointsUsed, ValueType::Integer, "points triangulated (after max_points and skipping NaN/Inf)"),
    };
    d.params = {
        enum_param(kMode, kOptimal, kModes,
                   "value: the alpha parameter; optimal: CGAL's smallest alpha with one solid component and every "
                   "point on or inside it; list: the alphas parameter, one mesh per level of detail"),
        number_param(kAlpha, 1e-12, 0, std::nullopt, "m^2",
                     "squared radius of the carving sphere (mode value): 1e-12 m^2 = a 1 um probe"),
        number_param(kOptimalScale, 1, 1e-6, 1e6, "",
                     "mode optimal: alpha = this times CGAL's optimal alpha. 1 = CGAL's minimum, whose solid can be "
                     "pinched (edges in 4 triangles) or, for points on a surface, a thin shell; 1.5 to 2 usually "
                     "gives a 2-manifold surface"),
        string_param(kAlphas, "",
                     "mode list: 1 to 4 alphas in m^2, separated by commas or spaces (e.g. \"2.5e-13, 1e-12, 4e-12\"), "
                     "giving mesh, mesh_1, mesh_2, mesh_3"),
        integer_param(kMaxPoints, 0, 0, std::nullopt,
                      "triangulate at most this many points, a uniform random subsample (0 = all)"),
        integer_param(kSeed, 1, 0, 9007199254740992.0, "seed of the max_points subsample"),
        enum_param(kTriangulation, "auto", kTriangulations,
                   "Delaunay triangulation: auto = CGAL's Parallel_tag (TBB) from 100000 points when the run has "
                   "4 or more threads (on 2 it was slower than sequential)"),
        bool_param(kComputeNormals, true, "per-vertex normals (area-weighted facet normals, outward)"),
    };
    return d;
}

// "a, b c;d" -> numbers; false with `why` on text that is not a list of 1 to 4 numbers >= 0.
bool parse_alphas(const std::string& text, std::vector<double>& out, std::string& why) {
    const char* p = text.c_str();
    while (*p) {
        if (*p == ',' || *p == ';' || *p == ' ' || *p == '\t' || *p == '[' || *p == ']') {
            ++p;
            continue;
        }
        char* end = nullptr;
        const double v = std::strtod(p, &end);
        if (end == p) {
            why = "'" + text + "' is not a list of numbers";
            return false;
        }
        if (!std::isfinite(v) || v < 0) {
            why = "alpha " + std::string(p, static_cast<std::size_t>(end - p)) + " is not a finite number >= 0";
            return false;
        }
        out.push_back(v);
        p = end;
    }
    if (out.empty() || out.size() > kMaxLevels) {
        why = "give 1 to 4 alphas (m^2); got " + std::to_string(out.size());
        return false;
    }
    return true;
}

void compute(ComputeContext& ctx) {
    auto points = ctx.input<Particles>(kPoints);
    const Mode mode = ctx.choice(kMode, kModes);
    kernels::AlphaShapeOptions opt;
    opt.optimal = mode == Mode::Optimal;
    opt.optimal_scale = ctx.number(kOptimalScale);
    if (mode == Mode::Value) opt.alphas = {ctx.number(kAlpha)};
    if (mode == Mode::List) {
        std::string why;
        if (!parse_alphas(ctx.string(kAlphas), opt.alphas, why)) throw ctx.error(ErrorCode::BadParameter, kAlphas, why);
    }
    opt.max_points = static_cast<std::size_t>(ctx.integer(kMaxPoints));
    opt.seed = static_cast<std::uint64_t>(ctx.integer(kSeed));
    opt.triangulation = ctx.choice(kTriangulation, kTriangulations);
    opt.normals = ctx.boolean(kComputeNormals);
    for (const auto& axis : points->position)
        if (axis.size() != points->count())
            throw ctx.error(ErrorCode::BadInput, kPoints, "x, y and z position arrays differ in length");

    ctx.progress(0.0);
    const kernels::Progress phases{[&](double done) {
        ctx.progress(done);
        ctx.check_cancelled();
    }, {}};
    kernels::AlphaShapeResult r = kernels::alpha_shape(points->position, opt, phases);
    ctx.check_cancelled();
    if (r.too_many)
        throw ctx.error(ErrorCode::TooLarge, kMaxPoints, "the surface has over 2^32 - 1 vertices", {},
                        "set max_points to triangulate a subsample");
    if (r.nonfinite > 0) ctx.warn("skipped " + std::to_string(r.nonfinite) + " points with NaN/Inf coordinates");
    if (r.dimension < 3)
        ctx.warn(r.distinct_points < 4 ? "only " + std::to_string(r.distinct_points) +
                                              " distinct points: no solid (4 not coplanar are needed); empty mesh"
                                        : "all " + std::to_string(r.distinct_points) + " distinct points are " +
                                              (r.dimension == 2 ? "coplanar" : "collinear") + ": no solid; empty mesh");
    for (const auto& level : r.levels)
        if (level.mesh.triangles.empty())
            ctx.warn("alpha " + plain_to_string(level.alpha) +
                     " m^2 is below the squared circumradius of every Delaunay tetrahedron: empty mesh (try mode optimal)");

    std::int64_t components = 0;
    double alpha_used = opt.alphas.empty() ? 0.0 : opt.alphas.front();
    if (!r.levels.empty()) {
        components = static_cast<std::int64_t>(r.levels.front().components);
        alpha_used = r.levels.front().alpha;
    }
    for (std::size_t l = 0; l < kMaxLevels; ++l) {
        auto mesh = std::make_shared<TriangleMesh>();
        if (l < r.levels.size()) *mesh = std::move(r.levels[l].mesh);
        ctx.set_output(kLevelMeshes[l], std::shared_ptr<const TriangleMesh>(std::move(mesh)));
    }
    ctx.set_output(kComponents, components);
    ctx.set_output(kAlphaUsed, alpha_used);
    ctx.set_output(kPointsUsed, static_cast<std::int64_t>(r.points_used));
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(AlphaShape, pf::declare, pf::compute)
