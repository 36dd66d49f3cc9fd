// The record a first picture of an openPMD iteration shows (io/openpmd/openpmd_picture.hpp):
// charge density by name, then by dimension, then |E|, then |B|, then the first record that is not
// constant; the choice said with its reason; requests checked against what exists.
#include <gtest/gtest.h>

#include "core/errors.hpp"
#include "io/openpmd/openpmd_picture.hpp"

namespace pf::opmd {
namespace {
namespace openpmd_picture_test {

MeshInfo record(const std::string& name, std::optional<UnitDimension> dim, bool scalar = true, bool constant = false) {
    MeshInfo m;
    m.name = name;
    m.scalar = scalar;
    m.dimension = dim;
    for (const char* c : scalar ? std::vector<const char*>{""} : std::vector<const char*>{"x", "y", "z"}) {
        ComponentInfo ci;
        ci.name = c;
        ci.constant = constant;
        m.components.push_back(ci);
    }
    return m;
}

TEST(OpenPMDPicture, ChargeDensityFirstByNameThenByDimension) {
    const auto e = record("E", dimension::electric_field(), false);
    auto c = choose_picture_record({e, record("J", dimension::current_density(), false), record("rho_electrons", dimension::charge_density()),
                                    record("rho", dimension::charge_density())},
                                   "", "f.h5");
    EXPECT_EQ(c.record, "rho");
    EXPECT_FALSE(c.magnitude);
    EXPECT_NE(c.reason.find("rho: the charge density (4 records: E, J, rho_electrons, rho)"), std::string::npos) << c.reason;
    c = choose_picture_record({e, record("rho_electrons", dimension::charge_density())}, "", "f.h5");
    EXPECT_EQ(c.record, "rho_electrons");
    EXPECT_NE(c.reason.find("a charge density (C/m^3)"), std::string::npos) << c.reason;
}

TEST(OpenPMDPicture, ThenTheElectricThenTheMagneticFieldsMagnitude) {
    auto c = choose_picture_record({record("B", dimension::magnetic_field(), false), record("Efield", dimension::electric_field(), false)},
                                   "", "f.h5");
    EXPECT_EQ(c.record, "Efield");  // by dimension, whatever its name
    EXPECT_TRUE(c.magnitude);
    EXPECT_EQ(c.reason.rfind("|Efield|: the electric field's magnitude", 0), 0u) << c.reason;
    c = choose_picture_record({record("B", dimension::magnetic_field(), false), record("E", dimension::electric_field(), false, true)},
                              "", "f.h5");
    EXPECT_EQ(c.record, "B");  // a constant E shows nothing
    EXPECT_NE(c.reason.find("constant, passed over: E"), std::string::npos) << c.reason;
    // Neither: the first record that is not constant; a scalar stays a scalar.
    c = choose_picture_record({record("T", std::nullopt, true, true), record("n", std::nullopt), record("m", std::nullopt)}, "", "f.h5");
    EXPECT_EQ(c.record, "n");
    EXPECT_FALSE(c.magnitude);
}

TEST(OpenPMDPicture, RequestsAreCheckedAndEverythingConstantIsAnError) {
    const std::vector<MeshInfo> meshes{record("E", dimension::electric_field(), false), record("rho", dimension::charge_density())};
    auto c = choose_picture_record(meshes, "E/y", "f.h5");
    EXPECT_EQ(c.record, "E");
    EXPECT_EQ(c.component, "y");
    EXPECT_FALSE(c.magnitude);
    c = choose_picture_record(meshes, "E", "f.h5");
    EXPECT_TRUE(c.magnitude);
    auto message = [&](const std::vector<MeshInfo>& m, const std::string& req) {
        try {
            choose_picture_record(m, req, "f.h5");
        } catch (const UserError& e) {
            EXPECT_EQ(e.code(), ErrorCode::BadParameter);
            return e.format();
        }
        return std::string("no error");
    };
    EXPECT_NE(message(meshes, "B").find("no mesh record 'B' (2 records: E, rho)"), std::string::npos);
    EXPECT_NE(message(meshes, "E/r").find("no component 'r' (components: x, y, z)"), std::string::npos);
    EXPECT_NE(message(meshes, "rho/x").find("scalar record"), std::string::npos);
    const std::string all = message({record("E", dimension::electric_field(), false, true)}, "");
    EXPECT_NE(all.find("every mesh record is constant"), std::string::npos) << all;
    EXPECT_NE(all.find("f.h5"), std::string::npos) << all;
    EXPECT_NE(message({}, "").find("no mesh records"), std::string::npos);
}

}  // namespace openpmd_picture_test
}  // namespace
}  // namespace pf::opmd
