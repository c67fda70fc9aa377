// End-to-end runs of build/bin/bsdf2klems.
#include <doctest/doctest.h>

#include <string>

#include <libreduce/bsdf.h>
#include <libreduce/xml_reader.h>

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
            CHECK(t == doctest::Approx(0.8).epsilon(0.005));  // %.3e output
        }
    }
}

TEST_CASE("bsdf2klems: a Klems file to half basis keeps its hemispherical values; errors") {
    const auto r = run_tool("bsdf2klems", "-h -n 8 '" + bsdf_data("radiance_sawtooth_klems.xml") + "'");
    REQUIRE(r.status == 0);
    const bsdf::Bsdf k(bsdf::parse_bsdf_document(r.out, "stdout"));
    const bsdf::Bsdf src = bsdf::Bsdf::load(bsdf_data("radiance_sawtooth_klems.xml"));
    CHECK(k.hemi_hemi(bsdf::BlockDirection::ReflectionBack) ==
          doctest::Approx(src.hemi_hemi(bsdf::BlockDirection::ReflectionBack)).epsilon(0.01));
    CHECK(r.out.find("<Thickness unit=\"meter\">0.002</Thickness>") != std::string::npos);
    CHECK(r.out.find("<Width unit=\"meter\">0.24</Width>") != std::string::npos);
    const auto both = run_tool("bsdf2klems", "-h -q '" + bsdf_data("radiance_sawtooth_klems.xml") + "'");
    CHECK(both.status != 0);
    const auto missing = run_tool("bsdf2klems", "/nonexistent.xml");
    CHECK(missing.status != 0);
    CHECK(missing.err.find("bsdf2klems: error: /nonexistent.xml: cannot open file") == 0);
}
