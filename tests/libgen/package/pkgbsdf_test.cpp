// BSDF proxy scenes and geometry packaging (spec/pkgbsdf.md; issue 6).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <libgen/io/mgf_reader.h>
#include <libgen/io/obj_writer.h>
#include <libgen/package/pkgbsdf.h>
#include <libgen/io/radiance_reader.h>

#include "test_util.h"

using namespace bsdf;

namespace {

std::string bsdf_file(const std::string& name) {
    const std::filesystem::path local = std::filesystem::path(FASTBSDF_TEST_DATA) / "bsdf" / name;
    if (std::filesystem::exists(local)) return local.string();
    return (std::filesystem::path(FASTBSDF_SHARED_DATA) / "xml" / name).string();
}

// The message of the UsageError thrown by f, or "" if none (testutil::error_of
// for InputError).
template <class F>
std::string usage_error_of(F&& f) {
    try {
        f();
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// A scene's faces split into the proxies (material m_<name>...) and the rest.
struct SplitScene {
    Scene scene;
    std::vector<std::size_t> proxies, geometry;
    double geometry_area = 0;
    Bounds geometry_bounds;
};
// The proxies' BSDF materials name their XML file bare, found next to the scene:
// the scene is read as if it lay in the test data's folder.
SplitScene split(const std::string& rad) {
    SplitScene s{read_radiance_string(rad, "proxy.rad", {}, std::filesystem::path(FASTBSDF_TEST_DATA) / "bsdf"), {}, {},
                 0, {}};
    for (std::size_t f = 0; f < s.scene.faces.size(); ++f) {
        const std::string& m = s.scene.materials[s.scene.faces[f].material[0]].name();
        (m.rfind("m_", 0) == 0 ? s.proxies : s.geometry).push_back(f);
    }
    for (std::uint32_t t = 0; t < s.scene.triangle_count(); ++t) {
        const Triangle& tri = s.scene.triangles[t];
        const std::string& m = s.scene.materials[s.scene.faces[tri.face].material[0]].name();
        if (m.rfind("m_", 0) == 0) continue;
        s.geometry_area += s.scene.area(t);
        for (auto v : tri.v) s.geometry_bounds.extend(s.scene.vertices[v]);
    }
    return s;
}

// The slats of the packaging tests, in centimetres (inside 45 x 20 x 2.54 cm).
const char* kSlatsCm =
    "# two slats\nm alu =\n\tc\n\trd 0.6\n"
    "v a =\n\tp -22.5 -5 -2\nv b =\n\tp 22.5 -5 -2\nv c =\n\tp 22.5 -5 -0.5\nv d =\n\tp -22.5 -5 -0.5\n"
    "f a b c d\nxf -t 0 10 0\nf a b c d\nxf\n";

}  // namespace

TEST_CASE("pkgbsdf: names follow SDclipName (pkgbsdf.md §3)") {
    CHECK(proxy_base_name("dir/sub/blind_ex.xml") == "blind_ex");
    CHECK(proxy_base_name("blind.v2.XML") == "blind.v2");
    CHECK(proxy_base_name("a.xml") == "a.xml");     // '.' as second character: kept (reference quirk)
    CHECK(proxy_base_name(".xml") == ".xml");
    CHECK(proxy_base_name("ab.xml") == "ab");
    CHECK(proxy_base_name("x.y/plain") == "plain");  // a '.' before the last '/' does not count
    CHECK(proxy_base_name(std::string(200, 'n') + ".xml") == std::string(127, 'n'));
    CHECK(has_xml_extension("a.xml"));
    CHECK(has_xml_extension("BLIND.XmL"));
    CHECK(!has_xml_extension(".xml"));
    CHECK(!has_xml_extension("blind.xmlx"));
    CHECK(!has_xml_extension("blind.mgf"));
}

TEST_CASE("pkgbsdf: proxy text matches the reference layout (pkgbsdf.md §4.1 example)") {
    ProxySource src;
    src.path = "some/dir/blind_ex.xml";
    src.name = "blind_ex";
    src.width = 0.5;
    src.height = 0.4;
    src.thickness = 0.01;
    src.has_geometry = true;
    const auto faces = proxy_faces(src);
    REQUIRE(faces.size() == 1);  // no non-diffuse back reflection: front proxy only
    const std::string expected =
        "# Produced by: pkgBSDF blind_ex.xml\n"
        "void BSDF m_blind_ex_f\n6 0.0100004 blind_ex.xml 0 1 0 .\n0\n0\n\n"
        "m_blind_ex_f polygon blind_ex_f\n0\n0\n12\n"
        "\t-2.500000e-01\t-2.000000e-01\t2.000000e-07\n"
        "\t2.500000e-01\t-2.000000e-01\t2.000000e-07\n"
        "\t2.500000e-01\t2.000000e-01\t2.000000e-07\n"
        "\t-2.500000e-01\t2.000000e-01\t2.000000e-07\n\n";
    CHECK(proxy_scene_text(src, faces, "pkgBSDF") == expected);

    src.material_name = "Venetian";
    src.manufacturer = "LBNL";
    src.nondiffuse_back_reflection = true;
    const auto both = proxy_faces(src);
    REQUIRE(both.size() == 2);
    CHECK(both[1].material == "m_blind_ex_b");
    CHECK(both[1].surface == "blind_ex_b");
    CHECK(both[1].thickness == doctest::Approx(-0.0100004));
    CHECK(both[1].z == doctest::Approx(-0.0100002));
    const std::string text = proxy_scene_text(src, both, "pkgBSDF");
    CHECK(text.find("# Material 'Venetian' by 'LBNL'\n\nvoid BSDF m_blind_ex_f\n") != std::string::npos);
    CHECK(text.find("void BSDF m_blind_ex_b\n6 -0.0100004 blind_ex.xml 0 1 0 .\n") != std::string::npos);
    CHECK(text.find("\t-2.500000e-01\t-2.000000e-01\t-1.000020e-02\n") != std::string::npos);

    // Without geometry: one proxy at z = 0 without suffix, thickness 0.
    src.has_geometry = false;
    const auto flat = proxy_faces(src);
    REQUIRE(flat.size() == 1);
    CHECK(flat[0].surface == "blind_ex");
    CHECK(proxy_scene_text(src, flat, "p").find("void BSDF m_blind_ex\n6 0 blind_ex.xml 0 1 0 .\n") !=
          std::string::npos);
}

TEST_CASE("pkgbsdf: the frads blinds file gives proxies of its dimensions and its geometry") {
    const ProxySource src = read_proxy_source(bsdf_file("frads_blinds30_klems.xml"));
    CHECK(src.name == "frads_blinds30_klems");
    CHECK(src.width == doctest::Approx(2.71));
    CHECK(src.height == doctest::Approx(1.71));
    CHECK(src.thickness == doctest::Approx(0.031650635094611));
    REQUIRE(src.has_geometry);
    CHECK(src.mgf_unit == "meter");
    CHECK(!src.nondiffuse_back_reflection);  // blocks: Transmission/Reflection Back only

    const auto faces = proxy_faces(src);
    const std::string rad =
        proxy_scene_text(src, faces, "pkgbsdf") + mgf_to_radiance(src.mgf_metres, "frads_blinds30_klems.xml");
    const SplitScene s = split(rad);
    REQUIRE(s.proxies.size() == 1);
    const Face& front = s.scene.faces[s.proxies[0]];
    Bounds pb;
    for (auto v : front.loop) pb.extend(s.scene.vertices[v]);
    CHECK(pb.size().x == doctest::Approx(2.71));
    CHECK(pb.size().y == doctest::Approx(1.71));
    CHECK(pb.lo.z == doctest::Approx(0.031650635094611 * 0.00002));
    CHECK(rad.find("6 0.0316519 frads_blinds30_klems.xml 0 1 0 .") != std::string::npos);

    // The geometry: 76 faces, 17.63865 m^2, the embedded MGF's box (computed
    // independently from the MGF text).
    CHECK(s.geometry.size() == 76);
    CHECK(s.geometry_area == doctest::Approx(17.63865).epsilon(1e-9));
    CHECK(s.geometry_bounds.lo.x == doctest::Approx(-1.53));
    CHECK(s.geometry_bounds.lo.y == doctest::Approx(-1.855));
    CHECK(s.geometry_bounds.lo.z == doctest::Approx(-0.131650635095));
    CHECK(s.geometry_bounds.hi.x == doctest::Approx(1.52));
    CHECK(s.geometry_bounds.hi.y == doctest::Approx(0.885));
    CHECK(std::fabs(s.geometry_bounds.hi.z) < 1e-12);
    const GeometrySummary g = summarize_mgf(src.mgf_metres, "frads");
    CHECK(g.faces == 76);
    CHECK(g.area == doctest::Approx(s.geometry_area).epsilon(1e-12));
}

TEST_CASE("pkgbsdf: a non-diffuse back reflection gives the back proxy (pyradiance TT3 blinds)") {
    const ProxySource src = read_proxy_source(bsdf_file("pyradiance_blindsT3_tt3_recoverline.xml"));
    CHECK(src.nondiffuse_back_reflection);
    const auto faces = proxy_faces(src);
    REQUIRE(faces.size() == 2);
    CHECK(faces[0].offset == doctest::Approx(0.048591));
    CHECK(faces[1].offset == doctest::Approx(-0.048591));
    CHECK(faces[1].hi.x - faces[1].lo.x == doctest::Approx(6.096));
    CHECK(faces[1].hi.y - faces[1].lo.y == doctest::Approx(1.5367));
    const GeometrySummary g = summarize_mgf(src.mgf_metres, "pyradiance");
    CHECK(g.faces == 311);
    CHECK(g.area == doctest::Approx(34.32413190916859).epsilon(1e-9));
    CHECK(g.lo.x == doctest::Approx(-3.048));
    CHECK(g.hi.y == doctest::Approx(0.76835));
    CHECK(g.lo.z == doctest::Approx(-0.048591));
    CHECK(check_geometry_box(g, src.width, src.height, src.thickness).empty());
}

TEST_CASE("pkgbsdf: files without geometry, without BSDF data, with bad MGF") {
    const ProxySource flat = read_proxy_source(bsdf_file("radiance_testBSDF_tt3.xml"));
    CHECK(!flat.has_geometry);
    CHECK(flat.width == doctest::Approx(0.45));
    CHECK(flat.height == doctest::Approx(0.20));
    const auto faces = proxy_faces(flat);
    REQUIRE(faces.size() == 1);
    CHECK(faces[0].z == 0);

    using testutil::error_of;
    CHECK(error_of([] { read_proxy_source("/no/such/file.xml"); }).find("/no/such/file.xml: cannot open file") == 0);
    CHECK(error_of([] { mgf_to_radiance("v a =\n\tp 0 0 0\nf a b c\n", "bad"); }) == "bad:3: undefined vertex 'b'");
    CHECK(error_of([] { mgf_to_radiance("frobnicate 1 2\nf\n", "bad"); }) == "bad:2: face needs at least 3 vertices");

    testutil::TempDir dir;
    const auto nobsdf = dir.write("nobsdf.xml",
                           "<?xml version=\"1.0\"?>\n<WindowElement><FileType>BSDF</FileType><Optical><Layer>"
                           "<Material><Width>1</Width><Height>1</Height></Material>"
                           "<DataDefinition><IncidentDataStructure>Columns</IncidentDataStructure></DataDefinition>"
                           "</Layer></Optical></WindowElement>\n");
    CHECK(error_of([&] { read_proxy_source(nobsdf.string()); }) ==
          nobsdf.string() + ": no Visible BSDF data in the document");
}

TEST_CASE("pkgbsdf: embedding touches only the Geometry element and reads back") {
    const std::string path = bsdf_file("radiance_testBSDF_tt3.xml");
    const std::string xml = slurp(path);
    const std::string out = embed_geometry(xml, path, kSlatsCm, "Centimeter");
    const std::size_t at = xml.find("<Geometry></Geometry>");
    REQUIRE(at != std::string::npos);
    CHECK(out.compare(0, at, xml, 0, at) == 0);
    const std::string tail = xml.substr(at + std::string("<Geometry></Geometry>").size());
    CHECK(out.substr(out.size() - tail.size()) == tail);
    CHECK(out.find("<Geometry format=\"MGF\"><MGFblock unit=\"centimeter\"># two slats\nm alu =") != std::string::npos);

    // Replacing: packaging again swaps the block, it does not add one.
    const std::string again = embed_geometry(out, path, "v a =\n\tp 0 0 0\n", "meter");
    CHECK(again.find("MGFblock unit=\"meter\"") != std::string::npos);
    CHECK(again.find("two slats") == std::string::npos);
    CHECK(again.find("<MGFblock") == again.rfind("<MGFblock"));

    // No Geometry element: added after Material; self-closing: replaced; WINDOW's
    // slat parameters inside Geometry are kept; special characters escaped.
    std::string none = xml;
    none.erase(at, std::string("<Geometry></Geometry>").size());
    const std::string added = embed_geometry(none, path, kSlatsCm, "meter");
    CHECK(added.find("</Material>\n\t<Geometry format=\"MGF\"><MGFblock unit=\"meter\">") != std::string::npos);
    std::string self = xml;
    self.replace(at, std::string("<Geometry></Geometry>").size(), "<Geometry/>");
    CHECK(embed_geometry(self, path, kSlatsCm, "meter").find("<Geometry format=\"MGF\"><MGFblock") != std::string::npos);
    std::string params = xml;
    params.replace(at, std::string("<Geometry></Geometry>").size(), "<Geometry>\n\t\t<Spacing>0.008</Spacing>\n\t</Geometry>");
    const std::string kept = embed_geometry(params, path, "# a < b & c\n" + std::string(kSlatsCm), "meter");
    CHECK(kept.find("<Spacing>0.008</Spacing>") != std::string::npos);
    CHECK(kept.find("# a &lt; b &amp; c\n") != std::string::npos);

    CHECK(usage_error_of([&] { embed_geometry(xml, path, kSlatsCm, "furlong"); }) ==
          "unknown unit 'furlong' (meter, foot, inch, centimeter, millimeter)");
    CHECK(testutil::error_of([&] { embed_geometry(xml, path, "  \n", "meter"); }) ==
          path + ": the geometry to embed is empty");
    CHECK(testutil::error_of([&] { embed_geometry("<not-a-bsdf/>", "x.xml", kSlatsCm, "meter"); }) ==
          "x.xml:1: not a BSDF file: root element is 'not-a-bsdf', not WindowElement");
}

TEST_CASE("pkgbsdf: packaged geometry extracts to the same faces (MGF in cm, OBJ in mm)") {
    const std::string path = bsdf_file("radiance_testBSDF_tt3.xml");
    const std::string xml = slurp(path);
    testutil::TempDir dir;
    const auto mgf = dir.write("slats.mgf", kSlatsCm);
    const Scene original = read_mgf(mgf);  // coordinates in cm

    const EmbeddableGeometry g = geometry_for_embedding(mgf.string(), 0.01);
    CHECK(g.mgf == kSlatsCm);  // MGF without includes is kept as written
    CHECK(g.summary.faces == 2);
    CHECK(g.summary.area == doctest::Approx(2 * 0.45 * 0.015));
    CHECK(check_geometry_box(g.summary, 0.45, 0.20, 0.0254).empty());

    const auto packaged = dir.write("packaged.xml", embed_geometry(xml, path, g.mgf, "centimeter"));
    const ProxySource src = read_proxy_source(packaged.string());
    REQUIRE(src.has_geometry);
    const Scene back = read_radiance_string(mgf_to_radiance(src.mgf_metres, "packaged"), "packaged.rad");
    REQUIRE(back.face_count() == original.face_count());
    for (std::size_t f = 0; f < back.faces.size(); ++f) {
        REQUIRE(back.faces[f].loop.size() == original.faces[f].loop.size());
        for (std::size_t k = 0; k < back.faces[f].loop.size(); ++k) {
            const Vec3 a = original.vertices[original.faces[f].loop[k]] * 0.01;
            const Vec3 b = back.vertices[back.faces[f].loop[k]];
            CHECK(length(a - b) < 1e-9);
        }
    }

    // The same slats as OBJ in millimetres.
    Scene mm;
    const std::uint32_t m = mm.add_material(Material::lambertian("alu", 0.6));
    for (double y : {-50.0, 50.0}) {
        const std::uint32_t v[4] = {mm.add_vertex({-225, y, -20}), mm.add_vertex({225, y, -20}),
                                    mm.add_vertex({225, y, -5}), mm.add_vertex({-225, y, -5})};
        mm.add_face(v, m, m, 0);
    }
    std::ostringstream obj;
    write_obj(obj, mm);
    const auto objf = dir.write("slats.obj", obj.str());
    const EmbeddableGeometry go = geometry_for_embedding(objf.string(), 0.001);
    CHECK(go.summary.area == doctest::Approx(2 * 0.45 * 0.015));
    CHECK(go.summary.lo.z == doctest::Approx(-0.02));
    const auto packaged_obj = dir.write("packaged_obj.xml", embed_geometry(xml, path, go.mgf, "millimeter"));
    const ProxySource so = read_proxy_source(packaged_obj.string());
    CHECK(so.mgf_unit == "millimeter");
    const Scene bo = read_radiance_string(mgf_to_radiance(so.mgf_metres, "packaged_obj"), "o.rad");
    REQUIRE(bo.face_count() == 2);
    for (std::size_t f = 0; f < 2; ++f)
        for (std::size_t k = 0; k < 4; ++k)
            CHECK(length(bo.vertices[bo.faces[f].loop[k]] - mm.vertices[mm.faces[f].loop[k]] * 0.001) < 1e-9);
    CHECK(bo.total_area() == doctest::Approx(2 * 0.45 * 0.015));
}

TEST_CASE("pkgbsdf: wrapBSDF -f assignments when packaging (xml-format.md §10)") {
    const std::string path = bsdf_file("radiance_testBSDF_tt3.xml");
    const std::string xml = slurp(path);
    std::vector<std::string> warnings;
    const std::string out =
        assign_material_fields(xml, path, {{"w", "0.5"}, {"Name", "A & B"}, {"foo", "bar"}}, "Meter", warnings);
    // In place: the Width line keeps its position; Name escaped; unknown appended last.
    CHECK(out.find("\t\t<Height unit=\"centimeter\">20</Height>\n\t\t<Width unit=\"meter\">0.5</Width>\n") !=
          std::string::npos);
    CHECK(out.find("<Name>A &amp; B</Name>") != std::string::npos);
    CHECK(out.find("\t\t<foo>bar</foo>\n\t</Material>") != std::string::npos);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("foo") != std::string::npos);

    // A WINDOW-style file without Width/Height: pkgbsdf could not make proxies from
    // it; packaging says so, and -f supplies them.
    std::string bare = xml;
    for (const char* tag : {"\t\t<Height unit=\"centimeter\">20</Height>\n", "\t\t<Width unit=\"centimeter\">45</Width>\n"}) {
        const std::size_t at = bare.find(tag);
        REQUIRE(at != std::string::npos);
        bare.erase(at, std::strlen(tag));
    }
    PackageRequest req;
    req.mgf = kSlatsCm;
    req.unit = "centimeter";
    PackageResult r = package_geometry(bare, path, req);
    CHECK(r.width == 0);
    CHECK(r.thickness == doctest::Approx(0.0254));
    REQUIRE(r.warnings.size() == 1);
    CHECK(r.warnings[0].find("no Width and Height") != std::string::npos);
    req.fields = {{"w", "45"}, {"h", "20"}};
    r = package_geometry(bare, path, req);
    CHECK(r.warnings.empty());
    CHECK(r.width == doctest::Approx(0.45));
    CHECK(r.height == doctest::Approx(0.20));
    CHECK(r.xml.find("\t\t<Width unit=\"centimeter\">45</Width>\n\t\t<Height unit=\"centimeter\">20</Height>\n\t</Material>") !=
          std::string::npos);
    testutil::TempDir dir;
    const ProxySource src = read_proxy_source(dir.write("fixed.xml", r.xml).string());
    CHECK(src.has_geometry);
    CHECK(proxy_faces(src).size() == 1);

    CHECK(usage_error_of([&] { assign_material_fields(xml, path, {{"w", "1"}}, "parsec", warnings); }) ==
          "unknown unit 'parsec' (meter, foot, inch, centimeter, millimeter)");
    CHECK(usage_error_of([&] { assign_material_fields("<WindowElement/>", path, {{"w", "1"}}, "meter", warnings); }) ==
          path + ": no Material element to assign fields in");
}

TEST_CASE("pkgbsdf: centring packaged geometry as genBSDF does") {
    testutil::TempDir dir;
    // A slat from x = 0 to 45 cm, y = 0 to 1 cm: centre (22.5, 0.5) cm.
    const auto f = dir.write("slat.mgf", "v a =\n\tp 0 0 -1\nv b =\n\tp 45 0 -1\nv c =\n\tp 45 1 -1\nf a b c\n");
    EmbeddableGeometry g = geometry_for_embedding(f.string(), 0.01);
    CHECK(check_geometry_box(g.summary, 0.45, 0.2, 0.0254).size() == 1);  // not centred
    center_in_xy(g, 0.01);
    CHECK(g.mgf.rfind("xf -t -22.500000 -0.500000 0\nv a =", 0) == 0);
    CHECK(g.mgf.size() > 3);
    CHECK(g.mgf.substr(g.mgf.size() - 3) == "xf\n");
    CHECK(g.summary.lo.x == doctest::Approx(-0.225));
    CHECK(g.summary.hi.y == doctest::Approx(0.005));
    CHECK(check_geometry_box(g.summary, 0.45, 0.2, 0.0254).empty());
    // The text says the same as the summary.
    const GeometrySummary back = summarize_mgf("xf -s 0.01000\n" + g.mgf + "xf\n", "centred");
    CHECK(back.lo.x == doctest::Approx(-0.225));
    CHECK(back.hi.x == doctest::Approx(0.225));
    CHECK(back.lo.y == doctest::Approx(-0.005));
}

TEST_CASE("pkgbsdf: MGF with includes is expanded before embedding") {
    testutil::TempDir dir;
    dir.write("slats.mgf", kSlatsCm);
    const auto top = dir.write("top.mgf", "# device\ni slats.mgf\ni slats.mgf -t 0 0 -0.5\n");
    const EmbeddableGeometry g = geometry_for_embedding(top.string(), 0.01);
    CHECK(g.mgf.find("\ni ") == std::string::npos);
    CHECK(g.summary.faces == 4);
    CHECK(g.summary.area == doctest::Approx(4 * 0.45 * 0.015));
    const Scene expanded = read_mgf_string(g.mgf, "expanded");
    CHECK(expanded.face_count() == 4);
    CHECK(expanded.bounds().lo.z == doctest::Approx(-2.5));  // file units (cm) kept
}

TEST_CASE("pkgbsdf: geometry box checks (pkgbsdf.md §6 items 1 and 4)") {
    GeometrySummary g;
    g.faces = 1;
    g.lo = {-0.25, -0.2, -0.01};
    g.hi = {0.25, 0.2, 0};
    CHECK(check_geometry_box(g, 0.5, 0.4, 0.01).empty());
    CHECK(check_geometry_box(g, 0.6, 0.5, 0.02).empty());  // smaller than the box is fine
    CHECK(check_geometry_box(g, 0.4, 0.4, 0.01).size() == 1);
    g.lo.x += 0.1;
    g.hi.x += 0.1;
    CHECK(check_geometry_box(g, 0.5, 0.4, 0.01).size() == 1);  // not centred
    g = GeometrySummary{1, 0, {-0.25, -0.2, 0}, {0.25, 0.2, 0.01}};
    CHECK(check_geometry_box(g, 0.5, 0.4, 0.01).size() == 1);  // in front of z = 0
}

TEST_CASE("pkgbsdf: input names are searched on RAYPATH (pkgbsdf.md §2)") {
    testutil::TempDir a, b;
    b.write("lib.xml", "x");
    const char* old = std::getenv("RAYPATH");
    const std::string saved = old ? old : "";
    setenv("RAYPATH", (a.path.string() + ":" + b.path.string()).c_str(), 1);
    CHECK(resolve_bsdf_path("lib.xml") == (b.path / "lib.xml").string());
    a.write("lib.xml", "y");  // the first directory wins
    CHECK(resolve_bsdf_path("lib.xml") == (a.path / "lib.xml").string());
    CHECK(testutil::error_of([] { resolve_bsdf_path("other.xml"); }) ==
          "other.xml: cannot find file (searched RAYPATH " + a.path.string() + ":" + b.path.string() + ")");
    // Absolute names are used as given, not searched.
    CHECK(resolve_bsdf_path((b.path / "lib.xml").string()) == (b.path / "lib.xml").string());
    CHECK(testutil::error_of([&] { resolve_bsdf_path((b.path / "none.xml").string()); }) ==
          (b.path / "none.xml").string() + ": cannot open file (no such file)");
    if (old) setenv("RAYPATH", saved.c_str(), 1);
    else unsetenv("RAYPATH");
}
