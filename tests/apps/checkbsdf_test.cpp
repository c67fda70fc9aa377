// End-to-end runs of build/bin/checkbsdf.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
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
    // d3_refl: 0.01*pi = 3.1 % Lambertian; Max. Dir is checkBSDF's, the peak
    // above it (28.3 %, at normal incidence: 31.4 % in all); smallest cell 1/8 of
    // the square.
    CHECK(r.out.find("Interior Refl          3.1%      28.3%    28.65 deg") != std::string::npos);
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

TEST_CASE("checkbsdf: a two-band file (genbsdf --band) is reported band by band, with its thermal IR") {
    testing::TempDir dir;
    std::string mgf = testing::read_file(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf");
    const std::string vis = (dir / "vis.mgf").string(), sol = (dir / "sol.mgf").string(), ir = (dir / "ir.mgf").string();
    testing::write_file(vis, mgf);
    auto with_rd = [&](const std::string& rd) {
        std::string t = mgf;
        t.replace(t.find("rd 0.7"), 6, "rd " + rd);
        return t;
    };
    testing::write_file(sol, with_rd("0.4"));
    testing::write_file(ir, with_rd("0.05"));
    const std::string out = (dir / "two.xml").string();
    const auto g = run_tool("genbsdf", "--quiet -c 200 +f +b -o '" + out + "' --band Visible '" + vis + "' --band Solar '" +
                                           sol + "' --band IR '" + ir + "'");
    REQUIRE_MESSAGE(g.status == 0, g.err);
    const auto r = run_tool("checkbsdf", "'" + out + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(r.out.find("Bands: Visible Solar\n") != std::string::npos);
    CHECK(r.out.find("Thermal IR: TIR ") != std::string::npos);
    CHECK(r.out.find("EmissivityFront ") != std::string::npos);
    const std::size_t v = r.out.find("-- Visible --\n"), s = r.out.find("-- Solar --\n");
    REQUIRE(v != std::string::npos);
    REQUIRE(s != std::string::npos);
    CHECK(v < s);
    // Each band has its table and its reciprocity section; brighter slats reflect more.
    auto interior_max = [&](std::size_t from) {
        const std::size_t at = r.out.find("Interior Refl", from);
        double lam = 0, max = 0;
        REQUIRE(std::sscanf(r.out.c_str() + at, "Interior Refl %lf%% %lf%%", &lam, &max) == 2);
        return max;
    };
    CHECK(interior_max(v) > interior_max(s) + 2);
    CHECK(r.out.find("Reciprocity Error", v) < s);
    CHECK(r.out.find("Reciprocity Error", s) != std::string::npos);
    // A Visible-only file keeps the one-band report.
    const auto one = run_tool("checkbsdf", "'" + bsdf_data("radiance_sawtooth_klems.xml") + "'");
    CHECK(one.out.find("Bands:") == std::string::npos);
    CHECK(one.out.find("-- Visible --") == std::string::npos);

    // bsdfquery and bsdf2klems choose a band.
    const auto qv = run_tool("bsdfquery", "'" + out + "'", "0 0\n");
    const auto qs = run_tool("bsdfquery", "--band Solar '" + out + "'", "0 0\n");
    REQUIRE(qv.status == 0);
    REQUIRE(qs.status == 0);
    double dv = 0, ds = 0;
    REQUIRE(std::sscanf(qv.out.c_str(), "%lf", &dv) == 1);
    REQUIRE(std::sscanf(qs.out.c_str(), "%lf", &ds) == 1);
    CHECK(dv > ds + 0.02);
    const auto ks = run_tool("bsdf2klems", "-q --band Solar '" + out + "'");
    REQUIRE_MESSAGE(ks.status == 0, ks.err);
    CHECK(ks.out.find("<Wavelength unit=\"Integral\">Solar</Wavelength>") != std::string::npos);
    CHECK(ks.out.find(">Visible<") == std::string::npos);
    CHECK(run_tool("bsdf2klems", "--band IR '" + out + "'").err.find("--band takes Visible, Solar or NIR") !=
          std::string::npos);
}

TEST_CASE("checkbsdf: Max. Dir is checkBSDF's, to the printed digit (issue 27)") {
    // Radiance's checkBSDF (NREL/Radiance 2fcca99, built per DEVELOPERS.md) on
    // every XML of ../shared/data: the Max. Dir column of Interior Refl, Exterior
    // Refl, Int->Ext Trans and Ext->Int Trans, in tenths of a percent (checkBSDF
    // prints "0%" for 0). It is the maximum directional-hemispherical value above
    // the Lambertian part. The files of tests/data/bsdf always run; the others run
    // where ../shared/data is present.
    struct Row {
        const char* file;
        int tenths[4];
    };
    const Row rows[] = {
        {"xml/frads_blinds30_klems.xml", {525, 0, 602, 0}},
        {"xml/frads_klems_aniso_high.xml", {332, 547, 18, 18}},
        {"xml/ignis_blinds_20deg_t45_tt4.xml", {611, 394, 732, 0}},
        {"xml/ignis_simple_tensor_d2_trans_tt4.xml", {0, 0, 200, 0}},
        {"xml/ignis_simple_tensor_d3_refl_tt4.xml", {283, 283, 0, 0}},
        {"xml/ignis_simple_tensor_d3_t3_refl_tt3.xml", {106, 122, 0, 0}},
        {"xml/ignis_simple_tensor_trans_tt4.xml", {0, 0, 0, 0}},
        {"xml/pyradiance_clear_window6_klems.xml", {633, 633, 897, 897}},
        {"xml/pyradiance_metalGrate_klems.xml", {228, 222, 787, 787}},
        {"xml/pyradiance_t3_tt3.xml", {132, 0, 93, 0}},
        {"xml/pyradiance_ven45_window6_klems.xml", {599, 800, 900, 853}},
        {"xml/radiance_sawtooth_klems.xml", {699, 0, 0, 0}},
        {"xml/radiance_testBSDF_tt3.xml", {87511, 0, 0, 0}},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", {340, 337, 315, 334}},
        {"xml/wincalc_cgdb14060_roller_klems.xml", {423, 558, 318, 318}},
        {"xml/wincalc_shade_full_fener_klems.xml", {34, 34, 21, 21}},
        {"xml-quirks/pyradiance_blindsT3_tt3_recoverline.xml", {378, 195, 354, 346}},
        {"xml-quirks/pyradiance_blinds_klems_recoverline.xml", {491, 324, 524, 530}},
        {"xml-quirks/radbsdf_test_blinds_kf_recoverline.xml", {466, 461, 865, 865}},
        {"reference/radiance_genbsdf_blinds20c_colour_klems_c500.xml", {463, 0, 969, 0}},
        {"reference/radiance_genbsdf_blinds20c_klems_c250.xml", {462, 0, 973, 0}},
        {"reference/radiance_genbsdf_glossy_blinds_c1000.xml", {471, 0, 963, 0}},
        {"reference/radiance_genbsdf_glossy_blinds_c2000.xml", {467, 0, 959, 0}},
        {"reference/radiance_genbsdf_glossy_blinds_st015_c500.xml", {468, 0, 961, 0}},
        {"reference/radiance_genbsdf_grey_klems_c2000_run1.xml", {472, 0, 963, 0}},
        {"reference/radiance_genbsdf_grey_klems_c2000_run2.xml", {472, 0, 963, 0}},
        {"reference/radiance_genbsdf_grey_klems_c500.xml", {472, 0, 970, 0}},
        {"reference/radiance_genbsdf_grey_klems_c8000.xml", {472, 0, 965, 0}},
        {"reference/radiance_genbsdf_grey_tt4_g5_c1024.xml", {477, 0, 1002, 0}},
        {"reference/radiance_genbsdf_trans_fabric_c2000.xml", {70, 0, 124, 0}},
        {"reference/radiance_genbsdf_trans_fabric_c500.xml", {80, 0, 125, 0}},
    };
    const char* labels[4] = {"Interior Refl", "Exterior Refl", "Int->Ext Trans", "Ext->Int Trans"};
    int checked = 0;
    for (const Row& row : rows) {
        const std::string name = std::string(row.file).substr(std::string(row.file).find('/') + 1);
        std::string path = bsdf_data(name);
        if (!std::filesystem::exists(path)) path = std::string(FASTBSDF_SHARED_DATA) + "/" + row.file;
        if (!std::filesystem::exists(path)) continue;
        CAPTURE(path);
        const auto r = run_tool("checkbsdf", "'" + path + "'");
        REQUIRE(r.status == 0);
        ++checked;
        for (int k = 0; k < 4; ++k) {
            CAPTURE(labels[k]);
            const std::size_t at = r.out.find(std::string("\n") + labels[k] + " ");
            REQUIRE(at != std::string::npos);
            double lambertian = 0, max_dir = -1;
            REQUIRE(std::sscanf(r.out.c_str() + at + 1 + std::strlen(labels[k]), " %lf%% %lf%%", &lambertian, &max_dir) == 2);
            CHECK(std::lround(max_dir * 10) == row.tenths[k]);
        }
    }
    MESSAGE(checked << " files checked against checkBSDF's Max. Dir");
    CHECK(checked >= 9);  // the files of tests/data/bsdf at least
}
