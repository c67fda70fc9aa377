// Material metadata as WINDOW writes it (issue 25, item 3): the open fraction at
// normal incidence as PermeabilityFactor (and EffectiveOpennessFraction with -W),
// no placeholder ThermalConductivity, WINDOW's labels of Solar blocks.
#include <doctest/doctest.h>

#include <cmath>
#include <regex>
#include <string>

#include "run_tool.h"

using testing::run_tool;
using testing::TempDir;

namespace {

std::string models(const std::string& f) { return std::string(FASTBSDF_MODELS) + "/" + f; }

double field(const std::string& xml, const std::string& tag) {
    const std::size_t at = xml.find("<" + tag + ">");
    REQUIRE_MESSAGE(at != std::string::npos, tag);
    return std::stod(xml.substr(at + tag.size() + 2));
}

}  // namespace

TEST_CASE("genbsdf: PermeabilityFactor is the open fraction at normal incidence, with its sigma (issue 25)") {
    TempDir dir;
    const auto out = dir / "out.xml";
    // models/perforated_screen.mgf: 25 holes of 10 x 10 mm in 100 x 100 mm, 0.25 open
    // by hand (models/README.md).
    const auto r = run_tool("genbsdf", "-c 20 -n 2 -o '" + out.string() + "' '" + models("perforated_screen.mgf") + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const std::string x = testing::read_file(out);
    const double pf = field(x, "PermeabilityFactor");
    CHECK(std::fabs(pf - 0.25) < 0.005);
    static const std::regex line("open fraction at normal incidence ([0-9.]+) \\+- ([0-9.]+) \\(PermeabilityFactor\\)");
    std::smatch m;
    REQUIRE(std::regex_search(r.err, m, line));
    CHECK(std::stod(m[1]) == doctest::Approx(pf).epsilon(1e-4));
    const double sigma = std::stod(m[2]);
    CHECK(sigma < 0.002);
    CHECK(std::fabs(pf - 0.25) < std::max(4 * sigma, 5e-4));
    // Not a WINDOW template run: no EffectiveOpennessFraction, no ThermalConductivity.
    CHECK(x.find("EffectiveOpennessFraction") == std::string::npos);
    CHECK(x.find("ThermalConductivity") == std::string::npos);

    // A pane closes every line: 0.
    const auto g = run_tool("genbsdf", "-c 20 -n 2 -o '" + out.string() + "' '" + models("clear_glass.rad") + "'");
    REQUIRE_MESSAGE(g.status == 0, g.err);
    CHECK(field(testing::read_file(out), "PermeabilityFactor") == 0);
}

TEST_CASE("genbsdf: -W writes the measured openness, -s eo= overrides it, and placeholders are named (issue 25)") {
    TempDir dir;
    const auto out = dir / "out.xml";
    const std::string screen = models("perforated_screen.mgf");
    auto r = run_tool("genbsdf", "-c 20 -n 2 -W -o '" + out.string() + "' '" + screen + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    std::string x = testing::read_file(out);
    CHECK(std::fabs(field(x, "EffectiveOpennessFraction") - 0.25) < 0.005);
    CHECK(std::fabs(field(x, "PermeabilityFactor") - 0.25) < 0.005);
    CHECK(r.err.find("warning: -W writes WINDOW 6's template ThermalConductivity 1, a placeholder") != std::string::npos);
    CHECK(r.err.find("warning: -W writes WINDOW 6's template TIR 0.1 and emissivities 0.9") != std::string::npos);

    r = run_tool("genbsdf", "-c 20 -n 2 -W -s 'eo=0.31;c=0.2;tir=0.05' -o '" + out.string() + "' '" + screen + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    x = testing::read_file(out);
    CHECK(field(x, "EffectiveOpennessFraction") == doctest::Approx(0.31));
    CHECK(field(x, "PermeabilityFactor") == doctest::Approx(0.31));
    CHECK(field(x, "ThermalConductivity") == doctest::Approx(0.2));
    CHECK(r.err.find("open fraction at normal incidence") == std::string::npos);
    CHECK(r.err.find("placeholder") == std::string::npos);

    // -s pf= alone: PermeabilityFactor as given; with -W EffectiveOpennessFraction
    // is still measured.
    r = run_tool("genbsdf", "-c 20 -n 2 -W -s 'pf=0.2' -o '" + out.string() + "' '" + screen + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    x = testing::read_file(out);
    CHECK(field(x, "PermeabilityFactor") == doctest::Approx(0.2));
    CHECK(x.find("<PermeabilityFactor>", x.find("<PermeabilityFactor>") + 1) == std::string::npos);  // written once
    CHECK(std::fabs(field(x, "EffectiveOpennessFraction") - 0.25) < 0.005);
    r = run_tool("genbsdf", "-c 20 -n 2 -s 'pf=0.2' -o '" + out.string() + "' '" + screen + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(field(testing::read_file(out), "PermeabilityFactor") == doctest::Approx(0.2));
    CHECK(r.err.find("open fraction at normal incidence") == std::string::npos);

    // --conductivity alone (no IR band) is written now.
    r = run_tool("genbsdf", "-c 20 -n 2 --conductivity 0.12 -o '" + out.string() + "' '" + screen + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(field(testing::read_file(out), "ThermalConductivity") == doctest::Approx(0.12));
    CHECK(r.err.find("warning") == std::string::npos);
}

TEST_CASE("genbsdf: Solar blocks carry WINDOW's labels, Visible ones D65 and CIE Y (issue 25)") {
    TempDir dir;
    const auto out = dir / "out.xml";
    const std::string band = (dir / "band.rad").string();
    testing::write_file(band, "");
    const auto r = run_tool("genbsdf", "-c 20 -n 2 -o '" + out.string() + "' --band Solar '" + band + "' --band Visible '" +
                                           band + "' '" + models("venetian_blind.mgf") + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const std::string x = testing::read_file(out);
    const std::string solar = "<Wavelength unit=\"Integral\">Solar</Wavelength>\n\t\t<SourceSpectrum>ASTM 891 direct 1.5 "
                              "atmosphere</SourceSpectrum>\n\t\t<DetectorSpectrum>Flat</DetectorSpectrum>";
    const std::string visible = "<Wavelength unit=\"Integral\">Visible</Wavelength>\n\t\t<SourceSpectrum>CIE Illuminant "
                                "D65 1nm.ssp</SourceSpectrum>\n\t\t<DetectorSpectrum>ASTM E308 1931 Y.dsp</DetectorSpectrum>";
    int ns = 0, nv = 0;
    for (std::size_t at = x.find(solar); at != std::string::npos; at = x.find(solar, at + 1)) ++ns;
    for (std::size_t at = x.find(visible); at != std::string::npos; at = x.find(visible, at + 1)) ++nv;
    CHECK(ns == 2);  // the two blocks of the backward (room-side) run
    CHECK(nv == 2);
    CHECK(x.find("<SourceSpectrum>CIE Illuminant D65 1nm.ssp</SourceSpectrum>\n\t\t<DetectorSpectrum>None") ==
          std::string::npos);
}
