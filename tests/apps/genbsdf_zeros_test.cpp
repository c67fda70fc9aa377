// genbsdf's trees and Radiance's checkBSDF (issue 24): no reflection pair that is
// 0 on both sides (checkBSDF's -nan), Lambertian parts near the material's
// diffuse floor, and the zeros left reported.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/reciprocity.h>

#include "run_tool.h"

using testing::run_tool;
using namespace bsdf;

namespace {

std::string data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/" + name; }

struct Run {
    Bsdf bsdf;
    std::string err, report;
};

Run genbsdf(const std::string& args, const std::string& input) {
    testing::TempDir dir;
    const std::string xml = (dir / "out.xml").string(), json = (dir / "err.json").string();
    const auto r = run_tool("genbsdf", args + " -n 2 -o '" + xml + "' --error-report '" + json + "' '" + input + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    return {Bsdf::load(xml), r.err, testing::read_file(json)};
}

std::uint64_t skipped(const Bsdf& b, ReciprocityCheck c) {
    const ReciprocityStats s = reciprocity(b, c);
    return s.checked ? s.skipped : 0;
}

}  // namespace

TEST_CASE("genbsdf: no reflection pair of a blind's tree is 0 on both sides, with either rule, from -c 100 (issue 24)") {
    const std::string blinds = data("geometry/radiance_blinds20c.mgf");
    for (const char* args : {"-t4 4 -c 100 +f +b", "-t4 4 -c 100 +f +b --reduce noise", "-t3 5 -c 100 +f +b",
                             "-t3 5 -c 100 +f +b --reduce noise"}) {
        const std::string a = args;
        CAPTURE(a);
        const Run r = genbsdf(a, blinds);
        CHECK(skipped(r.bsdf, ReciprocityCheck::InteriorReflection) == 0);
        CHECK(skipped(r.bsdf, ReciprocityCheck::ExteriorReflection) == 0);
        // No reflection value is 0 (so the minimum, the Lambertian part, is above
        // 0), and the summary and the report say so.
        for (const char* block : {"Reflection Back   ", "Reflection Front  "}) {
            const std::size_t at = r.err.find(std::string(block) + " Lambertian part ");
            REQUIRE(at != std::string::npos);
            CHECK(r.err.find("%, 0 zero values\n", at) == r.err.find('%', at));
        }
        CHECK(r.report.find("\"name\": \"Reflection Back\"") != std::string::npos);
        CHECK(r.report.find("\"zero_values\": 0}") != std::string::npos);
        // Rank 3: the coverage split reaches the transmission bins too (checkBSDF
        // checks both transmission trees there).
        if (std::string(args).find("-t3") != std::string::npos)
            CHECK(skipped(r.bsdf, ReciprocityCheck::Transmission) == 0);
    }
}

TEST_CASE("genbsdf: a mirror's reflection tree keeps its zeros (no Lambertian part is invented)") {
    testing::TempDir dir;
    const auto rad = dir / "mirror.rad";
    testing::write_file(rad, "void mirror m 0 0 3 0.9 0.9 0.9\n"
                             "m polygon p 0 0 12 -0.5 -0.5 -0.01 0.5 -0.5 -0.01 0.5 0.5 -0.01 -0.5 0.5 -0.01\n");
    const Run r = genbsdf("-t4 3 -c 200", rad.string());
    CHECK(r.bsdf.lambertian_reflectance(1) == 0);
    CHECK(r.err.find("Reflection Back    Lambertian part 0.0 %") != std::string::npos);
    CHECK(r.err.find("zero values: directions no path reaches (no Lambertian part") != std::string::npos);
    CHECK(r.report.find("\"zeros_why\": \"directions no path reaches") != std::string::npos);
}

TEST_CASE("genbsdf: a fabric's Lambertian parts come near the material's diffuse floor (issue 24)") {
    // trans 0.6 0.6 0.6 0.04 0.08 0.3 0.4: diffuse reflection 0.6 x 0.96 x 0.7 =
    // 0.4032, diffuse transmission 0.6 x 0.96 x 0.3 x 0.6 = 0.10368 (Radiance's
    // trans, rad-materials); the tree's minimum can only be below (noise lowers it).
    const Run r = genbsdf("-t3 5 -c 2000 +f +b", data("geometry/trans_fabric_sheet.rad"));
    const double rd = 0.6 * 0.96 * 0.7, td = 0.6 * 0.96 * 0.3 * 0.6;
    for (int side : {1, -1}) {
        CAPTURE(side);
        const double lr = r.bsdf.lambertian_reflectance(side), lt = r.bsdf.lambertian_transmittance(side);
        MESSAGE("fabric Lambertian R " << lr << " (floor " << rd << "), T " << lt << " (floor " << td << ")");
        CHECK(lr > 0.85 * rd);
        CHECK(lr < rd + 0.01);
        CHECK(lt > 0.6 * td);
        CHECK(lt < td + 0.01);
    }
}
