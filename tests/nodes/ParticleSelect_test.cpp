#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace particle_select_test {

constexpr double kMe = 9.1093837015e-31;  // kg
constexpr double kC = 299792458.0;        // m/s

// Ten electrons along x (i um), weight i, px = i * m c (so gamma = sqrt(1 + i^2)).
std::shared_ptr<Particles> electrons(std::size_t n = 10) {
    auto p = std::make_shared<Particles>();
    p->species = "electron";
    p->charge = -1.602176634e-19;
    p->mass = kMe;
    for (std::size_t i = 0; i < n; ++i) {
        p->position[0].push_back(1e-6 * static_cast<double>(i));
        p->position[1].push_back(0.0);
        p->position[2].push_back(-1e-6 * static_cast<double>(i));
    }
    auto& a = p->attributes;
    a["weight"] = {{}, ""};
    a["px"] = {{}, "kg m/s"};
    a["py"] = {std::vector<double>(n, 0.0), "kg m/s"};
    a["pz"] = {std::vector<double>(n, 0.0), "kg m/s"};
    for (std::size_t i = 0; i < n; ++i) {
        a["weight"].values.push_back(static_cast<double>(i));
        a["px"].values.push_back(static_cast<double>(i) * kMe * kC);
    }
    return p;
}

Value value(std::shared_ptr<Particles> p) { return std::shared_ptr<const Particles>(std::move(p)); }

NodeRun select(std::shared_ptr<Particles> p, std::map<std::string, Value> params) {
    return run_node("ParticleSelect", {{"particles", value(std::move(p))}}, std::move(params));
}

std::vector<double> weights(const NodeRun& r) { return r.get<Particles>("particles")->attributes.at("weight").values; }

TEST(ParticleSelect, DefaultsKeepEverything) {
    auto in = electrons();
    auto run = select(in, {});
    EXPECT_EQ(run.number("count"), 10);
    const auto out = run.get<Particles>("particles");
    EXPECT_EQ(out->species, "electron");
    EXPECT_EQ(out->charge, in->charge);
    EXPECT_EQ(out->mass, in->mass);
    EXPECT_EQ(out->position, in->position);
    EXPECT_EQ(out->attributes.at("px").values, in->attributes.at("px").values);
    EXPECT_EQ(out->attributes.at("px").unit, "kg m/s");
    EXPECT_TRUE(run.warnings.empty());
}

TEST(ParticleSelect, BoxKeepsTheParticlesInsideInclusive) {
    auto run = select(electrons(), {{"use_box", true}, {"box_min", Vec3{2e-6, -1, -5e-6}}, {"box_max", Vec3{6e-6, 1, 1}}});
    EXPECT_EQ(run.number("count"), 4);  // x in [2, 6] um and z >= -5 um: 2..5
    EXPECT_EQ(weights(run), (std::vector<double>{2, 3, 4, 5}));
    const auto out = run.get<Particles>("particles");
    EXPECT_EQ(out->position[2], (std::vector<double>{-1e-6 * 2, -1e-6 * 3, -1e-6 * 4, -1e-6 * 5}));
    // The box is ignored unless use_box.
    EXPECT_EQ(select(electrons(), {{"box_min", Vec3{2, 2, 2}}, {"box_max", Vec3{3, 3, 3}}}).number("count"), 10);
    const auto text = error_of([&] {
        select(electrons(), {{"use_box", true}, {"box_min", Vec3{0, 2, 0}}, {"box_max", Vec3{1, 1, 1}}});
    }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'box_min'"), std::string::npos) << text;
}

TEST(ParticleSelect, AttributeRangesAreInclusive) {
    EXPECT_EQ(weights(select(electrons(), {{"attribute", std::string("weight")}, {"min", 3.0}, {"max", 6.0}})),
              (std::vector<double>{3, 4, 5, 6}));
    EXPECT_EQ(weights(select(electrons(), {{"attribute", std::string("px")}, {"min", 7.5 * kMe * kC}})),
              (std::vector<double>{8, 9}));
    EXPECT_EQ(weights(select(electrons(), {{"attribute", std::string("z")}, {"max", -8e-6}})),
              (std::vector<double>{8, 9}));
    EXPECT_EQ(weights(select(electrons(), {{"attribute", std::string("gamma")}, {"min", 3.0}, {"max", 4.2}})),
              (std::vector<double>{3, 4}));  // sqrt(10) = 3.16, sqrt(17) = 4.12
    const auto text = error_of([&] { select(electrons(), {{"attribute", std::string("weight")}, {"min", 2.0}, {"max", 1.0}}); },
                               ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'min'"), std::string::npos) << text;
}

TEST(ParticleSelect, EnergyOfARelativisticElectron) {
    auto p = electrons(3);
    const double gamma = 100.0;
    p->attributes["px"].values = {0.0, std::sqrt(gamma * gamma - 1.0) * kMe * kC, 1e-3 * kMe * kC};
    const double mc2 = kMe * kC * kC;  // 8.187e-14 J = 0.511 MeV
    const double e = (gamma - 1.0) * mc2;  // 8.105e-12 J = 50.1 MeV
    auto run = select(p, {{"attribute", std::string("energy")}, {"min", e * (1 - 1e-12)}, {"max", e * (1 + 1e-12)}});
    EXPECT_EQ(weights(run), (std::vector<double>{1}));
    // The slow one is accurate too (gamma - 1 = 5e-7 would lose 7 digits to cancellation in double);
    // the reference is computed in long double.
    const double slow = static_cast<double>((std::sqrt(1.0L + 1e-6L) - 1.0L) * static_cast<long double>(mc2));
    run = select(p, {{"attribute", std::string("energy")}, {"min", slow * (1 - 1e-9)}, {"max", slow * (1 + 1e-9)}});
    EXPECT_EQ(weights(run), (std::vector<double>{2}));
    run = select(p, {{"attribute", std::string("energy")}, {"max", 0.0}});
    EXPECT_EQ(weights(run), (std::vector<double>{0}));
}

TEST(ParticleSelect, EveryKthAfterTheOtherFilters) {
    EXPECT_EQ(weights(select(electrons(), {{"every", std::int64_t{3}}})), (std::vector<double>{0, 3, 6, 9}));
    EXPECT_EQ(weights(select(electrons(), {{"every", std::int64_t{2}}, {"attribute", std::string("weight")}, {"min", 5.0}})),
              (std::vector<double>{5, 7, 9}));
    EXPECT_EQ(select(electrons(), {{"every", std::int64_t{100}}}).number("count"), 1);
    error_of([&] { select(electrons(), {{"every", std::int64_t{0}}}); }, ErrorCode::BadParameter);
}

TEST(ParticleSelect, ASpeciesMismatchKeepsNoneWithAWarning) {
    auto run = select(electrons(), {{"species", std::string("proton")}});
    EXPECT_EQ(run.number("count"), 0);
    EXPECT_EQ(run.get<Particles>("particles")->count(), 0u);
    EXPECT_EQ(run.get<Particles>("particles")->attributes.at("weight").values.size(), 0u);
    ASSERT_EQ(run.warnings.size(), 1u);
    EXPECT_NE(run.warnings[0].find("'proton'"), std::string::npos) << run.warnings[0];
    EXPECT_NE(run.warnings[0].find("'electron'"), std::string::npos) << run.warnings[0];
    run = select(electrons(), {{"species", std::string("electron")}});
    EXPECT_EQ(run.number("count"), 10);
    EXPECT_TRUE(run.warnings.empty());
}

TEST(ParticleSelect, AMissingAttributeIsAnErrorListingTheAvailableOnes) {
    auto text = error_of([&] { select(electrons(), {{"attribute", std::string("ux")}}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'attribute'"), std::string::npos) << text;
    EXPECT_NE(text.find("no attribute 'ux'"), std::string::npos) << text;
    EXPECT_NE(text.find("x, y, z, px, py, pz, weight, gamma, energy"), std::string::npos) << text;
    // Energy needs the mass and all three momenta.
    auto massless = electrons();
    massless->mass = 0;
    text = error_of([&] { select(massless, {{"attribute", std::string("energy")}}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("needs the particle mass"), std::string::npos) << text;
    auto no_pz = electrons();
    no_pz->attributes.erase("pz");
    text = error_of([&] { select(no_pz, {{"attribute", std::string("gamma")}}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("missing: pz"), std::string::npos) << text;
}

TEST(ParticleSelect, EmptyAndInconsistentInputs) {
    auto run = select(electrons(0), {{"attribute", std::string("energy")}, {"min", 1.0}, {"use_box", true}});
    EXPECT_EQ(run.number("count"), 0);
    EXPECT_EQ(run.get<Particles>("particles")->species, "electron");
    auto bad = electrons();
    bad->attributes["weight"].values.pop_back();
    const auto text = error_of([&] { select(bad, {}); }, ErrorCode::BadInput);
    EXPECT_NE(text.find("input 'particles'"), std::string::npos) << text;
    EXPECT_NE(text.find("'weight' has 9 values for 10 particles"), std::string::npos) << text;
}

}  // namespace particle_select_test
}  // namespace
}  // namespace pf::test
