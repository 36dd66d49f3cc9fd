#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <numeric>
#include <thread>

#include <oneapi/tbb/task_arena.h>

#include "core/validate.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace synthetic_wakefield_test {

constexpr double kE = 1.602176634e-19;
constexpr double kC = 299792458.0;
constexpr double kMe = 9.1093837015e-31;
constexpr double kN0 = 5e24;  // the default density

// A small box (12.2 x 16.2 x 16.2 um) that holds a scaled-down bubble.
std::map<std::string, Value> small(std::map<std::string, Value> extra = {}) {
    std::map<std::string, Value> p{
        {"dims", Int3{61, 81, 81}},          {"box_size", Vec3{61 * 2e-7, 81 * 2e-7, 81 * 2e-7}},
        {"bubble_radius", Vec3{4e-6, 3.6e-6, 3.6e-6}}, {"sheath_thickness", 4e-7},
        {"bunch_size", Vec3{6e-7, 4e-7, 4e-7}}, {"particles_per_species", std::int64_t{20000}},
    };
    for (auto& [k, v] : extra) p[k] = v;
    return p;
}

NodeRun wake(std::map<std::string, Value> extra = {}) { return run_node("SyntheticWakefield", {}, small(std::move(extra))); }

// Geometry of `small()`: box [0, 12.2] x [-8.1, 8.1]^2 um, bubble centred at x = 6.1 um.
constexpr double kLx = 61 * 2e-7, kLt = 81 * 2e-7, kXc = 0.5 * kLx;
constexpr double kRx = 4e-6, kRt = 3.6e-6, kSigma = 4e-7;  // on grid points

std::size_t cell_at(const ScalarField3D& f, double x, double y, double z) {
    const Grid3& g = f.grid();
    auto idx = [&](std::size_t a, double v) {
        return static_cast<std::size_t>(std::llround((v - g.origin[a]) / g.spacing[a]));
    };
    return g.index(idx(0, x), idx(1, y), idx(2, z));
}

double sum(const ScalarField3D& f) {
    double s = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i) s += f.value(i);
    return s;
}

double cell_volume(const ScalarField3D& f) {
    const Vec3& d = f.grid().spacing;
    return d[0] * d[1] * d[2];
}

double weight_sum(const Particles& p) {
    const auto& w = p.attributes.at("weight").values;
    return std::accumulate(w.begin(), w.end(), 0.0);
}
double weight_sum(const Particles& p, std::size_t count) {  // of the first `count`
    const auto& w = p.attributes.at("weight").values;
    return std::accumulate(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(std::min(count, w.size())), 0.0);
}

void expect_same_particles(const Particles& a, const Particles& b) {
    ASSERT_EQ(a.count(), b.count());
    for (int c = 0; c < 3; ++c) EXPECT_TRUE(a.position[c] == b.position[c]);
    for (const auto& [name, attr] : a.attributes) EXPECT_TRUE(attr.values == b.attributes.at(name).values) << name;
}

TEST(SyntheticWakefield, NamesUnitsAndGridMetadata) {
    auto run = wake();
    auto rho = run.get<ScalarField3D>("rho");
    ASSERT_TRUE(rho);
    EXPECT_EQ(rho->name(), "rho");
    EXPECT_EQ(rho->unit(), "C/m^3");
    EXPECT_EQ(rho->precision(), Precision::Float32);
    EXPECT_EQ(rho->grid().dims, (Dims3{61, 81, 81}));
    for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(rho->grid().spacing[a], 2e-7);
    EXPECT_DOUBLE_EQ(rho->grid().origin[0], 1e-7);  // cell centres; the box starts at x = 0
    EXPECT_DOUBLE_EQ(rho->grid().origin[1], -8e-6);  // centred transversally: sample 40 at y = 0
    EXPECT_DOUBLE_EQ(rho->grid().origin[2], -8e-6);

    auto e = run.get<Particles>("electrons");
    auto p = run.get<Particles>("protons");
    ASSERT_TRUE(e && p);
    EXPECT_EQ(e->species, "electron");
    EXPECT_DOUBLE_EQ(e->charge, -kE);
    EXPECT_DOUBLE_EQ(e->mass, kMe);
    EXPECT_EQ(p->species, "proton");
    EXPECT_DOUBLE_EQ(p->charge, kE);
    EXPECT_DOUBLE_EQ(p->mass, 1.67262192369e-27);
    for (const Particles* s : {e.get(), p.get()}) {
        EXPECT_EQ(s->count(), 20000u);
        for (const char* m : {"px", "py", "pz"}) EXPECT_EQ(s->attributes.at(m).unit, "kg m/s");
        EXPECT_EQ(s->attributes.at("weight").values.size(), s->count());
    }
    // lambda_p = 2 pi c sqrt(eps0 m_e / (n e^2)) is about 14.93 um at 5e24 m^-3.
    EXPECT_NEAR(run.number("plasma_wavelength"), 1.4932e-5, 0.001e-5);
    EXPECT_EQ(run.number("bunch_particles"), 10000.0);  // bunch_fraction 0.5
}

TEST(SyntheticWakefield, ChargeIsNeutralFarAwayPositiveInTheBubbleNegativeInSheathAndBunch) {
    auto rho = wake({{"noise", 0.0}, {"neutral_sheath", false}}).get<ScalarField3D>("rho");  // factor 4 as given
    const double en0 = kE * kN0;
    EXPECT_EQ(rho->value(0, 0, 0), 0.0);                         // corner, far from everything
    EXPECT_EQ(rho->value(60, 40, 40), 0.0);  // front of the box, on axis
    EXPECT_NEAR(rho->value(cell_at(*rho, kXc, 0, 0)), en0, 1e-3 * en0);  // bubble centre: ions only
    EXPECT_NEAR(rho->value(cell_at(*rho, kXc + 0.5 * kRx, 1e-6, 0)), en0, 1e-3 * en0);
    // Sheath: on the surface the electron density is n0 (1/2 + factor 4).
    const double sheath = rho->value(cell_at(*rho, kXc, kRt, 0));
    EXPECT_NEAR(sheath, en0 * (1.0 - 4.5), 0.05 * en0);
    EXPECT_LT(rho->value(cell_at(*rho, kXc, 0, -kRt)), -2.0 * en0);
    const double bunch = rho->value(cell_at(*rho, kXc - 0.7 * kRx, 0, 0));  // the default bunch position
    EXPECT_LT(bunch, -5.0 * en0);

    // The minimum lies in the bunch or on the sheath; the maximum is the bare ion density.
    std::size_t lo = 0;
    double hi = -1e300;
    for (std::size_t i = 0; i < rho->size(); ++i) {
        if (rho->value(i) < rho->value(lo)) lo = i;
        hi = std::max(hi, rho->value(i));
    }
    EXPECT_LE(hi, en0 * (1 + 1e-6));
    const Grid3& g = rho->grid();
    const std::size_t i = lo / (g.dims[1] * g.dims[2]), j = lo / g.dims[2] % g.dims[1], k = lo % g.dims[2];
    const double x = g.origin[0] + i * g.spacing[0] - kXc, y = g.origin[1] + j * g.spacing[1],
                 z = g.origin[2] + k * g.spacing[2];
    const double s = std::sqrt(x * x / (kRx * kRx) + (y * y + z * z) / (kRt * kRt));
    const bool in_bunch = std::abs(x + 0.7 * kRx) < 3 * 6e-7 && std::hypot(y, z) < 3 * 4e-7;
    const bool on_sheath = std::abs(s - 1.0) * kRt < 3 * kSigma;
    EXPECT_TRUE(in_bunch || on_sheath) << "min at " << x << ", " << y << ", " << z;
}

TEST(SyntheticWakefield, NoiseHasTheRequestedRmsAndFollowsTheSeed) {
    auto a = wake({{"noise", 0.05}}).get<ScalarField3D>("rho");
    auto b = wake({{"noise", 0.05}, {"seed", std::int64_t{2}}}).get<ScalarField3D>("rho");
    // Far from the bubble rho / (e n0) = -noise * u with u of unit rms and zero mean.
    double s1 = 0.0, s2 = 0.0;
    std::size_t n = 0, differ = 0;
    for (std::size_t i = 0; i < 61; ++i)
        for (std::size_t j = 0; j < 10; ++j)  // y < -6 um: clear of the bubble and its sheath
            for (std::size_t k = 0; k < 81; ++k) {
                const double v = a->value(i, j, k) / (kE * kN0);
                s1 += v;
                s2 += v * v;
                ++n;
                differ += a->value(i, j, k) != b->value(i, j, k);
            }
    EXPECT_NEAR(s1 / n, 0.0, 0.002);
    EXPECT_NEAR(std::sqrt(s2 / n), 0.05, 0.002);
    EXPECT_GT(differ, n * 9 / 10);

    auto quiet1 = wake({{"noise", 0.0}}).get<ScalarField3D>("rho");
    auto quiet2 = wake({{"noise", 0.0}, {"seed", std::int64_t{2}}}).get<ScalarField3D>("rho");
    EXPECT_TRUE(quiet1->samples() == quiet2->samples());  // without noise the seed only moves particles
    auto pa = wake().get<Particles>("protons");
    auto pb = wake({{"seed", std::int64_t{2}}}).get<Particles>("protons");
    EXPECT_FALSE(pa->position[0] == pb->position[0]);
}

TEST(SyntheticWakefield, DeterministicAndIndependentOfThreadCount) {
    NodeRun one, two;
    tbb::task_arena(1).execute([&] { one = wake(); });
    tbb::task_arena(2).execute([&] { two = wake(); });
    auto again = wake();
    EXPECT_TRUE(one.get<ScalarField3D>("rho")->samples() == two.get<ScalarField3D>("rho")->samples());
    EXPECT_TRUE(one.get<ScalarField3D>("rho")->samples() == again.get<ScalarField3D>("rho")->samples());
    for (const char* s : {"electrons", "protons"}) {
        expect_same_particles(*one.get<Particles>(s), *two.get<Particles>(s));
        expect_same_particles(*one.get<Particles>(s), *again.get<Particles>(s));
    }
}

TEST(SyntheticWakefield, Float32IsFloat64Rounded) {
    auto f = wake().get<ScalarField3D>("rho");
    auto d = wake({{"precision", std::string("float64")}}).get<ScalarField3D>("rho");
    ASSERT_EQ(d->precision(), Precision::Float64);
    const auto& fv = std::get<SampleArray<float>>(f->samples());
    const auto& dv = std::get<SampleArray<double>>(d->samples());
    ASSERT_EQ(fv.size(), dv.size());
    std::size_t bad = 0;
    for (std::size_t i = 0; i < fv.size(); ++i) bad += fv[i] != static_cast<float>(dv[i]);
    EXPECT_EQ(bad, 0u);
}

TEST(SyntheticWakefield, ProtonWeightsMatchTheIonContentAndFillTheBoxUniformly) {
    auto p = wake({{"particles_per_species", std::int64_t{40000}}}).get<Particles>("protons");
    const double volume = kLx * kLt * kLt;
    EXPECT_NEAR(weight_sum(*p), kN0 * volume, 0.01 * kN0 * volume);
    std::size_t front = 0;  // x > Lx / 2: binomial, 3 sigma = 300 of 40000
    for (double x : p->position[0]) front += x > 0.5 * kLx;
    EXPECT_NEAR(static_cast<double>(front), 20000.0, 300.0);
    // Thermal: rms momentum sqrt(m_p k T) at 10 eV.
    double s2 = 0.0;
    for (double v : p->attributes.at("py").values) s2 += v * v;
    EXPECT_NEAR(std::sqrt(s2 / p->count()), std::sqrt(1.67262192369e-27 * 10 * kE), 0.03 * std::sqrt(1.67262192369e-27 * 10 * kE));
}

TEST(SyntheticWakefield, BunchWeightsMatchTheBunchChargeOnTheGrid) {
    auto with = wake({{"noise", 0.0}, {"sheath_density_factor", 0.0}});
    auto without = wake({{"noise", 0.0}, {"sheath_density_factor", 0.0}, {"bunch_charge", 0.0}});
    auto rho1 = with.get<ScalarField3D>("rho");
    auto rho0 = without.get<ScalarField3D>("rho");
    const double grid_electrons = (sum(*rho0) - sum(*rho1)) / kE * cell_volume(*rho1);
    auto e = with.get<Particles>("electrons");
    EXPECT_EQ(with.number("bunch_particles"), 20000.0);  // no sheath: every electron is in the bunch
    EXPECT_NEAR(grid_electrons, 50e-12 / kE, 0.01 * 50e-12 / kE);
    EXPECT_NEAR(weight_sum(*e), grid_electrons, 0.01 * grid_electrons);
    EXPECT_EQ(without.get<Particles>("electrons")->count(), 0u);  // nothing to sample
    EXPECT_EQ(without.number("bunch_particles"), 0.0);
}

TEST(SyntheticWakefield, SheathWeightsMatchTheSheathOnTheGridAndTheBubbleIsEmpty) {
    auto sheath = wake({{"noise", 0.0}, {"bunch_charge", 0.0}});
    auto bare = wake({{"noise", 0.0}, {"bunch_charge", 0.0}, {"sheath_density_factor", 0.0}});
    auto rho_s = sheath.get<ScalarField3D>("rho");
    auto rho_b = bare.get<ScalarField3D>("rho");
    const double dv = cell_volume(*rho_s);
    // Without sheath and bunch, the net charge is the missing electrons of the bubble.
    const double bubble_volume = 4.0 / 3.0 * std::numbers::pi * kRx * kRt * kRt;
    EXPECT_NEAR(sum(*rho_b) * dv / (kE * kN0), bubble_volume, 0.02 * bubble_volume);
    const double grid_electrons = (sum(*rho_b) - sum(*rho_s)) / kE * dv;
    EXPECT_NEAR(weight_sum(*sheath.get<Particles>("electrons")), grid_electrons, 0.02 * grid_electrons);
    EXPECT_EQ(sheath.number("bunch_particles"), 0.0);
}

TEST(SyntheticWakefield, ElectronMomentaRelativisticBunchAndSubRelativisticSheath) {
    auto run = wake();
    auto e = run.get<Particles>("electrons");
    const auto nb = static_cast<std::size_t>(run.number("bunch_particles"));
    ASSERT_EQ(nb, 10000u);
    const auto& px = e->attributes.at("px").values;
    const auto& py = e->attributes.at("py").values;
    const auto& pz = e->attributes.at("pz").values;
    const double mc = kMe * kC;
    double gsum = 0.0, g2 = 0.0;
    std::size_t forward = 0;
    for (std::size_t i = 0; i < nb; ++i) {
        const double u2 = (px[i] * px[i] + py[i] * py[i] + pz[i] * pz[i]) / (mc * mc);
        const double gamma = std::sqrt(1.0 + u2);
        gsum += gamma;
        g2 += gamma * gamma;
        forward += px[i] > 0 && std::abs(py[i]) < 0.02 * px[i] && std::abs(pz[i]) < 0.02 * px[i];
    }
    const double mean = gsum / nb, rms = std::sqrt(g2 / nb - mean * mean);
    EXPECT_NEAR(mean, 100.0, 1.0);
    EXPECT_NEAR(rms / (mean - 1.0), 0.05, 0.005);  // energy_spread
    EXPECT_EQ(forward, nb);
    double sg = 0.0;
    for (std::size_t i = nb; i < e->count(); ++i)
        sg += std::sqrt(1.0 + (px[i] * px[i] + py[i] * py[i] + pz[i] * pz[i]) / (mc * mc));
    EXPECT_LT(sg / static_cast<double>(e->count() - nb), 1.2);
    EXPECT_GT(sg / static_cast<double>(e->count() - nb), 1.01);
    // Bunch and sheath electrons have their own weights: bunch ones add up to 50 pC.
    EXPECT_NEAR(weight_sum(*e, nb) * kE, 50e-12, 0.5e-12);
}

TEST(SyntheticWakefield, ParticlesLieInTheBoxAndWhereTheirDensityIs) {
    auto run = wake();
    const Vec3 lo{0, -0.5 * kLt, -0.5 * kLt}, hi{kLx, 0.5 * kLt, 0.5 * kLt};
    for (const char* s : {"electrons", "protons"}) {
        auto p = run.get<Particles>(s);
        for (int a = 0; a < 3; ++a)
            for (double x : p->position[a]) {
                ASSERT_GE(x, lo[a]) << s;
                ASSERT_LE(x, hi[a]) << s;
            }
    }
    auto e = run.get<Particles>("electrons");
    const auto nb = static_cast<std::size_t>(run.number("bunch_particles"));
    double bx = 0.0;
    for (std::size_t i = 0; i < nb; ++i) bx += e->position[0][i];
    EXPECT_NEAR(bx / nb, kXc - 0.7 * kRx, 0.05e-6);
    for (std::size_t i = nb; i < e->count(); ++i) {
        const double x = e->position[0][i] - kXc, y = e->position[1][i], z = e->position[2][i];
        const double s = std::sqrt(x * x / (kRx * kRx) + (y * y + z * z) / (kRt * kRt));
        ASSERT_LT(std::abs(s - 1.0) * kRt, 5.5 * kSigma) << i;  // the sheath is cut at 5 sigma
    }
}

TEST(SyntheticWakefield, NoNaNEvenAtTheEdgesOfTheRanges) {
    auto run = wake({{"noise", 0.5}, {"bunch_gamma", 1.0}, {"bunch_energy_spread", 0.5}, {"ion_temperature", 0.0},
                     {"bunch_position", -1.0}, {"bunch_divergence", 0.5}, {"precision", std::string("float64")}});
    auto rho = run.get<ScalarField3D>("rho");
    for (std::size_t i = 0; i < rho->size(); ++i) ASSERT_TRUE(std::isfinite(rho->value(i))) << i;
    for (const char* s : {"electrons", "protons"}) {
        auto p = run.get<Particles>(s);
        for (int a = 0; a < 3; ++a)
            for (double x : p->position[a]) ASSERT_TRUE(std::isfinite(x)) << s;
        for (const auto& [name, attr] : p->attributes)
            for (double x : attr.values) ASSERT_TRUE(std::isfinite(x)) << s << " " << name;
    }
    auto empty = wake({{"particles_per_species", std::int64_t{0}}});
    EXPECT_EQ(empty.get<Particles>("electrons")->count(), 0u);
    EXPECT_EQ(empty.get<Particles>("protons")->count(), 0u);
    EXPECT_TRUE(empty.get<ScalarField3D>("rho"));
}

void expect_error_on(std::map<std::string, Value> params, const std::string& key, const std::string& text) {
    try {
        wake(std::move(params));
        FAIL() << "no error for " << key;
    } catch (const UserError& e) {
        EXPECT_EQ(e.code(), ErrorCode::BadParameter);
        EXPECT_NE(e.format().find("parameter '" + key + "'"), std::string::npos) << e.format();
        EXPECT_NE(e.format().find(text), std::string::npos) << e.format();
    }
}

TEST(SyntheticWakefield, ParameterErrorsNameTheParameter) {
    expect_error_on({{"bubble_radius", Vec3{5.5e-6, 3.6e-6, 3.6e-6}}}, "bubble_radius", "along x");
    expect_error_on({{"bubble_radius", Vec3{4e-6, 3.6e-6, 7.5e-6}}}, "bubble_radius", "along z");
    expect_error_on({{"sheath_thickness", 1e-6}}, "sheath_thickness", "quarter");
    expect_error_on({{"particles_per_species", std::int64_t{30'000'000}}}, "particles_per_species", "50000000");
    expect_error_on({{"dims", Int3{2048, 2048, 2048}}, {"box_size", Vec3{2048e-8, 2048e-8, 2048e-8}}}, "dims", "16 GiB");
    EXPECT_THROW(wake({{"dims", Int3{1, 81, 81}}}), UserError);          // below the declared range
    EXPECT_THROW(wake({{"density", 1e31}}), UserError);
    EXPECT_THROW(wake({{"precision", std::string("float16")}}), UserError);
}

TEST(SyntheticWakefield, WarnsOnlyWhenTheSheathIsThinnerThanACell) {
    EXPECT_TRUE(wake().warnings.empty());
    auto thin = wake({{"sheath_thickness", 1e-7}});
    ASSERT_EQ(thin.warnings.size(), 1u);
    EXPECT_NE(thin.warnings[0].find("under-resolved"), std::string::npos) << thin.warnings[0];
    // The smallest sensible set-up: 24^3 cells of 0.1 um, a 0.6 um bubble, a one-cell sheath.
    auto tiny = run_node("SyntheticWakefield", {},
                         {{"dims", Int3{24, 24, 24}}, {"box_size", Vec3{2.4e-6, 2.4e-6, 2.4e-6}},
                          {"bubble_radius", Vec3{6e-7, 6e-7, 6e-7}},
                          {"sheath_thickness", 1e-7}, {"particles_per_species", std::int64_t{64}}});
    EXPECT_TRUE(tiny.warnings.empty());
    EXPECT_EQ(tiny.get<Particles>("electrons")->count(), 64u);
}

TEST(SyntheticWakefield, DefaultsDescribeThePapersGridAndFitTheBox) {
    const NodeType* t = registry().find("SyntheticWakefield");
    ASSERT_TRUE(t);
    EXPECT_EQ(std::get<Int3>(t->decl.find_param("dims")->default_value), (Int3{241, 401, 401}));
    EXPECT_EQ(t->decl.find_param("box_size")->unit, "m");
    EXPECT_EQ(t->decl.find_param("density")->unit, "m^-3");
    kernels::WakefieldParams defaults;  // the kernel's defaults are the node's
    EXPECT_FALSE(kernels::check_wakefield(defaults).has_value());
    EXPECT_EQ(std::get<Vec3>(t->decl.find_param("bubble_radius")->default_value), defaults.bubble_radius);
    const Vec3 box = std::get<Vec3>(t->decl.find_param("box_size")->default_value);
    for (std::size_t a = 0; a < 3; ++a)  // the default box holds the paper's grid of 0.1 um cells
        EXPECT_NEAR(box[a] / static_cast<double>(defaults.dims[a]), defaults.cell_size[a], 1e-18);
    // The bubble is about half a plasma wavelength long.
    EXPECT_NEAR(defaults.bubble_radius[0], 0.5 * kernels::plasma_wavelength(defaults.density), 1e-6);
}

// Progress comes from the calling thread only, grows to 1, and cancellation stops the node.
class Recorder : public NodeObserver {
public:
    void progress(double f) override {
        if (std::this_thread::get_id() != caller) other_thread = true;
        fractions.push_back(f);
    }
    void warning(const std::string&) override {}
    std::thread::id caller = std::this_thread::get_id();
    bool other_thread = false;
    std::vector<double> fractions;
};

TEST(SyntheticWakefield, ReportsProgressFromTheCallingThreadAndHonoursCancel) {
    const NodeType* t = registry().find("SyntheticWakefield");
    NodeInstance inst{"w", "SyntheticWakefield", small()};
    ValueMap params, inputs;
    for (const auto& pd : t->decl.params) params[pd.key] = literal_param_value(inst, pd);
    for (bool cancel : {false, true}) {
        Recorder rec;
        std::atomic<bool> flag{cancel};
        ValueMap outputs;
        ComputeContext ctx(t->decl, "w", inputs, params, outputs, &flag, &rec, {}, {});
        if (cancel) {
            EXPECT_THROW(t->compute(ctx), Cancelled);
            EXPECT_TRUE(outputs.empty());
            continue;
        }
        t->compute(ctx);
        EXPECT_FALSE(rec.other_thread);
        ASSERT_GT(rec.fractions.size(), 10u);
        EXPECT_TRUE(std::is_sorted(rec.fractions.begin(), rec.fractions.end()));
        EXPECT_NEAR(rec.fractions.back(), 1.0, 1e-12);
    }
}

}  // namespace synthetic_wakefield_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace synthetic_wakefield_test {

// A real wake is neutral: the sheath holds the electrons the bubble lost, so the net charge is
// the injected bunch's; without neutral_sheath it is whatever sheath_density_factor makes it.
TEST(SyntheticWakefield, NeutralSheathLeavesOnlyTheBunchAsNetCharge) {
    const std::map<std::string, Value> small{{"dims", Int3{61, 101, 101}}, {"noise", 0.0},
                                             {"particles_per_species", std::int64_t{0}}};
    auto net_charge = [&](std::map<std::string, Value> extra) {
        extra.insert(small.begin(), small.end());
        auto rho = run_node("SyntheticWakefield", {}, extra).get<ScalarField3D>("rho");
        const Vec3& h = rho->grid().spacing;
        double q = 0;
        for (std::size_t i = 0; i < rho->size(); ++i) q += rho->value(i);
        return q * h[0] * h[1] * h[2];
    };
    const double bunch = 50e-12;
    EXPECT_NEAR(net_charge({}), -bunch, 0.1 * bunch);
    EXPECT_NEAR(net_charge({{"bunch_charge", 0.0}}), 0.0, 0.1 * bunch);
    EXPECT_LT(net_charge({{"neutral_sheath", false}, {"sheath_density_factor", 8.0}}), -5 * bunch);
}

}  // namespace synthetic_wakefield_test
}  // namespace
}  // namespace pf::test
