// Helpers shared by the bsdfplot tests (bsdfplot_*_test.cpp): degrees, and a colour
// as the 0xAARRGGBB pixel an 8-bit PNG stores.
#pragma once

#include <cmath>
#include <cstdint>

#include <bsdfplot/colormap.h>
#include <libreduce/bsdf/bsdf.h>

namespace bsdfplot_test {

inline constexpr double kDeg = bsdf::kPi / 180;

inline std::uint32_t packed(bsdfplot::Rgb c) {
    auto byte = [](double v) { return std::uint32_t(std::lround(v * 255)); };
    return 0xff000000u | byte(c.r) << 16 | byte(c.g) << 8 | byte(c.b);
}

}  // namespace bsdfplot_test
