// A small built-in 5 x 7 bitmap font (our own glyphs) for overlay labels: digits, A-Z, a-z and the
// punctuation SI labels need. Unknown characters draw as an outlined box.
#pragma once

#include <array>
#include <cstdint>

namespace pf::render {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;
inline constexpr int kGlyphAdvance = 6;  // glyph + one column of space

// Row r (0 = top) of the glyph: bit 4 is the leftmost pixel.
std::array<std::uint8_t, 7> glyph_rows(char c);

}  // namespace pf::render
