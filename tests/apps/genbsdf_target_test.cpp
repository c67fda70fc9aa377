// genbsdf --target-error end to end: the target met and reported, trees reduced by their noise.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <utility>

#include <libreduce/bsdf/bsdf.h>

#include "genbsdf_helpers.h"
#include "run_tool.h"

using testing::run_tool;
using namespace bsdf;
using namespace genbsdf_test;

TEST_CASE("genbsdf: --target-error meets the target, reports it in the summary, the XML and --error-report") {
    testing::TempDir dir;
    const std::string model = shared("geometry/radiance_blinds20c.mgf");
    const std::string out = (dir / "t.xml").string(), report = (dir / "t.json").string();
    auto r = run_tool("genbsdf", "-o '" + out + "' --error-report '" + report + "' -c 100 --target-error 5 '" + model + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK_MESSAGE(r.err.find("genbsdf: target error 5% met in ") != std::string::npos, r.err);
    CHECK(r.err.find("genbsdf: estimated error, Transmission Back  F_rms 0.0") != std::string::npos);
    const std::string xml = testing::read_file(out), json = testing::read_file(report);
    CHECK(xml.find("Estimated errors, ") != std::string::npos);
    CHECK(xml.find("target 5% met after ") != std::string::npos);
    CHECK(json.find("\"target_error\": 0.05, \"target_met\": true") != std::string::npos);
    CHECK(json.find("{\"name\": \"Reflection Back\", \"F_rms\": 0.0") != std::string::npos);
    CHECK(json.find("{\"cell\": 144, \"photons\": ") != std::string::npos);
    // The estimate in the report is at most the target.
    const std::string key = "\"Reflection Back\", \"F_rms\": ";
    const std::size_t at = json.find(key);
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(json.substr(at + key.size())) <= 0.05);

    // A cap that cannot reach the target: the file is written, and the message
    // says what was reached, block by block.
    const std::string capped = (dir / "c.xml").string();
    r = run_tool("genbsdf", "-o '" + capped + "' -c 100 --target-error 0.5 --max-photons 100000 '" + model + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    CHECK(std::filesystem::exists(capped));
    CHECK_MESSAGE(r.err.find("genbsdf: warning: --max-photons 100000 stopped the run before the target error 0.5%: "
                             "Transmission Back ") != std::string::npos, r.err);
    CHECK(r.err.find("(not met)") != std::string::npos);
    CHECK(r.err.find("target error 0.5% NOT met: --max-photons stopped the run") != std::string::npos);
    CHECK(testing::read_file(capped).find("target 0.5% not met") != std::string::npos);
}

TEST_CASE("genbsdf: a tree with --target-error is reduced by its noise and written compactly, unless -t says") {
    // No --reduce and no -t: the noise rule, its tree text without indentation,
    // and the tree error in the report. --reduce percentile or -t: Radiance's rule
    // and layout (indented).
    testing::TempDir dir;
    const std::string model = shared("geometry/radiance_blinds20c.mgf");
    const std::string a = (dir / "a.xml").string(), b = (dir / "b.xml").string(), c = (dir / "c.xml").string();
    const std::string report = (dir / "a.json").string();
    auto r = run_tool("genbsdf", "-o '" + a + "' --error-report '" + report + "' -t4 3 -c 64 --target-error 20 '" + model + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const std::string xa = testing::read_file(a);
    const std::size_t data = xa.find("<ScatteringData>");
    REQUIRE(data != std::string::npos);
    CHECK(xa.find("\n    {", data) == std::string::npos);
    CHECK(xa.find("\n{\n{", data) != std::string::npos);
    CHECK(r.err.find(", tree error 0.") != std::string::npos);
    CHECK(r.err.find(", tree F_rms 0.") != std::string::npos);
    CHECK(testing::read_file(report).find("\"tree_error\": ") != std::string::npos);
    CHECK(testing::read_file(report).find("\"tree_F_rms\": ") != std::string::npos);
    for (const auto& [path, opt] : {std::pair{b, std::string("--reduce percentile")}, std::pair{c, std::string("-t 90")}}) {
        CAPTURE(opt);
        r = run_tool("genbsdf", "-o '" + path + "' -t4 3 -c 64 --target-error 20 " + opt + " '" + model + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const std::string x = testing::read_file(path);
        CHECK(x.find("\n    {", x.find("<ScatteringData>")) != std::string::npos);
    }
}
