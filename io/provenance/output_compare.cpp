#include "io/provenance/output_compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "io/hdf5/hdf5_file.hpp"
#include "io/mesh/mesh_io.hpp"
#include "io/provenance/provenance_io.hpp"
#include "kernels/image/image_difference.hpp"
#include "io/png/png_io.hpp"

namespace pf::kernels {

namespace fs = std::filesystem;

const char* agreement_name(Agreement a) {
    switch (a) {
        case Agreement::Identical: return "identical";
        case Agreement::WithinTolerance: return "within tolerance";
        case Agreement::Different: return "different";
    }
    return "?";
}

namespace {

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

Comparison compare_png(const fs::path& a, const fs::path& b) {
    Image ia, ib;
    try {
        ia = render::read_png(a);
    } catch (const std::runtime_error& e) {
        throw h5::file_error(ErrorCode::BadFile, e.what(), a);
    }
    try {
        ib = render::read_png(b);
    } catch (const std::runtime_error& e) {
        throw h5::file_error(ErrorCode::BadFile, e.what(), b);
    }
    if (ia.width != ib.width || ia.height != ib.height)
        return {Agreement::Different, "image sizes differ: " + std::to_string(ia.width) + " x " +
                                          std::to_string(ia.height) + " against " + std::to_string(ib.width) + " x " +
                                          std::to_string(ib.height) + " px"};
    if (ia.rgba == ib.rgba) return {Agreement::Identical, "every pixel equal"};
    const auto d = render::image_difference(ia, ib);
    std::size_t differing = 0;
    for (std::size_t p = 0; p < ia.width * ia.height; ++p)
        differing += !std::equal(ia.rgba.begin() + 4 * p, ia.rgba.begin() + 4 * p + 4, ib.rgba.begin() + 4 * p);
    const std::string detail = "max difference " + std::to_string(d.max) + "/255, RMSE " + fmt("%.3g", d.rms) + ", " +
                               fmt("%.3g", 100.0 * static_cast<double>(differing) /
                                               static_cast<double>(ia.width * ia.height)) +
                               "% of pixels differ";
    return {d.rms <= 1.0 ? Agreement::WithinTolerance : Agreement::Different, detail};
}

std::vector<double> read_as_double(hid_t file, const std::string& path, const fs::path& shown) {
    h5::Dataset d = h5::open_dataset(file, path, shown);
    std::size_t n = 1;
    for (hsize_t s : h5::shape_of(d)) n *= s;
    std::vector<double> v(n);
    if (n > 0 && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
        throw h5::file_error(ErrorCode::BadFile, h5::failure("cannot read dataset '" + path + "' as numbers"), shown);
    return v;
}

Comparison compare_hdf5(const fs::path& a, const fs::path& b) {
    h5::Silence silence;
    h5::File fa = h5::open_file(a), fb = h5::open_file(b);
    auto da = h5::list_datasets(fa, -1), db = h5::list_datasets(fb, -1);
    std::sort(da.begin(), da.end());
    std::sort(db.begin(), db.end());
    if (da != db) {
        std::string only;
        for (const auto& p : da)
            if (!std::binary_search(db.begin(), db.end(), p)) only += (only.empty() ? "" : ", ") + p;
        for (const auto& p : db)
            if (!std::binary_search(da.begin(), da.end(), p)) only += (only.empty() ? "" : ", ") + p;
        return {Agreement::Different, "the files hold different datasets: " + only};
    }
    Agreement worst = Agreement::Identical;
    std::string worst_detail = std::to_string(da.size()) + " datasets, every value equal";
    double worst_rel = 0.0;
    for (const auto& path : da) {
        h5::Dataset ds_a = h5::open_dataset(fa, path, a), ds_b = h5::open_dataset(fb, path, b);
        if (h5::shape_of(ds_a) != h5::shape_of(ds_b))
            return {Agreement::Different, path + ": shape " + h5::shape_text(h5::shape_of(ds_a)) + " against " +
                                              h5::shape_text(h5::shape_of(ds_b))};
        if (!h5::numeric_type(ds_a) || !h5::numeric_type(ds_b)) continue;  // plasmaflow writes numbers only
        const auto va = read_as_double(fa, path, a), vb = read_as_double(fb, path, b);
        double max_abs = 0.0, max_diff = 0.0;
        bool equal = true, nan_mismatch = false;
        for (std::size_t i = 0; i < va.size(); ++i) {
            const bool na = std::isnan(va[i]), nb = std::isnan(vb[i]);
            if (na || nb) {
                nan_mismatch = nan_mismatch || na != nb;
                continue;
            }
            max_abs = std::max(max_abs, std::abs(va[i]));
            const double diff = std::abs(va[i] - vb[i]);
            if (diff != 0.0 || (va[i] != vb[i])) equal = false;
            max_diff = std::max(max_diff, diff);
        }
        if (nan_mismatch) return {Agreement::Different, path + ": NaN where the other file has a number"};
        if (equal) continue;
        const double rel = max_abs > 0.0 ? max_diff / max_abs : std::numeric_limits<double>::infinity();
        const Agreement ag = rel <= 1e-5 ? Agreement::WithinTolerance : Agreement::Different;
        if (ag > worst || (ag == worst && rel > worst_rel)) {
            worst = ag;
            worst_rel = rel;
            worst_detail = path + ": largest difference " + fmt("%.3g", max_diff) + " (" + fmt("%.3g", rel) +
                           " of its largest magnitude " + fmt("%.3g", max_abs) + ")";
        }
    }
    return {worst, worst_detail};
}

Comparison compare_mesh(const fs::path& a, const fs::path& b) {
    const TriangleMesh ma = read_mesh(a), mb = read_mesh(b);
    if (ma.vertices.size() != mb.vertices.size() || ma.triangles.size() != mb.triangles.size())
        return {Agreement::Different, std::to_string(ma.vertices.size()) + " vertices and " +
                                          std::to_string(ma.triangles.size()) + " triangles against " +
                                          std::to_string(mb.vertices.size()) + " and " +
                                          std::to_string(mb.triangles.size())};
    if (ma.triangles != mb.triangles) return {Agreement::Different, "same counts, different triangles"};
    if (ma.vertices == mb.vertices && ma.normals == mb.normals && ma.vertex_scalars == mb.vertex_scalars)
        return {Agreement::Identical, std::to_string(ma.vertices.size()) + " vertices and " +
                                          std::to_string(ma.triangles.size()) + " triangles, all equal"};
    std::array<float, 3> lo{}, hi{};
    if (!ma.vertices.empty()) lo = hi = ma.vertices[0];
    double moved = 0.0;
    for (std::size_t v = 0; v < ma.vertices.size(); ++v) {
        double d2 = 0.0;
        for (int c = 0; c < 3; ++c) {
            lo[c] = std::min(lo[c], ma.vertices[v][c]);
            hi[c] = std::max(hi[c], ma.vertices[v][c]);
            const double d = static_cast<double>(ma.vertices[v][c]) - mb.vertices[v][c];
            d2 += d * d;
        }
        moved = std::max(moved, std::sqrt(d2));
    }
    const double diag = std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    const double rel = diag > 0.0 ? moved / diag : (moved > 0.0 ? 1.0 : 0.0);
    return {rel <= 1e-6 ? Agreement::WithinTolerance : Agreement::Different,
            "largest vertex displacement " + fmt("%.3g", moved) + " m (" + fmt("%.3g", rel) +
                " of the bounding box diagonal); normals or scalars may differ too"};
}

}  // namespace

Comparison compare_outputs(const fs::path& original, const fs::path& reproduced) {
    const OutputFormat fa = output_format(original), fb = output_format(reproduced);
    if (fa != fb) return {Agreement::Different, "the two files have different formats"};
    switch (fa) {
        case OutputFormat::Png: return compare_png(original, reproduced);
        case OutputFormat::Hdf5: return compare_hdf5(original, reproduced);
        case OutputFormat::Mesh: return compare_mesh(original, reproduced);
    }
    return {Agreement::Different, "unknown format"};
}

}  // namespace pf::kernels
