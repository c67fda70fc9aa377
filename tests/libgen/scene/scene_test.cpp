#include <doctest/doctest.h>

#include <libgen/io/mgf_reader.h>
#include <libgen/scene/scene.h>
#include <libgen/io/scene_input.h>

#include "test_util.h"

using namespace bsdf;

TEST_CASE("scene: faces, triangles, sides and summaries") {
    Scene s;
    REQUIRE(s.materials.size() == 1);
    CHECK(s.materials[kInvisibleMaterial].is_invisible());
    const auto white = s.add_material(Material::lambertian("white", 0.5));
    const auto mirror = s.add_material(Material::mirror("mirror", Rgb::grey(0.9)));
    const std::uint32_t v[5] = {s.add_vertex({0, 0, 0}), s.add_vertex({2, 0, 0}), s.add_vertex({2, 1, 0}),
                                s.add_vertex({0, 1, 0}), s.add_vertex({4, 0, 0})};
    const auto obj = s.object_index("panel");
    CHECK(s.object_index("panel") == obj);
    const auto f = s.add_face(std::vector<std::uint32_t>{v[0], v[1], v[2], v[3]}, white, mirror, obj);
    REQUIRE(f);
    CHECK(!s.add_face(std::vector<std::uint32_t>{v[0], v[1], v[4]}, white, white, obj));  // collinear
    CHECK(s.face_count() == 1);
    CHECK(s.triangle_count() == 2);
    CHECK(s.total_area() == doctest::Approx(2.0));
    CHECK(s.normal(0) == Vec3{0, 0, 1});
    CHECK(&s.material(0, Side::front) == &s.materials[white]);
    CHECK(&s.material(1, Side::back) == &s.materials[mirror]);
    CHECK(s.faces_per_object().at("panel") == 1);
    CHECK(s.faces_per_material().at("white") == 1);
    CHECK(s.area_per_material().at("white") == doctest::Approx(2.0));
    const Bounds b = s.bounds();  // only vertices used by faces
    CHECK(b.hi.x == 2);
    CHECK(b.size().y == 1);
    CHECK(s.find_material("mirror") == mirror);
    CHECK(!s.find_material("nothing"));
}

TEST_CASE("scene: append shares equal materials by name, keeps different ones apart") {
    Scene a = read_mgf_string("m w =\n\trd .5\nv a =\n\tp 0 0 0\nv b =\n\tp 1 0 0\nv c =\n\tp 0 1 0\nf a b c\n", "a");
    const Scene b = read_mgf_string("m w =\n\trd .5\nv a =\n\tp 0 0 1\nv b =\n\tp 1 0 1\nv c =\n\tp 0 1 1\nf a b c\n"
                                    "m w =\n\trd .2\nf a c b\n", "b");
    a.append(b);
    CHECK(a.face_count() == 3);
    CHECK(a.materials.size() == 3);  // void, w (0.5), w (0.2)
    CHECK(a.faces[1].material[0] == a.faces[0].material[0]);
    CHECK(a.faces[2].material[0] != a.faces[0].material[0]);
    CHECK(a.vertices[a.triangles[1].v[0]].z == 1);
}

TEST_CASE("scene_input: formats by extension, several files in one scene, units") {
    CHECK(format_of("a.MGF") == SceneFormat::mgf);
    CHECK(format_of("a.obj") == SceneFormat::obj);
    CHECK(format_of("a.stl") == SceneFormat::mesh);
    CHECK(format_of("a.rad") == SceneFormat::radiance);
    CHECK(format_of("blinds") == SceneFormat::radiance);
    CHECK(format_of("blinds", true) == SceneFormat::mgf);   // genBSDF +mgf
    CHECK(format_of("a.obj", true) == SceneFormat::obj);
    CHECK(format_of("a.rad", true) == SceneFormat::mgf);
    testutil::TempDir dir;
    const auto mat = dir.write("mat.rad", "void plastic m 0 0 5 .5 .5 .5 0 0\n");
    const auto geo = dir.write("geo.rad", "m polygon p 0 0 9 0 0 0 1 0 0 0 1 0\n");
    const auto obj = dir.write("mm.obj", "v 0 0 0\nv 1000 0 0\nv 0 1000 0\nf 1 2 3\n");
    ReadOptions o;
    o.obj_unit = 0.001;
    // Radiance files first (metres), then an OBJ in millimetres brought to metres.
    const Scene s = load_scene({mat, geo, obj}, o);
    CHECK(s.face_count() == 2);
    CHECK(s.meters_per_unit == 1.0);
    CHECK(s.total_area() == doctest::Approx(1.0));
    CHECK(testutil::error_of([&] { load_scene(std::vector<std::filesystem::path>{}, {}); }) == "no scene files given");
}
