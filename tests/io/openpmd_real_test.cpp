// The real openPMD files in ../shared/data/real (Smilei 3D LWFA, openPMD-example-datasets):
// shapes, units and value ranges as their READMEs state, and the Smilei charge density through
// PotentialFromDensity and Gradient compared with the Ex Smilei wrote.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "io/openpmd/openpmd.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/real_data.hpp"

namespace pf::test {
namespace {
namespace openpmd_real_test {

namespace fs = std::filesystem;

std::pair<double, double> range(const ScalarField3D& f) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t i = 0; i < f.size(); ++i) {
        lo = std::min(lo, f.value(i));
        hi = std::max(hi, f.value(i));
    }
    return {lo, hi};
}

NodeRun mesh(const fs::path& file, std::map<std::string, Value> p) {
    p["file"] = file.string();
    return run_node("ReadOpenPMDMesh", {}, p);
}

TEST(OpenPMDReal, SmileiFieldsInSI) {
    const fs::path f0 = real("smilei/Fields0.h5");
    REQUIRE_FILE(f0);
    NodeRun run = mesh(f0, {{"record", std::string("Rho")}});
    auto rho = run.get<ScalarField3D>("field");
    ASSERT_EQ(rho->grid().dims, (Dims3{321, 49, 49}));
    std::string all;
    for (const auto& w : run.warnings) all += w + "\n";
    EXPECT_NE(all.find("without the NUL terminator"), std::string::npos) << all;  // Smilei's strings
    EXPECT_NEAR(rho->grid().spacing[0], 0.4 * 1.27324e-7, 1e-12);
    EXPECT_NEAR(rho->grid().spacing[1], 2.0 * 1.27324e-7, 1e-12);
    EXPECT_EQ(*rho->dimension(), dimension::charge_density());
    const double nc_e = 2.79093e8;  // Rho's unitSI: C/m^3 per Smilei unit
    auto [lo, hi] = range(*rho);
    EXPECT_NEAR(lo / nc_e, -2.84, 0.01);
    EXPECT_LE(hi, 0.0);
    auto ex = mesh(f0, {{"record", std::string("Ex")}}).get<ScalarField3D>("field");
    auto [elo, ehi] = range(*ex);
    EXPECT_NEAR(elo / 4.01338e12, -0.487, 0.002);
    EXPECT_NEAR(ehi / 4.01338e12, 0.301, 0.002);
    EXPECT_NEAR(ex->grid().origin[0], 0.5 * 0.4 * 1.27324e-7, 1e-12);  // Yee staggering
    auto ey = mesh(f0, {{"record", std::string("Ey")}}).get<ScalarField3D>("field");
    EXPECT_NEAR(range(*ey).first / 4.01338e12, -4.48, 0.01);
    // Fields1: Rho at 136, 272, 408 with the README's minima.
    const double minima[3] = {-0.020, -0.075, -1.84};
    for (int i = 0; i < 3; ++i) {
        auto r = mesh(real("smilei/Fields1.h5"), {{"iteration_index", std::int64_t{i}}});
        EXPECT_EQ(std::get<std::int64_t>(r.outputs.at("iteration")), 136 * (i + 1));
        EXPECT_NEAR(range(*r.get<ScalarField3D>("field")).first / nc_e, minima[i], std::abs(minima[i]) * 0.03);
    }
}

TEST(OpenPMDReal, SmileiTrackedElectrons) {
    const fs::path p = real("smilei/TrackParticlesDisordered_electron.h5");
    REQUIRE_FILE(p);
    auto r = run_node("ReadOpenPMDParticles", {}, {{"file", p.string()}});
    auto e = r.get<Particles>("particles");
    ASSERT_EQ(e->count(), 13242u);
    EXPECT_EQ(std::get<std::int64_t>(r.outputs.at("iteration")), 544);
    EXPECT_NEAR(e->charge, -1.602e-19, 1e-22);
    double pmax = 0;
    for (double v : e->attributes.at("px").values) pmax = std::max(pmax, v);
    EXPECT_NEAR(pmax / 2.73092e-22, 29.1, 0.1);  // m_e c units
    for (double x : e->position[2]) ASSERT_TRUE(std::isfinite(x));
    bool weight_note = false;
    for (const auto& w : r.warnings) weight_note = weight_note || w.find("'weight'") != std::string::npos;
    EXPECT_TRUE(weight_note);
}

TEST(OpenPMDReal, FemmCartesianAndThetaMode) {
    const fs::path p3 = real("openPMD-example-datasets/example-femm-3d.h5");
    const fs::path pt = real("openPMD-example-datasets/example-femm-thetaMode.h5");
    REQUIRE_FILE(p3);
    REQUIRE_FILE(pt);
    auto b = mesh(p3, {{"record", std::string("B")}}).get<VectorField3D>("vector");
    ASSERT_EQ(b->grid().dims, (Dims3{47, 47, 47}));
    EXPECT_DOUBLE_EQ(b->grid().origin[0], -1.15);
    double bzmax = -1, bzmin = 1;
    for (std::size_t i = 0; i < b->size(); ++i) {
        bzmax = std::max(bzmax, b->value(i)[2]);
        bzmin = std::min(bzmin, b->value(i)[2]);
    }
    EXPECT_NEAR(bzmax, 0.0092, 0.0002);
    EXPECT_NEAR(bzmin, -0.0021, 0.0002);
    EXPECT_EQ(*b->dimension(), dimension::magnetic_field());
    auto e = mesh(p3, {{"record", std::string("E")}}).get<VectorField3D>("vector");
    for (std::size_t i = 0; i < e->size(); i += 97) EXPECT_EQ(e->value(i)[0], 0.0);
    // thetaMode: one mode (m = 0): the x-z slice is symmetric in x; Bz on the axis equals the
    // (r = 0) column of the 3D file's... well, of its own data.
    auto slice = mesh(pt, {{"record", std::string("B")}, {"component", std::string("z")}}).get<ScalarField3D>("field");
    ASSERT_EQ(slice->grid().dims, (Dims3{93, 1, 47}));
    for (std::size_t k = 0; k < 47; k += 5)
        EXPECT_NEAR(slice->value(10, 0, k), slice->value(82, 0, k), 1e-12);
    auto vol = mesh(pt, {{"record", std::string("B")}, {"theta_output", std::string("volume")},
                         {"theta_samples", std::int64_t{21}}}).get<VectorField3D>("vector");
    ASSERT_EQ(vol->grid().dims, (Dims3{21, 21, 47}));
}

TEST(OpenPMDReal, SmileiDensityToPotentialToFieldMatchesSmileiEx) {
    const fs::path f0 = real("smilei/Fields0.h5");
    REQUIRE_FILE(f0);
    auto rho = mesh(f0, {{"record", std::string("Rho")}}).get<ScalarField3D>("field");
    auto ex = mesh(f0, {{"record", std::string("Ex")}}).get<ScalarField3D>("field");
    // Smilei ran without ions and with solve_poisson = False: its E comes from the currents only,
    // i.e. from Rho minus the initial electron charge, a uniform ion background of n0 = 0.02 n_c
    // (the whole window is in the density plateau at this time). Add that background back.
    const double background = 0.02 * 2.79093e8;  // C/m^3
    std::vector<double> net(rho->size());
    for (std::size_t i = 0; i < net.size(); ++i) net[i] = rho->value(i) + background;
    auto rho_net = std::make_shared<ScalarField3D>(rho->grid(), std::move(net), "rho_net", "C/m^3");
    rho_net->set_metadata(rho->metadata());
    auto v = run_node("PotentialFromDensity", {{"density", std::shared_ptr<const ScalarField3D>(rho_net)}},
                      {{"precision", std::string("float64")}})
                 .get<ScalarField3D>("potential");
    auto e = run_node("Gradient", {{"field", v}}).get<VectorField3D>("gradient");
    ASSERT_TRUE(e->dimension());
    EXPECT_EQ(*e->dimension(), dimension::electric_field());
    // Compare Ex with Smilei's, which sits half a cell further along x (Yee): average our Ex over
    // samples i and i+1. Two regions: the wake behind the laser (peak |Ey| at i = 211), where the
    // fields are electrostatic and must agree; and ahead of the laser, where Smilei's Ex is zero
    // (nothing reaches there faster than light) but an instantaneous Coulomb solution is not.
    struct Stats {
        double corr, rms_ratio;
    };
    auto compare = [&](std::size_t i0, std::size_t i1) {
        double sab = 0, saa = 0, sbb = 0, sa = 0, sb = 0, n = 0;
        const Grid3& g = rho->grid();
        for (std::size_t i = i0; i < i1; ++i)
            for (std::size_t j = 12; j + 12 < g.dims[1]; ++j)
                for (std::size_t k = 12; k + 12 < g.dims[2]; ++k) {
                    const double a = 0.5 * (e->value(g.index(i, j, k))[0] + e->value(g.index(i + 1, j, k))[0]);
                    const double b = ex->value(i, j, k);
                    sab += a * b, saa += a * a, sbb += b * b, sa += a, sb += b, n += 1;
                }
        return Stats{(sab - sa * sb / n) / std::sqrt((saa - sa * sa / n) * (sbb - sb * sb / n)), std::sqrt(saa / sbb)};
    };
    const Stats wake = compare(40, 160), ahead = compare(260, 320);
    std::printf("Smilei Ex vs -dV/dx from Rho (+ ion background): wake (x samples 40-160): correlation %.3f, RMS "
                "ratio ours/Smilei %.2f; ahead of the laser (260-320): correlation %.3f, RMS ratio %.2f\n",
                wake.corr, wake.rms_ratio, ahead.corr, ahead.rms_ratio);
    EXPECT_GT(wake.corr, 0.85);  // measured 0.927
    EXPECT_GT(wake.rms_ratio, 1.0 / 3.0);
    EXPECT_LT(wake.rms_ratio, 3.0);  // measured 2.24: same sign and order of magnitude
    // Ahead of the laser Smilei has no field (measured ratio 215): the instantaneous Coulomb field
    // of the net charge left behind (electrons expelled through the open side boundaries) is there
    // in ours only. That long-range part also adds to our field in the wake, hence a ratio of 2.
    EXPECT_GT(ahead.rms_ratio, 10.0);
}

}  // namespace openpmd_real_test
}  // namespace
}  // namespace pf::test
