#include <doctest/doctest.h>

#include <libgen/io/mesh_reader.h>
#include <libgen/io/scene_input.h>

#include "test_util.h"

using namespace bsdf;

TEST_CASE("mesh_reader: OFF, STL and PLY through OpenMesh") {
    testutil::TempDir dir;
    const auto off = dir.write("cube.off",
                               "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                               "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
    testutil::Warnings w;
    const Scene c = load_scene(off, w.options());
    CHECK(w.list.empty());
    CHECK(c.face_count() == 6);
    CHECK(c.triangle_count() == 12);
    CHECK(c.total_area() == doctest::Approx(6.0));
    CHECK(c.faces_per_object().at("cube") == 6);
    CHECK(c.materials[c.faces[0].material[0]].albedo({0, 0, -1}, {0, 0, 1}, Side::front).reflect ==
          doctest::Approx(0.5).epsilon(1e-3));
    // Outward normals: the cube's volume by the divergence theorem is +1.
    double vol = 0;
    for (const Triangle& t : c.triangles)
        vol += dot(c.vertices[t.v[0]], cross(c.vertices[t.v[1]], c.vertices[t.v[2]])) / 6;
    CHECK(vol == doctest::Approx(1.0));

    const auto stl = dir.write("two.stl",
                               "solid two\n"
                               "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\nvertex 2 1 0\nendloop\nendfacet\n"
                               "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 1 0\nvertex 0 1 0\nendloop\nendfacet\n"
                               "endsolid two\n");
    const Scene s = load_scene(stl, {});
    CHECK(s.face_count() == 2);
    CHECK(s.total_area() == doctest::Approx(2.0));
    CHECK(s.normal(0).z == doctest::Approx(1.0));

    const auto ply = dir.write("tri.ply",
                               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 -1\n1 0 -1\n0 1 -1\n3 0 1 2\n");
    const Scene p = load_scene(ply, {});
    CHECK(p.face_count() == 1);
    CHECK(p.total_area() == doctest::Approx(0.5));
    CHECK(p.bounds().lo.z == doctest::Approx(-1.0));
}

TEST_CASE("mesh_reader: non-manifold faces are reported and kept; missing files are errors") {
    testutil::TempDir dir;
    // Three triangles on one edge (a "book" of pages): not a 2-manifold.
    const auto off = dir.write("book.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n");
    testutil::Warnings w;
    const Scene s = read_mesh(off, w.options());
    CHECK(s.face_count() == 3);  // kept, with duplicated vertices
    CHECK(s.total_area() == doctest::Approx(1.5));
    CHECK(w.any("book.off: OpenMesh reported 1 non-manifold face(s)"));
    CHECK(testutil::error_of([&] { read_mesh(dir.path / "none.ply"); }).find("cannot open") != std::string::npos);
}
