// Kernel spectra kept on disk (kernels/fft/kept_kernel.hpp): what is read back is what was
// written, for that key only; a corrupt, short or long file, or another key, reads as "not kept";
// a potential from a kept spectrum equals the computed one bit for bit, and a corrupt kept file
// only costs the computation.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <filesystem>
#include <fstream>
#include <vector>

#include "kernels/fft/kept_kernel.hpp"
#include "kernels/poisson/poisson.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/scoped_env.hpp"

namespace pf::test {
namespace {
namespace kept_kernel_test {

namespace fs = std::filesystem;

class KeptKernel : public ::testing::Test {
protected:
    fs::path dir = fs::temp_directory_path() / ("pf_kept_kernel_" + std::to_string(::getpid()) + "_" +
                                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::optional<ScopedEnv> env;
    void SetUp() override {
        fs::remove_all(dir);
        env.emplace("PLASMAFLOW_FFTW_WISDOM", dir.string());
    }
    void TearDown() override {
        env.reset();
        fs::remove_all(dir);
    }
};

std::vector<float> samples(std::size_t n, float seed) {
    std::vector<float> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = seed + std::sin(0.37f * static_cast<float>(i));
    return v;
}

std::vector<double> values(const ScalarField3D& f) {
    std::vector<double> v;
    const Dims3 n = f.grid().dims;
    for (std::size_t i = 0; i < n[0]; ++i)
        for (std::size_t j = 0; j < n[1]; ++j)
            for (std::size_t k = 0; k < n[2]; ++k) v.push_back(f.value(i, j, k));
    return v;
}

TEST_F(KeptKernel, ReadsBackWhatWasWrittenForThatKeyOnly) {
    const kept_kernel::Key key{{10, 12, 14}, {1e-7, 2e-7, 1e-7}, 0, 4};
    const auto data = samples(6 * 7 * 8, 1.0f);
    std::vector<float> got(data.size());
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size())) << "nothing kept yet";
    kept_kernel::write(key, data.data(), data.size());
    ASSERT_TRUE(fs::exists(kept_kernel::path_of(key)));
    EXPECT_EQ(kept_kernel::path_of(key).parent_path(), dir);
    ASSERT_TRUE(kept_kernel::read(key, got.data(), got.size()));
    EXPECT_EQ(std::memcmp(got.data(), data.data(), data.size() * 4), 0);
    for (int change = 0; change < 4; ++change) {
        kept_kernel::Key other = key;
        if (change == 0) other.spacing[1] = std::nextafter(2e-7, 1.0);  // one bit of the spacing
        if (change == 1) other.kernel = 1;
        if (change == 2) other.sample_bytes = 8;
        if (change == 3) other.padded[2] = 16;
        std::vector<double> wide(data.size());
        EXPECT_FALSE(kept_kernel::read(other, wide.data(), data.size())) << "another key (change " << change << ")";
    }
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size() - 1)) << "another sample count";
    EXPECT_TRUE(folder(dir).size() == 1) << "no temporary file left behind";
}

TEST_F(KeptKernel, ACorruptShortOrLongFileReadsAsNotKept) {
    const kept_kernel::Key key{{8, 8, 8}, {1.0, 1.0, 1.0}, 0, 4};
    const auto data = samples(5 * 5 * 5, 2.0f);
    std::vector<float> got(data.size());
    const fs::path p = kept_kernel::path_of(key);
    auto rewrite = [&](auto change) {
        kept_kernel::write(key, data.data(), data.size());
        std::string bytes = file_text(p);
        change(bytes);
        write_text(p, bytes);
    };
    rewrite([](std::string& b) { b[b.size() - 7] ^= 0x10; });
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size())) << "a flipped bit in the samples";
    rewrite([](std::string& b) { b.resize(b.size() - 4); });
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size())) << "short";
    rewrite([](std::string& b) { b += "x"; });
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size())) << "long";
    rewrite([](std::string& b) { b[2] = 'X'; });
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size())) << "not our file";
    rewrite([](std::string& b) { b.clear(); });
    EXPECT_FALSE(kept_kernel::read(key, got.data(), got.size())) << "empty";
    kept_kernel::write(key, data.data(), data.size());
    EXPECT_TRUE(kept_kernel::read(key, got.data(), got.size())) << "written again, it reads";
}

TEST_F(KeptKernel, AtMostFourAreKeptTheOldestGoFirst) {
    const auto data = samples(64, 3.0f);
    for (std::size_t i = 0; i < 6; ++i) {
        kept_kernel::write({{6 + 2 * i, 6, 6}, {1.0, 1.0, 1.0}, 0, 4}, data.data(), data.size());
        // Writes in the same clock tick would tie: each file is dated back, older the earlier written.
        fs::last_write_time(kept_kernel::path_of({{6 + 2 * i, 6, 6}, {1.0, 1.0, 1.0}, 0, 4}),
                            fs::file_time_type::clock::now() - std::chrono::seconds(100 - static_cast<int>(i)));
    }
    EXPECT_EQ(folder(dir).size(), kept_kernel::kMaxKeptKernels);
    std::vector<float> got(data.size());
    EXPECT_FALSE(kept_kernel::read({{6, 6, 6}, {1.0, 1.0, 1.0}, 0, 4}, got.data(), got.size()));
    EXPECT_TRUE(kept_kernel::read({{16, 6, 6}, {1.0, 1.0, 1.0}, 0, 4}, got.data(), got.size()));
}

// The potential through the kept spectrum: bit for bit the computed one. The process's own cache
// of two spectra is pushed out by two other grids first, so the third solve reads the file.
TEST_F(KeptKernel, APotentialFromAKeptSpectrumEqualsTheComputedOneAndACorruptFileIsRecomputed) {
    auto rho_of = [](std::size_t n) {
        return make_field({n, n + 1, n + 2}, [](auto i, auto j, auto k) { return std::sin(0.3 * i) * std::cos(0.2 * j) + 0.01 * k; },
                          {1e-7, 1.1e-7, 0.9e-7}, {0, 0, 0});
    };
    poisson::Options measure;
    measure.effort = fft::Effort::Measure;
    poisson::Options estimate;
    const auto rho = rho_of(9);
    const ScalarField3D first = poisson::potential(*rho, measure);  // computes the spectrum, keeps it
    std::size_t kept_files = 0;
    for (const std::string& name : folder(dir)) kept_files += name.rfind("kernel-", 0) == 0;
    ASSERT_EQ(kept_files, 1u);
    auto push_out = [&] {
        poisson::potential(*rho_of(5), estimate);
        poisson::potential(*rho_of(6), estimate);
    };
    push_out();
    const std::vector<double> a = values(first), b = values(poisson::potential(*rho, estimate));
    EXPECT_EQ(a, b) << "bit for bit";
    // What the solve reads is the kept file: a kept spectrum twice the true one doubles V.
    const Dims3 m = poisson::free_padded_dims(rho->grid().dims);
    const kept_kernel::Key key{m, rho->grid().spacing, static_cast<int>(poisson::Kernel::Point), 4};
    std::vector<float> spectrum((m[0] / 2 + 1) * (m[1] / 2 + 1) * (m[2] / 2 + 1));
    ASSERT_TRUE(kept_kernel::read(key, spectrum.data(), spectrum.size()));
    for (float& x : spectrum) x *= 2.0f;
    kept_kernel::write(key, spectrum.data(), spectrum.size());
    push_out();
    const std::vector<double> doubled = values(poisson::potential(*rho, estimate));
    for (std::size_t i = 0; i < a.size(); i += 17) EXPECT_NEAR(doubled[i], 2.0 * a[i], 1e-5 * std::abs(a[i]) + 1e-30);
    for (float& x : spectrum) x *= 0.5f;
    kept_kernel::write(key, spectrum.data(), spectrum.size());
    // A corrupt kept file: computed again, the same potential.
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".bin") {
            std::string bytes = file_text(e.path());
            bytes[bytes.size() / 2] ^= 0x01;
            write_text(e.path(), bytes);
        }
    push_out();
    const std::vector<double> c = values(poisson::potential(*rho, estimate));
    double worst = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        worst = std::max(worst, std::abs(double(a[i]) - double(c[i])));
        largest = std::max(largest, std::abs(double(a[i])));
    }
    EXPECT_LE(worst, 1e-6 * largest) << "the corrupt file was not used";
}

}  // namespace kept_kernel_test
}  // namespace
}  // namespace pf::test
