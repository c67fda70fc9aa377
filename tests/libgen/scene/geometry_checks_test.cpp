#include <doctest/doctest.h>

#include <libgen/scene/geometry_checks.h>
#include <libgen/io/mgf_reader.h>

#include "test_util.h"

using namespace bsdf;

namespace {
Bounds box(double x0, double x1, double y0, double y1, double z0, double z1) {
    Bounds b;
    b.extend({x0, y0, z0});
    b.extend({x1, y1, z1});
    return b;
}
}  // namespace

TEST_CASE("geometry_checks: genBSDF's device checks (genbsdf.md §2)") {
    CHECK(testutil::error_of([] { check_device(box(0, 1, 0, 1, 0, 0.1)); }) == "Device entirely inside room!");
    CHECK(testutil::error_of([] { check_device(box(0, 1, 0, 1, 0.001, 0.1)); }) == "Device entirely inside room!");
    const auto in = check_device(box(0, 1, 0, 1, -0.1, 0.01));
    REQUIRE(in.warnings.size() == 1);
    CHECK(in.warnings[0] == "Device extends into room");
    const auto far = check_device(box(0, 1, 0, 1, -0.5, -0.2));  // 0.04 > 0.01*1*1
    REQUIRE(far.warnings.size() == 1);
    CHECK(far.warnings[0] == "Device far behind Z==0 plane");
    const auto ok = check_device(box(0, 2, 0, 1, -0.05, 0));
    CHECK(ok.warnings.empty());
    CHECK(ok.thickness() == 0.05);
    CHECK(ok.width() == 2);
    CHECK(ok.height() == 1);
    // Just within the 1e-5 tolerance of the interior plane.
    CHECK(check_device(box(0, 1, 0, 1, -0.1, 1e-5)).warnings.empty());

    const Scene s = read_mgf(testutil::geometry("radiance_blinds20c.mgf"));
    const auto c = check_device(s.bounds());
    CHECK(c.warnings.empty());  // z1 = 1e-5*sin(20 deg) = 3.4e-6
    CHECK(c.thickness() == doctest::Approx(0.0375911).epsilon(1e-5));
}
