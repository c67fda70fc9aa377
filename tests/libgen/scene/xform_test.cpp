#include <doctest/doctest.h>

#include <libgen/scene/xform.h>

using namespace bsdf;

TEST_CASE("xform: rotations are counter-clockwise about the axis, arguments apply in order") {
    const FileLoc loc{"t", 1};
    const Transform rz = parse_xf({"-rz", "90"}, loc).instances()[0].transform;
    const Vec3 p = rz.point({1, 0, 0});
    CHECK(p.x == doctest::Approx(0.0).epsilon(1e-12));
    CHECK(p.y == doctest::Approx(1.0));
    const Vec3 q = parse_xf({"-rx", "90"}, loc).instances()[0].transform.point({0, 1, 0});
    CHECK(q.z == doctest::Approx(1.0));
    const Vec3 r = parse_xf({"-ry", "90"}, loc).instances()[0].transform.point({0, 0, 1});
    CHECK(r.x == doctest::Approx(1.0));
    // translate then scale: (1,0,0) -> (2,0,0) -> (6,0,0)
    const Transform ts = parse_xf({"-t", "1", "0", "0", "-s", "3"}, loc).instances()[0].transform;
    CHECK(ts.point({1, 0, 0}).x == doctest::Approx(6.0));
    CHECK(ts.scale == 3);
    CHECK(parse_xf({"-mx", "-my"}, loc).instances()[0].transform.mirrored == false);
    CHECK(parse_xf({"-mz"}, loc).instances()[0].transform.mirrored == true);
    // -i repeats.
    CHECK(parse_xf({"-i", "3", "-t", "1", "0", "0"}, loc).instances()[0].transform.point({}).x == doctest::Approx(3.0));
}

TEST_CASE("xform: arrays (-a) make N copies, copy k transformed k times") {
    const FileLoc loc{"t", 1};
    const auto inst = parse_xf({"-rx", "-20", "-a", "33", "-t", "0", ".03", "0"}, loc).instances();
    REQUIRE(inst.size() == 33);
    CHECK(inst[0].index == std::vector<int>{0});
    CHECK(inst[32].transform.point({}).y == doctest::Approx(0.96));
    const auto two = parse_xf({"-a", "2", "-t", "1", "0", "0", "-a", "3", "-t", "0", "1", "0", "-i", "1", "-t", "0", "0", "5"}, loc)
                         .instances();
    REQUIRE(two.size() == 6);
    const Vec3 last = two.back().transform.point({});
    CHECK(last == Vec3{1, 2, 5});
}

TEST_CASE("xform: bad arguments") {
    const FileLoc loc{"f.mgf", 7};
    auto err = [&](std::vector<std::string> a) {
        try {
            parse_xf(a, loc);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    CHECK(err({"-t", "1", "2"}) == "f.mgf:7: transform option -t needs a value");
    CHECK(err({"-s", "x"}) == "f.mgf:7: malformed number 'x'");
    CHECK(err({"-a", "0"}) == "f.mgf:7: transform count must be positive: 0");
    CHECK(err({"-foo"}) == "f.mgf:7: unknown transform option '-foo'");
}
