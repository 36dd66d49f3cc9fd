// ReadOpenPMDParticles: positions with offsets, momentum and weighting, stride, random and box
// selection, on small files written here.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/executor.hpp"
#include "core/validate.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/openpmd_files.hpp"

namespace pf::test {
namespace {
namespace read_openpmd_particles_test {

namespace fs = std::filesystem;
using namespace openpmd_files;

TEST(ReadOpenPMDParticles, PositionsOffsetsMomentumWeighting) {
    TempDir dir;
    auto r = read_particles(particle_file(dir, true, false));
    auto p = r.get<Particles>("particles");
    ASSERT_EQ(p->count(), 100u);
    EXPECT_DOUBLE_EQ(p->position[0][3], 3e-6 + 1e-6);  // position + positionOffset (1000 nm)
    EXPECT_DOUBLE_EQ(p->attributes.at("px").values[3], 3.0);  // 6 per macroparticle / weight 2
    EXPECT_EQ(p->attributes.at("weight").values[3], 2.0);
    EXPECT_DOUBLE_EQ(p->charge, -1.602e-19);
    EXPECT_EQ(std::get<std::int64_t>(r.outputs.at("total")), 100);

    TempDir dir2;
    auto q = read_particles(particle_file(dir2, false, false));
    EXPECT_DOUBLE_EQ(q.get<Particles>("particles")->position[0][3], 3e-6);
    bool warned = false;
    for (const auto& w : q.warnings) warned = warned || w.find("no positionOffset") != std::string::npos;
    EXPECT_TRUE(warned);
}

TEST(ReadOpenPMDParticles, StrideRandomBoxMomentum) {
    TempDir dir;
    const fs::path file = particle_file(dir, false, true);
    auto every = read_particles(file, {{"stride", std::int64_t{7}}}).get<Particles>("particles");
    ASSERT_EQ(every->count(), 15u);
    EXPECT_DOUBLE_EQ(every->position[0][2], 14e-6);
    auto r1 = read_particles(file, {{"random_count", std::int64_t{10}}, {"seed", std::int64_t{3}}}).get<Particles>("particles");
    auto r2 = read_particles(file, {{"random_count", std::int64_t{10}}, {"seed", std::int64_t{3}}}).get<Particles>("particles");
    auto r3 = read_particles(file, {{"random_count", std::int64_t{10}}, {"seed", std::int64_t{4}}}).get<Particles>("particles");
    ASSERT_EQ(r1->count(), 10u);
    EXPECT_EQ(r1->position[0], r2->position[0]);
    EXPECT_NE(r1->position[0], r3->position[0]);
    auto box = read_particles(file, {{"use_box", true}, {"box_min", Vec3{9.5e-6, 0, 0}}, {"box_max", Vec3{20.5e-6, 1, 1}}});
    auto b = box.get<Particles>("particles");
    ASSERT_EQ(b->count(), 11u);
    EXPECT_DOUBLE_EQ(b->position[0].front(), 10e-6);
    bool patch_note = false;
    for (const auto& w : box.warnings) patch_note = patch_note || w.find("1 of 2 particle patches") != std::string::npos;
    EXPECT_TRUE(patch_note);
    auto mom = read_particles(file, {{"use_momentum", true}, {"momentum_min", Vec3{90, -1, -1}}, {"momentum_max", Vec3{1e9, 1, 1}}});
    EXPECT_EQ(mom.get<Particles>("particles")->count(), 10u);  // px = i >= 90
}

}  // namespace read_openpmd_particles_test
}  // namespace
}  // namespace pf::test
