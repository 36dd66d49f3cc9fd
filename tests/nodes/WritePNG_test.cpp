#include <gtest/gtest.h>

#include <fstream>

#include "io/png/png_io.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace write_png_test {

namespace fs = std::filesystem;

std::shared_ptr<const Image> gradient(std::size_t w, std::size_t h) {
    auto img = std::make_shared<Image>();
    img->width = w, img->height = h;
    img->rgba.resize(w * h * 4);
    for (std::size_t i = 0; i < img->rgba.size(); ++i) img->rgba[i] = static_cast<std::uint8_t>((i * 37) % 256);
    return img;
}

TEST(WritePNG, RoundTripsBitExactly) {
    TempDir dir;
    const auto img = gradient(17, 5);
    auto run = run_node("WritePNG", {{"image", img}}, {{"file", (dir / "a.png").string()}});
    EXPECT_EQ(std::get<std::string>(run.outputs.at("file")), fs::absolute(dir / "a.png").string());
    const Image back = render::read_png(dir / "a.png");
    EXPECT_EQ(back.width, 17u);
    EXPECT_EQ(back.height, 5u);
    EXPECT_EQ(back.rgba, img->rgba);
    // Relative paths land in the output folder; nothing but the PNG is left there.
    run_node("WritePNG", {{"image", img}}, {{"file", std::string("sub/b.png")}}, {}, dir.path());
    EXPECT_TRUE(fs::exists(dir / "sub/b.png"));
    std::size_t files = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir.path())) files += e.is_regular_file();
    EXPECT_EQ(files, 2u);
}

TEST(WritePNG, FailureKeepsTheOldFileAndNamesTheParameter) {
    TempDir dir;
    const fs::path file = dir / "keep.png";
    std::ofstream(file) << "old";
    auto bad = std::make_shared<Image>();
    bad->width = 4, bad->height = 4;  // no pixels
    const std::string text = error_of([&] { run_node("WritePNG", {{"image", std::shared_ptr<const Image>(bad)}}, {{"file", file.string()}}); },
                                      ErrorCode::BadInput);
    EXPECT_NE(text.find("input 'image'"), std::string::npos) << text;
    std::ifstream in(file);
    std::string content;
    in >> content;
    EXPECT_EQ(content, "old");
    const std::string folder = error_of([&] { run_node("WritePNG", {{"image", gradient(2, 2)}}, {{"file", dir.path().string()}}); },
                                        ErrorCode::WriteFailed);
    expect_names(folder, "file", dir.path());
    const fs::path blocked = dir / "keep.png" / "x.png";  // a file where the folder should be
    const std::string nested = error_of([&] { run_node("WritePNG", {{"image", gradient(2, 2)}}, {{"file", blocked.string()}}); },
                                        ErrorCode::WriteFailed);
    EXPECT_NE(nested.find("parameter 'file'"), std::string::npos) << nested;
}

}  // namespace write_png_test
}  // namespace
}  // namespace pf::test
