// End-to-end runs of build/bin/bsdfquery.
#include <doctest/doctest.h>

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "run_tool.h"

using testing::run_tool;

namespace {
std::string bsdf_data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + name; }

std::vector<std::vector<double>> rows(const std::string& out) {
    std::vector<std::vector<double>> r;
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream l(line);
        std::vector<double> v;
        double x;
        while (l >> x) v.push_back(x);
        r.push_back(v);
    }
    return r;
}
}  // namespace

TEST_CASE("bsdfquery: angles and vectors, f and directional-hemispherical values") {
    // Ignis constant tree: f = 0.8/pi for every transmission pair, T = 0.8.
    const auto r = run_tool("bsdfquery", "'" + bsdf_data("ignis_simple_tensor_trans_tt4.xml") + "'",
                            "# comment\n0 0 180 0\n\n30 40\n");
    REQUIRE(r.status == 0);
    const auto v = rows(r.out);
    REQUIRE(v.size() == 2);
    REQUIRE(v[0].size() == 4);
    CHECK(v[0][0] == doctest::Approx(0.254647909).epsilon(1e-6));
    CHECK(v[0][1] == doctest::Approx(0.8).epsilon(1e-6));
    CHECK(v[0][2] == 0.0);
    CHECK(v[0][3] == doctest::Approx(0.8).epsilon(1e-6));
    REQUIRE(v[1].size() == 3);
    CHECK(v[1][0] == doctest::Approx(0.8).epsilon(1e-6));

    // Sawtooth: reflection on the front side only; vectors point away.
    const auto s = run_tool("bsdfquery", "--vectors '" + bsdf_data("radiance_sawtooth_klems.xml") + "'",
                            "0 0 1\n0 0 -1\n0 0 1 0 0 1\n");
    REQUIRE(s.status == 0);
    const auto w = rows(s.out);
    REQUIRE(w.size() == 3);
    CHECK(w[0][0] == doctest::Approx(0.621678).epsilon(1e-5));  // MANIFEST dh0
    CHECK(w[0][1] == doctest::Approx(0.621678).epsilon(1e-5));
    CHECK(w[1][0] == 0.0);
    CHECK(w[2][0] > 0.0);
}

TEST_CASE("bsdfquery: --radiance reports libBSDF's perturbed values") {
    // Sawtooth front reflection at normal incidence: the stored entry (patch 0,
    // patch 0) is 0.06997; libBSDF scales it by 1 + 6e-4 (frac(290/0.22545 +
    // 580/0.70281) - 1/2) = 1.0000449 (radiance_perturbation.h).
    const std::string file = "'" + bsdf_data("radiance_sawtooth_klems.xml") + "'";
    const auto plain = run_tool("bsdfquery", "--vectors " + file, "0 0 1 0 0 1\n");
    const auto rad = run_tool("bsdfquery", "--vectors --radiance " + file, "0 0 1 0 0 1\n");
    REQUIRE(plain.status == 0);
    REQUIRE(rad.status == 0);
    const auto p = rows(plain.out), q = rows(rad.out);
    REQUIRE(p.size() == 1);
    REQUIRE(q.size() == 1);
    CHECK(p[0][0] == doctest::Approx(0.06997).epsilon(1e-7));
    CHECK(q[0][0] / p[0][0] == doctest::Approx(1.0000449).epsilon(1e-6));
    CHECK(q[0][1] == p[0][1]);  // integrals are not perturbed
}

TEST_CASE("bsdfquery: help documents the conventions; bad input fails") {
    const auto h = run_tool("bsdfquery", "--help");
    CHECK(h.status == 0);
    CHECK(h.out.find("point AWAY from the surface") != std::string::npos);
    CHECK(h.out.find("\"Transmission Back\" is light arriving on +Z") != std::string::npos);
    CHECK(h.out.find("--radiance") != std::string::npos);
    const auto bad = run_tool("bsdfquery", "'" + bsdf_data("ignis_simple_tensor_trans_tt4.xml") + "'", "0 0\n1 2 3\n");
    CHECK(bad.status != 0);
    CHECK(bad.err.find("bsdfquery: error: <stdin>:2: expected 2 or 4 numbers, found 3") == 0);
    const auto missing = run_tool("bsdfquery", "/nonexistent.xml", "0 0\n");
    CHECK(missing.status != 0);
    CHECK(missing.err.find("cannot open file") != std::string::npos);
}
