#include <doctest/doctest.h>

#include <libgen/io/obj_reader.h>

#include "test_util.h"

using namespace bsdf;
using testutil::error_of;
using testutil::Warnings;

TEST_CASE("obj_reader: faces, groups, usemtl and MTL values") {
    testutil::TempDir dir;
    dir.write("m.mtl",
              "# materials\nnewmtl white\nKd 0.7 0.7 0.7\nnewmtl shiny\nKd .1 .1 .1\nKs .5 .5 .5\nNs 98\n"
              "newmtl pane\nKd 0 0 0\nKs 0.08 0.08 0.08\nTf 1 1 1\nd 0.1\nNi 1.52\nillum 4\n");
    const auto obj = dir.write("box.obj",
                               "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 -1\nvn 0 0 1\nvt 0 0\n"
                               "g front\nusemtl white\nf 1/1/1 2/1/1 3/1/1 4/1/1\n"
                               "o side\nusemtl shiny\nf -5//1 -4//1 -1//1\n"
                               "g glass\nusemtl pane\nf 1 2 \\\n 5\n");
    Warnings w;
    ReadOptions o = w.options();
    o.obj_unit = 0.001;
    const Scene s = read_obj(obj, o);
    CHECK(w.list.empty());
    CHECK(s.meters_per_unit == 0.001);
    CHECK(s.face_count() == 3);
    CHECK(s.triangle_count() == 4);
    CHECK(s.vertices.size() == 5);  // OBJ vertices are shared, not copied per face
    CHECK(s.total_area() == doctest::Approx(1 + 0.5 + 0.5));
    CHECK(s.faces_per_object().at("front") == 1);
    CHECK(s.faces_per_object().at("side") == 1);
    const auto& white = s.materials[*s.find_material("white")];
    CHECK(white.type() == MaterialType::plastic);
    CHECK(white.albedo({0, 0, -1}, {0, 0, 1}, Side::front).reflect == doctest::Approx(0.7).epsilon(1e-3));
    const auto& shiny = s.materials[*s.find_material("shiny")];
    CHECK(shiny.mgf().rs == doctest::Approx(0.5));
    CHECK(shiny.mgf().rs_a == doctest::Approx(std::sqrt(2.0 / 100)));
    const auto& pane = s.materials[*s.find_material("pane")];
    CHECK(pane.mgf().ts == doctest::Approx(0.9));
    CHECK(pane.type() == MaterialType::glass);  // Ni 1.52, clear: mgf2rad's glass test
}

TEST_CASE("obj_reader: missing MTL, undefined material and bad input") {
    testutil::TempDir dir;
    const auto obj = dir.write("a.obj", "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nusemtl red\nf 1 2 3\nf 1 2 4\nl 1 2\n");
    Warnings w;
    const Scene s = read_obj(obj, w.options());
    CHECK(w.any("a.obj:1: material library '"));
    CHECK(w.any("none.mtl' not found"));
    CHECK(w.any("a.obj:6: undefined material 'red'"));
    CHECK(w.any("a.obj:8: degenerate face (no area) skipped"));
    CHECK(w.any("a.obj:9: OBJ statement 'l' skipped"));
    CHECK(s.face_count() == 1);
    CHECK(s.materials[s.faces[0].material[0]].albedo({0, 0, -1}, {0, 0, 1}, Side::front).reflect ==
          doctest::Approx(0.5).epsilon(1e-3));

    const auto bad = dir.write("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    CHECK(error_of([&] { read_obj(bad); }).find("b.obj:4: vertex index 7 out of range (3 vertices so far)") !=
          std::string::npos);
    const auto bad2 = dir.write("c.obj", "v 0 0 0\nv 1 0 0.0.0\n");
    CHECK(error_of([&] { read_obj(bad2); }).find("c.obj:2: malformed number '0.0.0'") != std::string::npos);
    CHECK(error_of([&] { read_obj(dir.path / "missing.obj"); }).find("cannot open") != std::string::npos);
}
