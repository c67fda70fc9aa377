// Helpers shared by the Bsdf tests (bsdf_*_test.cpp): directions in degrees, the
// T and R sample flags, published-digit checks and shared files that may be absent.
#pragma once

#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

#include "bsdf_test_data.h"

namespace bsdf_test {

using namespace bsdf;

inline constexpr double kDeg = kPi / 180;
inline Vec3 vec(double t, double p, int side = 1) { return direction_from_angles(t * kDeg, p * kDeg, side); }
inline constexpr unsigned kT = kSampleAll & ~kSampleR, kR = kSampleAll & ~kSampleT;

// |a - b| below half a unit in the last published digit.
inline void check_published(double got, double published, int decimals) {
    CAPTURE(got);
    CAPTURE(published);
    CHECK(std::fabs(got - published) <= 0.5 * std::pow(10.0, -decimals) + 1e-12);
}

inline bool load(const std::string& rel, BsdfDocument& doc) {
    const auto p = testdata::shared_or_skip(rel);
    if (p) doc = read_bsdf_document(*p);
    return p.has_value();
}

}  // namespace bsdf_test
