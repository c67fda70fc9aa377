// Helpers shared by the genbsdf end-to-end tests (genbsdf_*_test.cpp): test
// data paths, a Lambertian plate, Klems totals and the checkBSDF-style read-back.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

#include "run_tool.h"

namespace genbsdf_test {

// Files from ../shared/data, copied into tests/data (xml/ is tests/data/bsdf/)
// so the suite runs without the shared folder.
inline std::string shared(const std::string& name) {
    const std::string local = name.rfind("xml/", 0) == 0 ? "bsdf/" + name.substr(4) : name;
    return std::string(FASTBSDF_TEST_DATA) + "/" + local;
}

// A Lambertian plate (rd 0.5, both sides) filling [-0.5,0.5]^2 at depth z.
inline std::string plate_mgf(double z = -0.001) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "m white =\n\tc\n\trd 0.5\n\tsides 2\n"
                  "v a =\n\tp -0.5 -0.5 %g\nv b =\n\tp 0.5 -0.5 %g\nv c =\n\tp 0.5 0.5 %g\nv d =\n\tp -0.5 0.5 %g\n"
                  "f a b c d\n",
                  z, z, z, z);
    return buf;
}

// Klems normal-incidence (patch 0) and hemispherical values of a block (klems.md §4).
struct KlemsTotals {
    double normal = 0, hemi = 0;
};
inline KlemsTotals klems_totals(const bsdf::BsdfDocument& doc, bsdf::BlockDirection d) {
    using namespace bsdf;
    const DataBlock* b = doc.find(d, Spectrum::Visible);
    REQUIRE(b != nullptr);
    REQUIRE(b->is_matrix());
    const KlemsMatrix& m = b->matrix();
    KlemsTotals t;
    for (int o = 0; o < m.exiting.size(); ++o) {
        t.normal += m.exiting.lambda(o) * m.at(o, 0);
        for (int i = 0; i < m.incident.size(); ++i) t.hemi += m.incident.lambda(i) * m.exiting.lambda(o) * m.at(o, i);
    }
    t.hemi /= kPi;
    return t;
}

// Reads the file back through the BSDF library and checks what checkBSDF checks:
// it loads, T + R <= 1 (passive device, up to noise) at a set of incidences. For
// reduced trees the bound is looser: rttree_reduce's merging averages over
// neighbouring incident cells as well, so a coarse tree's T + R for one incidence
// can exceed the traced cell's (the hemispherical averages cannot).
inline void check_readback(const std::string& path, double tolerance = 0.02) {
    using namespace bsdf;
    const Bsdf bsdf = Bsdf::load(path);
    if (bsdf.is_tree()) tolerance = std::max(tolerance, 0.2);
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack,
                             BlockDirection::TransmissionFront, BlockDirection::ReflectionFront})
        if (bsdf.has_block(d)) CHECK(bsdf.hemi_hemi(d) <= 1.0 + 0.02);
    for (int side : {+1, -1})
        for (double theta : {0.0, 20.0, 45.0, 70.0})
            for (double phi : {0.0, 90.0, 200.0}) {
                const Vec3 in = direction_from_angles(theta * kPi / 180, phi * kPi / 180, side);
                const double total = bsdf.direct_hemi(in);
                CHECK(total >= 0.0);
                CHECK(total <= 1.0 + tolerance);
            }
    if (std::filesystem::exists(testing::bin("checkbsdf"))) {
        const auto r = testing::run_tool("checkbsdf", "'" + path + "'");
        CHECK(r.status == 0);
    }
}

}  // namespace genbsdf_test
