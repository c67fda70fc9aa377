// End-to-end runs of build/bin/genblinds and build/bin/sceneinfo (issue 4).
#include <doctest/doctest.h>

#include <cstdlib>
#include <map>
#include <sstream>
#include <string>

#include "run_tool.h"

using testing::run_tool;

namespace {

// sceneinfo's "key value..." lines.
std::map<std::string, std::string> info(const std::string& out) {
    std::map<std::string, std::string> m;
    std::istringstream s(out);
    for (std::string line; std::getline(s, line);) {
        const auto sp = line.find(' ');
        if (sp != std::string::npos) m[line.substr(0, sp)] = line.substr(sp + 1);
    }
    return m;
}

double num(const std::map<std::string, std::string>& m, const std::string& k) { return std::atof(m.at(k).c_str()); }

}  // namespace

TEST_CASE("genblinds: MGF to stdout, read back by sceneinfo") {
    testing::TempDir dir;
    const auto r = run_tool("genblinds", "-w 0.025 -p 0.02 -t 30 -n 20 -l 0.4 --rd 0.7");
    REQUIRE(r.status == 0);
    CHECK(r.out.find("# open fraction at normal incidence: 0.363057 (infinite array: 0.375)") != std::string::npos);
    testing::write_file(dir / "b.mgf", r.out);
    const auto s = run_tool("sceneinfo", "'" + (dir / "b.mgf").string() + "'");
    REQUIRE(s.status == 0);
    const auto m = info(s.out);
    CHECK(m.at("faces") == "20");
    CHECK(num(m, "area") == doctest::Approx(0.2));
    CHECK(m.at("bounds") == "-0.2 0.2 0 0.3925 -0.0216506351 0");
    CHECK(m.count("check") == 0);  // genBSDF's device checks pass
}

TEST_CASE("genblinds: curved slats as OBJ + MTL") {
    testing::TempDir dir;
    const std::string obj = (dir / "c.obj").string();
    const auto r = run_tool("genblinds", "-r 0.05 --facets 6 -n 4 -l 1 --rs 0.2 --roughness 0.1 --rd 0.5 -o '" + obj + "'");
    REQUIRE(r.status == 0);
    CHECK(std::filesystem::exists(dir / "c.mtl"));
    const auto s = run_tool("sceneinfo", "'" + obj + "'");
    REQUIRE(s.status == 0);
    CHECK(s.err.empty());  // no warnings: the MTL was found
    const auto m = info(s.out);
    CHECK(m.at("faces") == "24");
    CHECK(m.at("material") == "slat faces 24");
    // -f obj with an output name without ".obj": the MTL is named after it.
    const std::string plain = (dir / "blinds").string();
    const auto p = run_tool("genblinds", "-f obj -n 2 -o '" + plain + "'");
    REQUIRE(p.status == 0);
    CHECK(std::filesystem::exists(dir / "blinds.mtl"));
    CHECK(testing::read_file(plain).find("mtllib blinds.mtl") != std::string::npos);
}

TEST_CASE("genblinds and sceneinfo: errors") {
    const auto r = run_tool("genblinds", "-w 0.01 -r 0.001");
    CHECK(r.status != 0);
    CHECK(r.err.find("genblinds: error: curvature radius must be 0 (flat) or at least half the slat width") == 0);
    const auto u = run_tool("genblinds", "-u furlong");
    CHECK(u.status != 0);
    CHECK(u.err.find("unknown unit 'furlong'") != std::string::npos);
    const auto s = run_tool("sceneinfo", "'" + std::string(FASTBSDF_TEST_DATA) + "/geometry/sawtooth.rad'");
    CHECK(s.status == 1);
    CHECK(s.err.find("sawtooth.rad:10: command not found: genprism") != std::string::npos);
}

TEST_CASE("sceneinfo: the shared CFS models load; Radiance and MGF forms of one blind agree") {
    const std::string g = std::string(FASTBSDF_TEST_DATA) + "/geometry/";
    const auto rad = run_tool("sceneinfo", "'" + g + "pyradiance_blinds.rad'");
    const auto mgf = run_tool("sceneinfo", "'" + g + "pyradiance_blinds_embedded.mgf'");
    REQUIRE(rad.status == 0);
    REQUIRE(mgf.status == 0);
    const auto a = info(rad.out), b = info(mgf.out);
    CHECK(a.at("faces") == "311");
    CHECK(b.at("faces") == "311");
    CHECK(num(a, "area") == doctest::Approx(num(b, "area")).epsilon(1e-3));
    CHECK(a.at("bounds") == "0 6.096 -0.0127 1.524 -0.048591 0");
    // The MGF goes to a temporary directory: never through a system path (issue 26).
    testing::TempDir dir;
    const auto tile = run_tool("sceneinfo", "'" + std::string(FASTBSDF_MODELS) + "/corrugated_tile.mgf' --mgf '" +
                                                (dir / "tile.mgf").string() + "'");
    CHECK(tile.status == 0);
    CHECK(info(tile.out).at("faces") == "20");
    CHECK(testing::read_file(dir / "tile.mgf").find("f ") != std::string::npos);
}
