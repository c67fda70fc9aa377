#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <libreduce/tree/tree_text.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

#include "bsdf_test_data.h"
#include "test_util.h"

using namespace bsdf;

namespace {

using testing::slurp;

// The same nodes: each with the same first child or value and resolution.
bool same_nodes(const TensorTree& s, const TensorTree& t) {
    if (s.nodes().size() != t.nodes().size()) return false;
    for (std::size_t n = 0; n < s.nodes().size(); ++n)
        if (s.nodes()[n].first != t.nodes()[n].first || s.nodes()[n].log2_res != t.nodes()[n].log2_res) return false;
    return true;
}

void check_same_values(const BsdfDocument& a, const BsdfDocument& b) {
    CHECK(a.structure == b.structure);
    // Empty Name/Manufacturer come back as the template's text (wrapBSDF rule).
    if (!a.material.name.empty()) CHECK(a.material.name == b.material.name);
    if (!a.material.manufacturer.empty()) CHECK(a.material.manufacturer == b.material.manufacturer);
    CHECK(a.material.thickness == b.material.thickness);
    CHECK(a.material.width == b.material.width);
    CHECK(a.material.height == b.material.height);
    CHECK(a.geometry.has_value() == b.geometry.has_value());
    if (a.geometry && b.geometry) {
        CHECK(a.geometry->mgf == b.geometry->mgf);
        CHECK(a.geometry->unit == b.geometry->unit);
    }
    REQUIRE(a.blocks.size() == b.blocks.size());
    for (std::size_t k = 0; k < a.blocks.size(); ++k) {
        const DataBlock &x = a.blocks[k], &y = b.blocks[k];
        CHECK(x.direction == y.direction);
        CHECK(x.spectrum == y.spectrum);
        REQUIRE(x.is_matrix() == y.is_matrix());
        if (x.is_matrix()) {
            CHECK(x.matrix().incident == y.matrix().incident);
            CHECK(x.matrix().exiting == y.matrix().exiting);
            CHECK(x.matrix().values == y.matrix().values);
        } else {
            // Same structure and the same float values.
            const TensorTree &s = x.tree(), &t = y.tree();
            CHECK(s.rank() == t.rank());
            CHECK(same_nodes(s, t));
            CHECK(s.values() == t.values());
        }
    }
}

}  // namespace

TEST_CASE("xml_writer: reproduces wrapBSDF's testBSDF.xml byte for byte") {
    // wrapBSDF -a t3 -u centimeter -f 'm=Test Guys;n=Bogus;t=2.54;h=20;w=45;' -rb ttree.txt
    const std::string ref = slurp(testdata::local("radiance_testBSDF_tt3.xml"));
    BsdfDocument doc = parse_bsdf_document(ref, "testBSDF.xml");
    doc.material = MaterialInfo{};
    WriteConfig cfg;
    cfg.unit = "centimeter";
    cfg.fields = parse_field_assignments("m=Test Guys;n=Bogus;t=2.54;h=20;w=45;");
    REQUIRE(cfg.fields.size() == 5);
    CHECK(cfg.fields[0] == std::pair<std::string, std::string>{"m", "Test Guys"});
    CHECK(bsdf_document_to_string(doc, cfg) == ref);
}

TEST_CASE("xml_writer: Klems layout (xml-format.md 6.1, 7.2, 10, 12)") {
    const KlemsBasis& Q = KlemsBasis::quarter();
    BsdfDocument doc;
    doc.structure = DataStructure::Columns;
    doc.material.name = "Example Clear Opening";
    doc.material.manufacturer = "Spec Writers Inc";
    doc.material.thickness = 0.0;
    doc.material.width = 1.0;
    doc.material.height = 1.0;
    DataBlock b;
    b.direction = BlockDirection::TransmissionFront;
    KlemsMatrix m{Q, Q, std::vector<double>(41 * 41, 0.0)};
    for (int p = 0; p < 41; ++p) m.at(p, p) = 1 / Q.lambda(p);
    b.data = m;
    doc.blocks.push_back(b);
    WriteConfig cfg;
    cfg.unit = "millimeter";
    cfg.comments = {"Illustrative Klems Quarter example (values chosen by hand)"};
    const std::string s = bsdf_document_to_string(doc, cfg);
    // The header and basis part are genuine wrapBSDF output in the spec example.
    const std::string head =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<!-- Illustrative Klems Quarter example (values chosen by hand) -->\n"
        "<WindowElement xmlns=\"http://windows.lbl.gov\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
        "xsi:schemaLocation=\"http://windows.lbl.gov/BSDF-v1.4.xsd\">\n"
        "<WindowElementType>System</WindowElementType>\n<FileType>BSDF</FileType>\n<Optical>\n<Layer>\n"
        "\t<Material>\n\t\t<Name>Example Clear Opening</Name>\n\t\t<Manufacturer>Spec Writers Inc</Manufacturer>\n"
        "\t\t<DeviceType>Other</DeviceType>\n\t\t<Thickness unit=\"millimeter\">0</Thickness>\n"
        "\t\t<Width unit=\"millimeter\">1000</Width>\n\t\t<Height unit=\"millimeter\">1000</Height>\n\t</Material>\n"
        "\t<Geometry></Geometry>\n\t<DataDefinition>\n\t\t<IncidentDataStructure>Columns</IncidentDataStructure>\n"
        "\t\t<AngleBasis>\n\t\t\t<AngleBasisName>LBNL/Klems Quarter</AngleBasisName>\n"
        "\t\t\t<AngleBasisBlock>\n\t\t\t\t<Theta>0</Theta>\n\t\t\t\t<nPhis>1</nPhis>\n\t\t\t\t<ThetaBounds>\n"
        "\t\t\t\t\t<LowerTheta>0</LowerTheta>\n\t\t\t\t\t<UpperTheta>9</UpperTheta>\n\t\t\t\t</ThetaBounds>\n"
        "\t\t\t</AngleBasisBlock>\n\t\t\t<AngleBasisBlock>\n\t\t\t\t<Theta>18</Theta>\n";
    CHECK(s.substr(0, head.size()) == head);
    CHECK(s.find("\t\t\t\t<Theta>36.5</Theta>\n") != std::string::npos);
    CHECK(s.find("\t\t\t</AngleBasisBlock>\n\t\t\t</AngleBasis>\n\t</DataDefinition>\n") != std::string::npos);
    const std::string block =
        "\t<WavelengthData>\n\t\t<LayerNumber>System</LayerNumber>\n"
        "\t\t<Wavelength unit=\"Integral\">Visible</Wavelength>\n"
        "\t\t<SourceSpectrum>CIE Illuminant D65 1nm.ssp</SourceSpectrum>\n"
        "\t\t<DetectorSpectrum>ASTM E308 1931 Y.dsp</DetectorSpectrum>\n\t\t<WavelengthDataBlock>\n"
        "\t\t\t<WavelengthDataDirection>Transmission Front</WavelengthDataDirection>\n"
        "\t\t\t<ColumnAngleBasis>LBNL/Klems Quarter</ColumnAngleBasis>\n"
        "\t\t\t<RowAngleBasis>LBNL/Klems Quarter</RowAngleBasis>\n"
        "\t\t\t<ScatteringDataType>BTDF</ScatteringDataType>\n\t\t\t<ScatteringData>\n"
        " 1.301e+01 0.000e+00 0.000e+00";
    CHECK(s.find(block) != std::string::npos);
    CHECK(s.find(" 0.000e+00 1.539e+01\n\t\t\t</ScatteringData>\n\t\t</WavelengthDataBlock>\n\t</WavelengthData>\n"
                 "</Layer>\n</Optical>\n</WindowElement>\n") != std::string::npos);
    // Reading it back gives the values to the written precision.
    const BsdfDocument back = parse_bsdf_document(s);
    CHECK(back.blocks[0].matrix().at(0, 0) == doctest::Approx(13.01).epsilon(1e-4));
    CHECK(*back.material.width == doctest::Approx(1.0));
}

TEST_CASE("xml_writer: WINDOW 6 template, fields, geometry and escaping") {
    BsdfDocument doc = read_bsdf_document(testdata::local("ignis_simple_tensor_trans_tt4.xml"));
    doc.material = MaterialInfo{};
    doc.geometry = Geometry{"o a & b <c>\r\nv 1 =\n", "millimeter"};
    WriteConfig cfg;
    cfg.window6 = true;
    cfg.fields = parse_field_assignments(" n=My Shade ; eo=0.2;Colour=red");
    const std::string s = bsdf_document_to_string(doc, cfg);
    CHECK(s.find("\t<Material>\n\t\t<Name>My Shade </Name>\n\t\t<Manufacturer></Manufacturer>\n"
                 "\t\t<Thickness></Thickness>\n\t\t<DeviceType>Other</DeviceType>\n"
                 "\t\t<ThermalConductivity>1</ThermalConductivity>\n\t\t<EmissivityFront>0.9</EmissivityFront>\n"
                 "\t\t<EmissivityBack>0.9</EmissivityBack>\n\t\t<TIR>0.1</TIR>\n"
                 "\t\t<EffectiveOpennessFraction>0.2</EffectiveOpennessFraction>\n\t\t<Colour>red</Colour>\n"
                 "\t</Material>\n") != std::string::npos);
    CHECK(s.find("\t<Geometry format=\"MGF\"><MGFblock unit=\"millimeter\">o a &amp; b &lt;c&gt;&#xD;\nv 1 =\n"
                 "</MGFblock></Geometry>\n") != std::string::npos);
    std::ostringstream os;
    const auto w = write_bsdf_document(os, doc, cfg);
    CHECK(w.size() == 3);  // unknown field; Manufacturer and Thickness unassigned
    const BsdfDocument back = parse_bsdf_document(s);
    REQUIRE(back.geometry);
    CHECK(back.geometry->mgf == "o a & b <c>\r\nv 1 =\n");
    CHECK_THROWS_AS(parse_field_assignments("novalue"), UsageError);
    // Comments that XML could not hold ("--", a trailing '-') are written with
    // blanks between the hyphens, and the file stays well formed.
    WriteConfig bad;
    bad.comments = {"a --> b"};
    CHECK_THROWS_AS(bsdf_document_to_string(doc, bad), UsageError);  // as wrapBSDF
    WriteConfig dashes;
    dashes.comments = {"bsdf2klems --centre x.xml", "ends -", "a --- b"};
    const std::string d = bsdf_document_to_string(doc, dashes);
    CHECK(d.find("<!-- bsdf2klems - -centre x.xml -->") != std::string::npos);
    CHECK(d.find("<!-- a - - - b -->") != std::string::npos);
    CHECK(d.find("<!-- ends -  -->") != std::string::npos);
    const BsdfDocument reread = parse_bsdf_document(d);
    CHECK(reread.blocks.size() == doc.blocks.size());
}

// Acceptance 2: write then read gives back the same values, for every shared file.
TEST_CASE("xml_writer: round trip of every shared XML file") {
    const std::string dir = (std::filesystem::temp_directory_path() / "fastbsdf-roundtrip").string();
    std::filesystem::create_directories(dir);
    for (const char* rel : testdata::kSharedXml) {
        const auto p = testdata::shared_or_skip(rel);
        if (!p) continue;
        CAPTURE(rel);
        const BsdfDocument doc = read_bsdf_document(*p);
        WriteConfig cfg;
        cfg.exact_values = true;
        const std::string out = dir + "/out.xml";
        write_bsdf_document_file(out, doc, cfg);
        const BsdfDocument back = read_bsdf_document(out);
        check_same_values(doc, back);
        // Default (Radiance) number format: trees keep their structure, values
        // agree to the printed precision.
        if (is_tree(doc.structure)) {
            const BsdfDocument radiance = parse_bsdf_document(bsdf_document_to_string(doc, WriteConfig{}));
            for (std::size_t k = 0; k < doc.blocks.size(); ++k) {
                const auto &a = doc.blocks[k].tree().values(), &b = radiance.blocks[k].tree().values();
                REQUIRE(a.size() == b.size());
                for (std::size_t i = 0; i < a.size(); i += 97) CHECK(b[i] == doctest::Approx(a[i]).epsilon(1e-3));
            }
        }
    }
    std::filesystem::remove_all(dir);
}

TEST_CASE("xml_writer: compact trees keep the structure, values to 6 digits, no indentation") {
    // Every shared tree file written with compact_trees: the same nodes, values
    // within 5.2e-6 relative (%.6g, then float), no line starting with a blank, and fewer bytes
    // than the reducer's layout.
    int trees = 0;
    for (const char* rel : testdata::kSharedXml) {
        const auto p = testdata::shared_or_skip(rel);
        if (!p) continue;
        const BsdfDocument doc = read_bsdf_document(*p);
        if (!is_tree(doc.structure)) continue;
        CAPTURE(rel);
        ++trees;
        WriteConfig cfg;
        cfg.compact_trees = true;
        const std::string text = bsdf_document_to_string(doc, cfg);
        CHECK(text.size() < bsdf_document_to_string(doc, WriteConfig{}).size());
        const std::size_t data = text.find("<ScatteringData>");
        REQUIRE(data != std::string::npos);
        CHECK(text.find("\n ", data) == std::string::npos);
        const BsdfDocument back = parse_bsdf_document(text);
        REQUIRE(back.blocks.size() == doc.blocks.size());
        for (std::size_t k = 0; k < doc.blocks.size(); ++k) {
            const TensorTree &s = doc.blocks[k].tree(), &t = back.blocks[k].tree();
            CHECK(same_nodes(s, t));
            REQUIRE(s.values().size() == t.values().size());
            double worst = 0;
            for (std::size_t i = 0; i < s.values().size(); ++i) {
                const double a = s.values()[i], b = t.values()[i];
                worst = std::max(worst, a > 0 ? std::fabs(b - a) / a : std::fabs(b));
            }
            CHECK(worst <= 5.2e-6);  // half a unit of the 6th digit, plus float rounding
        }
    }
    if (trees == 0) MESSAGE("no shared tree file: compact-tree check skipped");
    // A one-leaf tree and a two-level tree, built here (no shared data needed).
    TensorTree one(4);
    one.nodes().resize(1);
    one.nodes()[0].first = 0;
    one.nodes()[0].log2_res = 0;
    one.values().push_back(0.123456789f);
    BsdfDocument d;
    d.structure = DataStructure::TensorTree4;
    DataBlock b;
    b.direction = BlockDirection::TransmissionFront;
    b.wavelength = "Visible";
    b.data = one;
    d.blocks.push_back(b);
    WriteConfig cfg;
    cfg.compact_trees = true;
    const std::string text = bsdf_document_to_string(d, cfg);
    CHECK(text.find("<ScatteringData>\n{0.123457}\n") != std::string::npos);
    // A branch over 16 children: one-value leaves and, last, a leaf of 16 values
    // (all exact in 6 digits): its braces on their own lines, and the same tree
    // read back.
    TensorTree branch(4);
    branch.nodes().resize(17);
    branch.nodes()[0].first = 1;
    branch.nodes()[0].log2_res = -1;
    for (int c = 0; c < 16; ++c) {
        branch.nodes()[std::size_t(1 + c)].first = std::uint32_t(c);
        branch.nodes()[std::size_t(1 + c)].log2_res = 0;
    }
    branch.nodes()[16].log2_res = 1;  // values 15 .. 30
    for (int k = 0; k < 31; ++k) branch.values().push_back(float(k) / 64);
    d.blocks[0].data = branch;
    const std::string grid_text = bsdf_document_to_string(d, cfg);
    CHECK(grid_text.find("<ScatteringData>\n{\n{0}\n{0.015625}\n") != std::string::npos);
    CHECK(grid_text.find("\n{0.234375 0.25 0.265625 ") != std::string::npos);
    CHECK(grid_text.find("0.46875}\n}\n") != std::string::npos);
    const BsdfDocument back = parse_bsdf_document(grid_text);
    REQUIRE(back.blocks.size() == 1);
    CHECK(same_nodes(back.blocks[0].tree(), d.blocks[0].tree()));
    CHECK(back.blocks[0].tree().values() == d.blocks[0].tree().values());
}

TEST_CASE("xml_writer: atomic file write replaces the target, errors name the path") {
    const BsdfDocument doc = read_bsdf_document(testdata::local("ignis_simple_tensor_trans_tt4.xml"));
    const auto dir = std::filesystem::temp_directory_path() / "fastbsdf-atomic";
    std::filesystem::create_directories(dir);
    const std::string out = (dir / "a.xml").string();
    { std::ofstream(out) << "old"; }
    write_bsdf_document_file(out, doc, WriteConfig{});
    CHECK(slurp(out) == bsdf_document_to_string(doc, WriteConfig{}));
    int files = 0;
    for (auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
    CHECK(files == 1);  // no temporary left behind
    std::filesystem::remove_all(dir);
    try {
        write_bsdf_document_file("/nonexistent-dir/x.xml", doc, WriteConfig{});
        CHECK(false);
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("/nonexistent-dir/x.xml") == 0);
    }
}

TEST_CASE("xml_writer: a file-defined basis is written and read back") {
    const KlemsBasis custom("My Basis", {10, 50, 90}, {1, 6, 12});
    BsdfDocument doc;
    doc.structure = DataStructure::Columns;
    DataBlock b;
    b.direction = BlockDirection::ReflectionFront;
    KlemsMatrix m{custom, custom, std::vector<double>(19 * 19, 0.0)};
    for (std::size_t k = 0; k < m.values.size(); ++k) m.values[k] = 0.001 * double(k % 17);
    b.data = m;
    doc.blocks.push_back(b);
    WriteConfig cfg;
    cfg.exact_values = true;
    const std::string s = bsdf_document_to_string(doc, cfg);
    CHECK(s.find("<AngleBasisName>My Basis</AngleBasisName>") != std::string::npos);
    CHECK(s.find("\t\t\t\t<Theta>30</Theta>\n\t\t\t\t<nPhis>6</nPhis>") != std::string::npos);
    const BsdfDocument back = parse_bsdf_document(s);
    REQUIRE(back.blocks.size() == 1);
    CHECK(back.blocks[0].matrix().incident == custom);
    CHECK(back.blocks[0].matrix().values == m.values);
}
