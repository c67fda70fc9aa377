// End-to-end runs of build/bin/bsdf2klems.
#include <doctest/doctest.h>

#include <string>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

#include "run_tool.h"

using testing::run_tool;

namespace {
std::string bsdf_data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + name; }
}  // namespace

TEST_CASE("bsdf2klems: constant tree -> Klems quarter, transmittance 0.8 from every patch") {
    testing::TempDir dir;
    const std::string out = (dir / "k.xml").string();
    const auto r = run_tool("bsdf2klems", "-q -n 4 -o '" + out + "' '" + bsdf_data("ignis_simple_tensor_trans_tt4.xml") + "'");
    REQUIRE(r.status == 0);
    const std::string text = testing::read_file(out);
    CHECK(text.find("<!-- File produced by: ") != std::string::npos);
    CHECK(text.find("<AngleBasisName>LBNL/Klems Quarter</AngleBasisName>") != std::string::npos);
    CHECK(text.find("<ThermalConductivity>1</ThermalConductivity>") != std::string::npos);  // -W template
    CHECK(text.find("<Width unit=\"meter\">0.1</Width>") == std::string::npos);  // thickness 0: no dimensions
    const bsdf::BsdfDocument doc = bsdf::read_bsdf_document(out);
    REQUIRE(doc.blocks.size() == 2);
    for (const bsdf::DataBlock& b : doc.blocks) {
        const bsdf::KlemsMatrix& m = b.matrix();
        CHECK(m.incident.size() == 41);
        for (int i = 0; i < m.incident.size(); ++i) {
            double t = 0;
            for (int o = 0; o < m.exiting.size(); ++o) t += m.at(o, i) * m.exiting.lambda(o);
            CHECK(t == doctest::Approx(0.8).epsilon(2e-4).scale(0));  // %.3e output: 2e-4 per value
        }
    }
}

TEST_CASE("bsdf2klems: a Klems file to half basis keeps its hemispherical values; errors") {
    const auto r = run_tool("bsdf2klems", "-h -n 8 '" + bsdf_data("radiance_sawtooth_klems.xml") + "'");
    REQUIRE(r.status == 0);
    const bsdf::Bsdf k(bsdf::parse_bsdf_document(r.out, "stdout"));
    const bsdf::Bsdf src = bsdf::Bsdf::load(bsdf_data("radiance_sawtooth_klems.xml"));
    CHECK(k.hemi_hemi(bsdf::BlockDirection::ReflectionBack) ==
          doctest::Approx(src.hemi_hemi(bsdf::BlockDirection::ReflectionBack)).epsilon(1e-4).scale(0));
    CHECK(r.out.find("<Thickness unit=\"meter\">0.002</Thickness>") != std::string::npos);
    CHECK(r.out.find("<Width unit=\"meter\">0.24</Width>") != std::string::npos);
    const auto both = run_tool("bsdf2klems", "-h -q '" + bsdf_data("radiance_sawtooth_klems.xml") + "'");
    CHECK(both.status != 0);
    CHECK(both.err.find("bsdf2klems: error: choose one of -f, -h, -q") == 0);
    const auto missing = run_tool("bsdf2klems", "/nonexistent.xml");
    CHECK(missing.status != 0);
    CHECK(missing.err.find("bsdf2klems: error: /nonexistent.xml: cannot open file") == 0);
}

TEST_CASE("bsdf2klems: --centre keeps a TT3 tree's values at the patch centres") {
    // The local TT3 blinds model (rank 3, front reflection and transmission).
    const std::string src_file = bsdf_data("pyradiance_blindsT3_tt3_recoverline.xml");
    const auto r = run_tool("bsdf2klems", "--centre -n 8 '" + src_file + "'");
    REQUIRE(r.status == 0);
    CHECK(r.out.find("bsdf2klems - -centre -n 8") != std::string::npos);  // the command line, "--" split
    const bsdf::Bsdf k(bsdf::parse_bsdf_document(r.out, "stdout"));
    const bsdf::Bsdf src = bsdf::Bsdf::load(src_file);
    const bsdf::KlemsBasis& B = bsdf::KlemsBasis::full();
    const unsigned T = bsdf::kSampleAll & ~bsdf::kSampleR, R = bsdf::kSampleAll & ~bsdf::kSampleT;
    for (int p : {0, 5, 30, 70, 100, 133, 144}) {
        const bsdf::Vec3 c = B.patch_center(bsdf::KlemsForm::FrontIncident, p);
        CAPTURE(p);
        // %.3e output: up to 2e-4 per value (3e-4 seen in the sums).
        CHECK(k.direct_hemi(c, T) == doctest::Approx(src.direct_hemi(c, T)).epsilon(1e-3).scale(0));
        CHECK(k.direct_hemi(c, R) == doctest::Approx(src.direct_hemi(c, R)).epsilon(1e-3).scale(0));
    }
}
