// End-to-end runs of build/bin/checkbsdf.
#include <doctest/doctest.h>

#include <string>

#include "run_tool.h"

using testing::run_tool;

namespace {
std::string bsdf_data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + name; }

std::string klems_file_with(const std::string& body_replace_from, const std::string& to) {
    std::string t = testing::read_file(bsdf_data("radiance_sawtooth_klems.xml"));
    const std::size_t p = t.find(body_replace_from);
    REQUIRE(p != std::string::npos);
    t.replace(p, body_replace_from.size(), to);
    return t;
}
}  // namespace

TEST_CASE("checkbsdf: report of a tensor tree and a Klems file") {
    const auto r = run_tool("checkbsdf", "'" + bsdf_data("ignis_simple_tensor_d3_refl_tt4.xml") + "' '" +
                                             bsdf_data("radiance_sawtooth_klems.xml") + "'");
    CHECK(r.status == 0);
    CHECK(r.out.find("Type: Anisotropic_Tensor_Tree") != std::string::npos);
    CHECK(r.out.find("Type: Klems_Full") != std::string::npos);
    CHECK(r.out.find("Dimensions (W x H x Thickness): 10 x 10 x 0 cm") != std::string::npos);
    CHECK(r.out.find("Dimensions (W x H x Thickness): 24 x 24 x 0.2 cm") != std::string::npos);
    CHECK(r.out.find("Has Geometry: 0") != std::string::npos);
    // d3_refl: 0.01*pi = 3.1 % Lambertian, 31.4 % peak at normal incidence
    // (box maximum 28.3 % + 3.1 %), smallest cell 1/8 of the square.
    CHECK(r.out.find("Interior Refl          3.1%      31.4%    28.65 deg") != std::string::npos);
    // sawtooth: back-side reflectance only; minimum Klems-full lambda.
    CHECK(r.out.find("Interior Refl          0.0%      69.9%     8.56 deg") != std::string::npos);
    CHECK(r.out.find("Ext->Int Trans         0.0%       0.0%            -") != std::string::npos);
    // Radiance checkBSDF's reciprocity section for these two files: d3_refl
    // "0.0 45.6 93.7" (a tree: the average within sampling noise), sawtooth
    // "0.0 5.6 99.4" to the digit.
    CHECK(r.out.find("Component\tReciprocity Error (min avg max %)") != std::string::npos);
    CHECK(r.out.find("Interior Refl\t  0.0\t 45.") != std::string::npos);
    CHECK(r.out.find("Interior Refl\t  0.0\t  5.6\t 99.4\t(") != std::string::npos);
    CHECK(r.out.find("Transmission\t0\t0\t0\n") != std::string::npos);
}

TEST_CASE("checkbsdf: reciprocity of frads blinds30 as Radiance's checkBSDF prints it") {
    const auto r = run_tool("checkbsdf", "'" + bsdf_data("frads_blinds30_klems.xml") + "'");
    REQUIRE(r.status == 0);
    CHECK(r.out.find("Interior Refl\t  0.0\t  8.3\t 82.8\t(21025 pairs; 0 skipped: a value <= 1e-4)\n") !=
          std::string::npos);
    CHECK(r.out.find("Exterior Refl\t0\t0\t0\n") != std::string::npos);
}

TEST_CASE("checkbsdf: bad input gives file, line, message and a non-zero exit") {
    testing::TempDir dir;
    struct Case {
        std::string name, text, message;
    };
    const std::string good = testing::read_file(bsdf_data("radiance_sawtooth_klems.xml"));
    const Case cases[] = {
        {"truncated.xml", good.substr(0, good.size() / 3), "malformed XML"},
        {"count.xml", klems_file_with("</ScatteringData>", " 1.0\n</ScatteringData>"), "more than the 21025 values"},
        {"negative.xml", klems_file_with(" 6.997e-02", " -6.997e-02"), "negative value"},
        {"nan.xml", klems_file_with(" 6.997e-02", " nan"), "NaN"},
        {"structure.xml", klems_file_with(">Columns<", ">Spiral<"), "unsupported IncidentDataStructure 'Spiral'"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.name);
        testing::write_file(dir / c.name, c.text);
        const auto r = run_tool("checkbsdf", "'" + (dir / c.name).string() + "'");
        CHECK(r.status != 0);
        CHECK(r.err.find("checkbsdf: error: " + (dir / c.name).string() + ":") == 0);
        CHECK(r.err.find(c.message) != std::string::npos);
    }
    const auto missing = run_tool("checkbsdf", "/nonexistent/file.xml");
    CHECK(missing.status != 0);
    CHECK(missing.err.find("checkbsdf: error: /nonexistent/file.xml: cannot open file") == 0);
}
