// End-to-end runs of build/bin/pkgbsdf (spec/pkgbsdf.md; issue 6). The expected
// figures come from parsers written here, independent of libgen: a Radiance
// primitive reader for the output, and an MGF face reader (v, p, f, xf -t) for the
// embedded geometry.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <libreduce/xml/bsdf_document.h>
#include <libreduce/xml/xml_reader.h>

#include "run_tool.h"

using testing::read_file;
using testing::run_tool;
using testing::TempDir;
using testing::write_file;

namespace {

using P3 = std::array<double, 3>;

struct Box {
    P3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    void add(const P3& p) {
        for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], p[i]), hi[i] = std::max(hi[i], p[i]);
    }
};

// Newell area of a planar polygon.
double polygon_area(const std::vector<P3>& v) {
    P3 n{0, 0, 0};
    for (std::size_t k = 0; k < v.size(); ++k) {
        const P3& a = v[k];
        const P3& b = v[(k + 1) % v.size()];
        n[0] += a[1] * b[2] - a[2] * b[1];
        n[1] += a[2] * b[0] - a[0] * b[2];
        n[2] += a[0] * b[1] - a[1] * b[0];
    }
    return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

struct Polygon {
    std::string modifier, id;
    std::vector<P3> v;
};
struct Primitive {
    std::string modifier, type, id;
    std::vector<std::string> strings;
    std::vector<double> reals;
};

// Radiance scene text: comments dropped, then "mod type id n s.. n i.. n r..".
std::vector<Primitive> parse_radiance(const std::string& text) {
    std::istringstream lines(text);
    std::string words;
    for (std::string l; std::getline(lines, l);) {
        const auto b = l.find_first_not_of(" \t");
        if (b != std::string::npos && l[b] == '#') continue;
        words += l + '\n';
    }
    std::istringstream in(words);
    std::vector<Primitive> out;
    Primitive p;
    while (in >> p.modifier >> p.type >> p.id) {
        std::size_t n;
        in >> n;
        p.strings.assign(n, "");
        for (auto& s : p.strings) in >> s;
        in >> n;
        for (std::size_t i = 0; i < n; ++i) in >> words;
        in >> n;
        p.reals.assign(n, 0);
        for (auto& r : p.reals) in >> r;
        REQUIRE(in);
        out.push_back(p);
    }
    return out;
}

struct SceneFigures {
    std::vector<Polygon> proxies;  // polygons with a BSDF modifier
    std::vector<Primitive> bsdf_materials;
    std::size_t faces = 0;
    double area = 0;
    Box box;
};
SceneFigures figures(const std::string& rad) {
    SceneFigures f;
    std::vector<std::string> bsdf_names;
    for (const Primitive& p : parse_radiance(rad)) {
        if (p.type == "BSDF") {
            f.bsdf_materials.push_back(p);
            bsdf_names.push_back(p.id);
            continue;
        }
        if (p.type != "polygon") continue;
        Polygon poly{p.modifier, p.id, {}};
        REQUIRE(p.reals.size() % 3 == 0);
        for (std::size_t i = 0; i < p.reals.size(); i += 3) poly.v.push_back({p.reals[i], p.reals[i + 1], p.reals[i + 2]});
        if (std::find(bsdf_names.begin(), bsdf_names.end(), p.modifier) != bsdf_names.end()) {
            f.proxies.push_back(poly);
            continue;
        }
        ++f.faces;
        f.area += polygon_area(poly.v);
        for (const P3& q : poly.v) f.box.add(q);
    }
    return f;
}

// Faces of MGF text with only translations (what genBSDF embeds for these files).
struct MgfFigures {
    std::size_t faces = 0;
    double area = 0;
    Box box;
};
MgfFigures mgf_figures(const std::string& text, double scale) {
    std::map<std::string, P3> vertices;
    std::string current;
    std::vector<P3> shift{{0, 0, 0}};
    MgfFigures m;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        std::istringstream w(line);
        std::string k;
        if (!(w >> k)) continue;
        if (k == "v") {
            w >> current;
            vertices[current] = {0, 0, 0};
        } else if (k == "p") {
            P3& p = vertices[current];
            w >> p[0] >> p[1] >> p[2];
        } else if (k == "xf") {
            std::string a;
            if (!(w >> a)) {
                shift.pop_back();
                continue;
            }
            REQUIRE(a == "-t");
            P3 d;
            w >> d[0] >> d[1] >> d[2];
            shift.push_back({shift.back()[0] + d[0], shift.back()[1] + d[1], shift.back()[2] + d[2]});
        } else if (k == "f") {
            std::vector<P3> v;
            for (std::string id; w >> id;) {
                const P3 p = vertices.at(id);
                v.push_back({(p[0] + shift.back()[0]) * scale, (p[1] + shift.back()[1]) * scale,
                             (p[2] + shift.back()[2]) * scale});
            }
            ++m.faces;
            m.area += polygon_area(v);
            for (const P3& q : v) m.box.add(q);
        }
    }
    return m;
}

std::string unescape(std::string s) {
    const std::pair<const char*, const char*> ents[] = {{"&lt;", "<"}, {"&gt;", ">"}, {"&#xD;", "\r"}, {"&amp;", "&"}};
    for (const auto& [e, c] : ents)
        for (std::size_t at; (at = s.find(e)) != std::string::npos;) s.replace(at, std::strlen(e), c);
    return s;
}

// The MGFblock text of an XML file ("" if none).
std::string mgf_block(const std::string& xml) {
    const std::size_t open = xml.find("<MGFblock");
    if (open == std::string::npos) return {};
    const std::size_t b = xml.find('>', open) + 1;
    return unescape(xml.substr(b, xml.find("</MGFblock>", b) - b));
}

std::string test_data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + name; }

// Runs in `dir` (pkgbsdf writes <name>.rad into the current directory).
struct InDir {
    std::filesystem::path saved = std::filesystem::current_path();
    explicit InDir(const std::filesystem::path& d) { std::filesystem::current_path(d); }
    ~InDir() { std::filesystem::current_path(saved); }
};

std::size_t files_in(const std::filesystem::path& dir) {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
    return n;
}

// The scene of one XML file checked against the file itself (acceptance 1 and 2).
void check_scene(const std::string& xml_path, const std::string& rad) {
    const bsdf::BsdfDocument doc = bsdf::read_bsdf_document(xml_path);
    const double w = doc.material.width.value(), h = doc.material.height.value();
    const double t = doc.material.thickness.value_or(0);
    const SceneFigures s = figures(rad);
    REQUIRE(!s.proxies.empty());
    REQUIRE(s.proxies.size() == s.bsdf_materials.size());
    for (std::size_t i = 0; i < s.proxies.size(); ++i) {
        const Polygon& p = s.proxies[i];
        Box b;
        for (const P3& q : p.v) b.add(q);
        REQUIRE(p.v.size() == 4);
        CHECK(b.hi[0] - b.lo[0] == doctest::Approx(w).epsilon(1e-6));
        CHECK(b.hi[1] - b.lo[1] == doctest::Approx(h).epsilon(1e-6));
        CHECK(b.hi[0] + b.lo[0] == doctest::Approx(0).epsilon(1e-9));
        // Counter-clockwise from +Z (pkgbsdf.md §4.1).
        const double nz = (p.v[1][0] - p.v[0][0]) * (p.v[2][1] - p.v[0][1]) - (p.v[1][1] - p.v[0][1]) * (p.v[2][0] - p.v[0][0]);
        CHECK(nz > 0);
        // Material: thickness, file, up vector, no function file.
        const auto& m = s.bsdf_materials[i];
        REQUIRE(m.strings.size() == 6);
        const double thick = std::stod(m.strings[0]);
        CHECK(m.strings[2] == "0");
        CHECK(m.strings[3] == "1");
        CHECK(m.strings[4] == "0");
        CHECK(m.strings[5] == ".");
        if (i == 0 && doc.geometry) {
            CHECK(thick == doctest::Approx(t * 1.00004).epsilon(1e-5));
            CHECK(b.lo[2] == doctest::Approx(t * 0.00002).epsilon(1e-6));
        } else if (doc.geometry) {
            CHECK(thick == doctest::Approx(-t * 1.00004).epsilon(1e-5));
            CHECK(b.lo[2] == doctest::Approx(-t * 1.00002).epsilon(1e-6));
        } else {
            CHECK(thick == 0);
            CHECK(b.lo[2] == 0);
        }
    }
    if (!doc.geometry) {
        CHECK(s.faces == 0);
        return;
    }
    const MgfFigures m = mgf_figures(doc.geometry->mgf, bsdf::unit_factor(doc.geometry->unit));
    CHECK(s.faces == m.faces);
    CHECK(s.area == doctest::Approx(m.area).epsilon(1e-9));
    for (int k = 0; k < 3; ++k) {
        CHECK(s.box.lo[k] == doctest::Approx(m.box.lo[k]).epsilon(1e-9));
        CHECK(s.box.hi[k] == doctest::Approx(m.box.hi[k]).epsilon(1e-9));
    }
}

const char* kSlatsCm =
    "m alu =\n\tc\n\trd 0.6\n"
    "v a =\n\tp -22.5 -5 -2\nv b =\n\tp 22.5 -5 -2\nv c =\n\tp 22.5 -5 -0.5\nv d =\n\tp -22.5 -5 -0.5\n"
    "f a b c d\nxf -t 0 10 0\nf a b c d\nxf\n";

}  // namespace

TEST_CASE("pkgbsdf: frads blinds -> <name>.rad with the file's proxy and geometry") {
    TempDir dir;
    const std::string xml = test_data("frads_blinds30_klems.xml");
    {
        InDir in(dir.path);
        const auto r = run_tool("pkgbsdf", "'" + xml + "'");
        CHECK(r.status == 0);
        CHECK(r.out.empty());
    }
    const std::string rad = read_file(dir / "frads_blinds30_klems.rad");
    REQUIRE(!rad.empty());
    CHECK(rad.find("# Produced by: ") == 0);
    CHECK(rad.find(" frads_blinds30_klems.xml\n# Material 'Name' by 'Manufacturer'\n\n") != std::string::npos);
    CHECK(rad.find("void BSDF m_frads_blinds30_klems_f\n6 0.0316519 frads_blinds30_klems.xml 0 1 0 .\n0\n0\n") !=
          std::string::npos);
    CHECK(rad.find("m_frads_blinds30_klems_b") == std::string::npos);  // no non-diffuse back reflection
    CHECK(rad.find("## Translated from MGF Version 2.0\n") != std::string::npos);
    check_scene(xml, rad);
    const SceneFigures s = figures(rad);
    CHECK(s.faces == 76);
    CHECK(s.area == doctest::Approx(17.63865).epsilon(1e-9));
}

TEST_CASE("pkgbsdf: every shared XML file with geometry matches its embedded MGF") {
    int with_geometry = 0;
    const std::filesystem::path dirs[] = {std::filesystem::path(FASTBSDF_TEST_DATA) / "bsdf",
                                          std::filesystem::path(FASTBSDF_SHARED_DATA) / "xml",
                                          std::filesystem::path(FASTBSDF_SHARED_DATA) / "xml-quirks"};
    for (const std::filesystem::path& d : dirs) {
        if (!std::filesystem::exists(d)) continue;
        for (const auto& e : std::filesystem::directory_iterator(d)) {
            if (e.path().extension() != ".xml") continue;
            const std::string text = read_file(e.path());
            if (mgf_block(text).empty()) continue;
            ++with_geometry;
            CAPTURE(e.path().string());
            const auto r = run_tool("pkgbsdf", "-s '" + e.path().string() + "'");
            REQUIRE(r.status == 0);
            check_scene(e.path().string(), r.out);
        }
    }
    // tests/data: frads + pyradiance TT3; ../shared adds them again and the pyradiance Klems file.
    CHECK(with_geometry == (std::filesystem::exists(FASTBSDF_SHARED_DATA) ? 5 : 2));
}

TEST_CASE("pkgbsdf: a file without geometry: message, and the z = 0 proxy (also with -s)") {
    const std::string xml = test_data("radiance_testBSDF_tt3.xml");
    const auto r = run_tool("pkgbsdf", "-s '" + xml + "'");
    CHECK(r.status == 0);
    CHECK(r.err.find("no geometry") != std::string::npos);
    CHECK(r.out.find("# Material 'Bogus' by 'Test Guys'\n\nvoid BSDF m_radiance_testBSDF_tt3\n"
                     "6 0 radiance_testBSDF_tt3.xml 0 1 0 .\n") != std::string::npos);
    check_scene(xml, r.out);
    const SceneFigures s = figures(r.out);
    REQUIRE(s.proxies.size() == 1);
    CHECK(polygon_area(s.proxies[0].v) == doctest::Approx(0.45 * 0.20));
}

TEST_CASE("pkgbsdf: --mgf and --obj extract the geometry") {
    TempDir dir;
    const std::string xml = test_data("frads_blinds30_klems.xml");
    InDir in(dir.path);
    auto r = run_tool("pkgbsdf", "--mgf '" + xml + "'");
    CHECK(r.status == 0);
    std::string mgf = mgf_block(read_file(xml));
    if (mgf.back() != '\n') mgf += '\n';
    CHECK(read_file(dir / "frads_blinds30_klems.mgf") == mgf);
    r = run_tool("pkgbsdf", "--obj '" + xml + "'");
    CHECK(r.status == 0);
    const std::string obj = read_file(dir / "frads_blinds30_klems.obj");
    CHECK(obj.find("mtllib frads_blinds30_klems.mtl\n") != std::string::npos);
    std::size_t faces = 0;
    std::istringstream lines(obj);
    for (std::string l; std::getline(lines, l);) faces += l.rfind("f ", 0) == 0;
    CHECK(faces == 76);
    CHECK(read_file(dir / "frads_blinds30_klems.mtl").find("newmtl white_paint_50") != std::string::npos);
    r = run_tool("pkgbsdf", "-s --obj '" + xml + "'");
    CHECK(r.status == 0);
    CHECK(r.out.find("mtllib") == std::string::npos);
    r = run_tool("pkgbsdf", "--obj '" + test_data("radiance_testBSDF_tt3.xml") + "'");
    CHECK(r.status == 1);
    CHECK(r.err.find("no geometry") != std::string::npos);
}

TEST_CASE("pkgbsdf: --package then extraction gives the same faces") {
    TempDir dir;
    write_file(dir / "slats.mgf", kSlatsCm);
    const std::string xml = test_data("radiance_testBSDF_tt3.xml");
    auto r = run_tool("pkgbsdf", "--package '" + (dir / "slats.mgf").string() + "' --unit centimeter '" + xml +
                                     "' -o '" + (dir / "new.xml").string() + "'");
    REQUIRE(r.status == 0);
    CHECK(r.err.empty());  // the slats fit the 45 x 20 x 2.54 cm box
    const std::string packaged = read_file(dir / "new.xml");
    CHECK(packaged.find("<Geometry format=\"MGF\"><MGFblock unit=\"centimeter\">m alu =\n") != std::string::npos);
    r = run_tool("pkgbsdf", "-s '" + (dir / "new.xml").string() + "'");
    REQUIRE(r.status == 0);
    check_scene((dir / "new.xml").string(), r.out);
    const SceneFigures s = figures(r.out);
    REQUIRE(s.faces == 2);
    CHECK(s.area == doctest::Approx(2 * 0.45 * 0.015).epsilon(1e-12));
    CHECK(s.box.lo[2] == doctest::Approx(-0.02));
    CHECK(s.box.hi[2] == doctest::Approx(-0.005));
    // Front proxy at the file's thickness (2.54 cm).
    CHECK(r.out.find("void BSDF m_new_f\n6 0.025401 new.xml 0 1 0 .\n") != std::string::npos);

    // A file without Width and Height (as WINDOW writes them): a warning, and -f
    // supplies the dimensions so that the proxies can be made.
    std::string bare = read_file(xml);
    for (const std::string tag : {"\t\t<Height unit=\"centimeter\">20</Height>\n", "\t\t<Width unit=\"centimeter\">45</Width>\n"})
        bare.erase(bare.find(tag), tag.size());
    write_file(dir / "bare.xml", bare);
    r = run_tool("pkgbsdf", "--package '" + (dir / "slats.mgf").string() + "' --unit centimeter '" +
                                (dir / "bare.xml").string() + "' -o '" + (dir / "bare_geo.xml").string() + "'");
    CHECK(r.status == 0);
    CHECK(r.err.find("no Width and Height") != std::string::npos);
    r = run_tool("pkgbsdf", "-s '" + (dir / "bare_geo.xml").string() + "'");
    CHECK(r.status == 1);
    CHECK(r.err.find("zero width or height") != std::string::npos);
    r = run_tool("pkgbsdf", "-s --mgf '" + (dir / "bare_geo.xml").string() + "'");  // extraction needs no dimensions
    CHECK(r.status == 0);
    CHECK(r.out == kSlatsCm);
    r = run_tool("pkgbsdf", "--package '" + (dir / "slats.mgf").string() + "' --unit centimeter -f 'w=45;h=20' '" +
                                (dir / "bare.xml").string() + "' -o '" + (dir / "bare_geo.xml").string() + "'");
    CHECK(r.status == 0);
    CHECK(r.err.empty());
    r = run_tool("pkgbsdf", "-s '" + (dir / "bare_geo.xml").string() + "'");
    REQUIRE(r.status == 0);
    check_scene((dir / "bare_geo.xml").string(), r.out);
    CHECK(figures(r.out).faces == 2);

    // Geometry that sticks out of the box is packaged with a warning.
    write_file(dir / "wide.mgf", "v a =\n\tp 0 -1 0\nv b =\n\tp 2 -1 0\nv c =\n\tp 2 1 0\nf a b c\n");
    r = run_tool("pkgbsdf", "--package '" + (dir / "wide.mgf").string() + "' '" + xml + "'");
    CHECK(r.status == 0);
    CHECK(r.err.find("exceeds Width") != std::string::npos);
    CHECK(r.out.find("<MGFblock unit=\"meter\">") != std::string::npos);
    CHECK(r.err.find("not centred") != std::string::npos);
    r = run_tool("pkgbsdf", "--package '" + (dir / "wide.mgf").string() + "' --center '" + xml + "'");
    CHECK(r.status == 0);
    CHECK(r.err.find("not centred") == std::string::npos);
    CHECK(r.out.find("<MGFblock unit=\"meter\">xf -t -1.000000 -0.000000 0\nv a =") != std::string::npos);
}

TEST_CASE("pkgbsdf: bad input is an error with no output") {
    TempDir dir;
    InDir in(dir.path);
    const std::string good = test_data("radiance_testBSDF_tt3.xml");
    const std::string xml = read_file(good);
    const std::size_t at = xml.find("<Geometry></Geometry>");
    REQUIRE(at != std::string::npos);
    auto with_geometry = [&](const std::string& element) {
        std::string s = xml;
        s.replace(at, std::string("<Geometry></Geometry>").size(), element);
        return s;
    };
    write_file(dir / "badmgf.xml",
               with_geometry("<Geometry format=\"MGF\"><MGFblock unit=\"meter\">v a =\n\tp 0 0 0\nf a b c\n</MGFblock></Geometry>"));
    write_file(dir / "badunit.xml",
               with_geometry("<Geometry format=\"MGF\"><MGFblock unit=\"furlong\">v a =\n\tp 0 0 0\n</MGFblock></Geometry>"));
    write_file(dir / "nobsdf.xml", "<?xml version=\"1.0\"?>\n<WindowElement><FileType>BSDF</FileType><Optical><Layer>"
                                   "<Material><Width>1</Width><Height>1</Height></Material><DataDefinition>"
                                   "<IncidentDataStructure>Columns</IncidentDataStructure></DataDefinition>"
                                   "</Layer></Optical></WindowElement>\n");
    write_file(dir / "notxml.xml", "m alu =\n\trd 0.5\n");
    const std::size_t before = files_in(dir.path);
    struct Case {
        std::string args, message;
    };
    const Case cases[] = {
        {"./nosuch.xml", "no such file"},
        {"nosuch.xml", "cannot find"},
        {"./badmgf.xml", "undefined vertex 'b'"},
        {"./badunit.xml", "unknown unit 'furlong'"},
        {"./nobsdf.xml", "no Visible BSDF data"},
        {"./notxml.xml", "notxml.xml"},
        {"./slats.mgf", "does not end in '.xml'"},
    };
    for (const Case& c : cases) {
        for (const char* s : {"", "-s "}) {
            CAPTURE(c.args);
            const auto r = run_tool("pkgbsdf", s + c.args);
            CHECK(r.status == 1);
            CHECK(r.out.empty());
            CHECK(r.err.find("pkgbsdf: error: ") != std::string::npos);
            CHECK(r.err.find(c.message) != std::string::npos);
            CHECK(r.err.find("conversion of '" + c.args + "' failed") != std::string::npos);
        }
    }
    CHECK(files_in(dir.path) == before);  // no .rad, no temporary

    // One bad file among good ones: the good ones are converted, the status is 1.
    auto r = run_tool("pkgbsdf", "./badmgf.xml '" + good + "'");
    CHECK(r.status == 1);
    CHECK(std::filesystem::exists(dir / "radiance_testBSDF_tt3.rad"));
    CHECK(!std::filesystem::exists(dir / "badmgf.rad"));

    // Usage errors.
    r = run_tool("pkgbsdf", "");
    CHECK(r.status == 1);
    CHECK(r.err.find("missing XML input") != std::string::npos);
    r = run_tool("pkgbsdf", "-s '" + good + "' '" + good + "'");
    CHECK(r.status == 1);
    CHECK(r.err.find("cannot send multiple BSDFs to stdout") != std::string::npos);
    CHECK(r.out.empty());

    // Packaging: unknown unit, malformed geometry, no BSDF: no output file.
    write_file(dir / "slats.mgf", kSlatsCm);
    write_file(dir / "broken.mgf", "v a =\n\tp 0 0 0\nf a b c\n");
    const Case pk[] = {
        {"--package slats.mgf --unit furlong '" + good + "' -o out.xml", "unknown unit 'furlong'"},
        {"--package broken.mgf '" + good + "' -o out.xml", "undefined vertex 'b'"},
        {"--package nosuch.mgf '" + good + "' -o out.xml", "nosuch.mgf"},
        {"--package slats.mgf ./nobsdf.xml -o out.xml", "no Visible BSDF data"},
    };
    for (const Case& c : pk) {
        CAPTURE(c.args);
        r = run_tool("pkgbsdf", c.args);
        CHECK(r.status == 1);
        CHECK(r.err.find(c.message) != std::string::npos);
        CHECK(!std::filesystem::exists(dir / "out.xml"));
    }
}

TEST_CASE("pkgbsdf: -i compiles the geometry with oconv and references it by instance") {
    TempDir dir;
    // A stand-in for Radiance's oconv that checks its arguments and writes the
    // scene it was given as the "octree".
    write_file(dir / "oconv", "#!/bin/sh\n[ \"$1\" = -f ] || exit 2\ncat \"$2\"\n");
    std::filesystem::permissions(dir / "oconv", std::filesystem::perms::owner_all);
    const char* old_path = std::getenv("PATH");
    const std::string saved = old_path ? old_path : "";
    setenv("PATH", (dir.path.string() + ":" + saved).c_str(), 1);
    const std::string xml = test_data("frads_blinds30_klems.xml");
    testing::ToolResult r;
    {
        InDir in(dir.path);
        r = run_tool("pkgbsdf", "-i '" + xml + "'");
    }
    setenv("PATH", saved.c_str(), 1);
    CHECK(r.status == 0);
    const std::string rad = read_file(dir / "frads_blinds30_klems.rad");
    CHECK(rad.find("\nvoid instance frads_blinds30_klems_g\n1 frads_blinds30_klems.oct\n0\n0\n") != std::string::npos);
    CHECK(rad.find("## Translated from MGF") == std::string::npos);
    const SceneFigures s = figures(rad);
    CHECK(s.proxies.size() == 1);
    CHECK(s.faces == 0);
    // What oconv received: the 76 faces in metres.
    const SceneFigures g = figures(read_file(dir / "frads_blinds30_klems.oct"));
    CHECK(g.faces == 76);
    CHECK(g.area == doctest::Approx(17.63865).epsilon(1e-9));
    std::size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path)) n += e.path().filename().string()[0] == '.';
    CHECK(n == 0);  // temporaries removed

    // Without oconv: a clear error and no files.
    setenv("PATH", "/nonexistent", 1);
    {
        TempDir empty;
        InDir in(empty.path);
        r = run_tool("pkgbsdf", "-i '" + xml + "'");
        CHECK(files_in(empty.path) == 0);
    }
    setenv("PATH", saved.c_str(), 1);
    CHECK(r.status == 1);
    CHECK(r.err.find("oconv") != std::string::npos);
}
