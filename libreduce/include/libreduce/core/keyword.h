// Keyword comparison of BSDF XML text (element text, basis and unit names):
// case-insensitive and without trimming, as Radiance's library compares them
// (spec/README.md; xml-format.md). Never pad or trim before comparing.
#pragma once

#include <cctype>
#include <string_view>

namespace bsdf {

inline bool keyword_equals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

}  // namespace bsdf
