#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <libreduce/xml/xml_reader.h>

#include "bsdf_test_data.h"
#include "test_util.h"

using namespace bsdf;

namespace {

using testing::slurp;

void replace_all(std::string& s, const std::string& a, const std::string& b) {
    for (std::size_t p = s.find(a); p != std::string::npos; p = s.find(a, p + b.size())) s.replace(p, a.size(), b);
}

// A Klems-quarter document in the layout of xml-format.md §12 with identity data
// (1/lambda on the diagonal): `sep` separates the numbers, `pad` surrounds
// keyword text.
std::string quarter_doc(const std::string& sep = " ", const std::string& pad = "", const std::string& root_ns =
                            " xmlns=\"http://windows.lbl.gov\"") {
    const KlemsBasis& B = KlemsBasis::quarter();
    std::ostringstream s;
    s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<WindowElement" << root_ns << ">\n<FileType>BSDF</FileType>\n"
      << "<Optical>\n<Layer>\n<Material><Name>Q</Name><Thickness unit=\"Millimeter\">6</Thickness>"
      << "<Width unit=\"millimeter\">1000</Width></Material>\n<DataDefinition>\n<IncidentDataStructure>" << pad
      << "Columns" << pad << "</IncidentDataStructure>\n<AngleBasis><AngleBasisName>LBNL/Klems Quarter"
      << "</AngleBasisName></AngleBasis>\n</DataDefinition>\n<WavelengthData>\n<Wavelength unit=\"Integral\">" << pad
      << "Visible" << pad << "</Wavelength>\n<WavelengthDataBlock>\n<WavelengthDataDirection>" << pad
      << "Transmission Front" << pad << "</WavelengthDataDirection>\n<ColumnAngleBasis>LBNL/Klems Quarter"
      << "</ColumnAngleBasis>\n<RowAngleBasis>LBNL/Klems Quarter</RowAngleBasis>\n<ScatteringData>\n";
    for (int o = 0; o < B.size(); ++o) {
        for (int i = 0; i < B.size(); ++i) s << (i ? sep : "") << (i == o ? 1.0 / B.lambda(o) : 0.0);
        s << "\n";
    }
    s << "</ScatteringData>\n</WavelengthDataBlock>\n</WavelengthData>\n</Layer>\n</Optical>\n</WindowElement>\n";
    return s.str();
}

// Runs the parser and returns the error text ("" if it loaded).
std::string error_of(const std::string& text, const std::string& name = "bad.xml") {
    try {
        parse_bsdf_document(text, name);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("xml_reader: every shared BSDF file loads") {
    for (const char* rel : testdata::kSharedXml) {
        const auto p = testdata::shared_or_skip(rel);
        if (!p) continue;
        CAPTURE(rel);
        BsdfDocument d;
        CHECK_NOTHROW(d = read_bsdf_document(*p));
        CHECK(!d.blocks.empty());
    }
}

TEST_CASE("xml_reader: tensor-tree files, metadata, comments") {
    const BsdfDocument d = read_bsdf_document(testdata::local("radiance_testBSDF_tt3.xml"));
    CHECK(d.structure == DataStructure::TensorTree3);
    CHECK(d.material.name == "Bogus");
    CHECK(d.material.manufacturer == "Test Guys");
    CHECK(*d.material.thickness == doctest::Approx(0.0254));
    CHECK(*d.material.height == doctest::Approx(0.20));
    CHECK(*d.material.width == doctest::Approx(0.45));
    CHECK(d.material.unit == "centimeter");
    REQUIRE(d.blocks.size() == 1);
    CHECK(d.blocks[0].direction == BlockDirection::ReflectionBack);
    CHECK(!d.blocks[0].is_matrix());
    CHECK(d.blocks[0].tree().rank() == 3);
    CHECK(!d.geometry);

    const BsdfDocument e = read_bsdf_document(testdata::local("ignis_simple_tensor_trans_tt4.xml"));
    CHECK(e.structure == DataStructure::TensorTree4);
    REQUIRE(e.comments.size() >= 1);
    CHECK(e.comments[0] == "Created by: Keyboard");
    CHECK(e.blocks[0].tree().values().size() == 1);
    CHECK(e.blocks[0].tree().values()[0] == doctest::Approx(0.254647909));
}

TEST_CASE("xml_reader: Klems files, WINDOW quirks (BOM, no namespace, Solar blocks)") {
    const auto p = testdata::shared_or_skip("xml/wincalc_SquareSlat_genBSDF_klems.xml");
    if (!p) return;
    const BsdfDocument d = read_bsdf_document(*p);
    CHECK(d.structure == DataStructure::Columns);
    CHECK(d.material.name == "genBSDF");
    CHECK(d.blocks.size() == 8);
    CHECK(!d.geometry);  // slat parameters, no MGFblock
    int solar = 0;
    for (const DataBlock& b : d.blocks) {
        solar += b.spectrum == Spectrum::Solar;
        CHECK(b.matrix().values.size() == 145u * 145u);
    }
    CHECK(solar == 4);
}

TEST_CASE("xml_reader: embedded MGF and stray text before the declaration") {
    const auto p = testdata::shared_or_skip("xml-quirks/pyradiance_blinds_klems_recoverline.xml");
    if (!p) return;
    const BsdfDocument d = read_bsdf_document(*p);
    REQUIRE(d.geometry);
    CHECK(d.geometry->unit == "meter");
    const std::string mgf = slurp(testdata::shared("geometry/pyradiance_blinds_embedded.mgf"));
    CHECK(d.geometry->mgf == mgf);
    CHECK(d.geometry->mgf_in_metres() == mgf);
    Geometry mm{"v a =\n", "millimeter"};
    CHECK(mm.mgf_in_metres() == "xf -s 0.00100\nv a =\n\nxf\n");
}

TEST_CASE("xml_reader: lenient syntax (CRLF, commas, padded keywords, other namespaces, BOM)") {
    const std::string base = quarter_doc();
    const BsdfDocument ref = parse_bsdf_document(base, "q.xml");
    REQUIRE(ref.blocks.size() == 1);
    CHECK(ref.blocks[0].matrix().at(3, 3) == doctest::Approx(1.0 / KlemsBasis::quarter().lambda(3)));
    CHECK(*ref.material.thickness == doctest::Approx(0.006));

    std::string crlf = base;
    replace_all(crlf, "\n", "\r\n");
    std::string bom = "\xEF\xBB\xBF" + base;
    std::string stray = "Recover using: genBSDF -recover /tmp/x\n" + base;
    for (const std::string& text : {crlf, bom, stray, quarter_doc(", "), quarter_doc(",\t"), quarter_doc("  ,  "),
                                    quarter_doc(" ", "\n\t\t"), quarter_doc(" ", "", ""),
                                    quarter_doc(" ", "", " xmlns=\"http://www.ise.fraunhofer.de\"")}) {
        const BsdfDocument d = parse_bsdf_document(text, "q.xml");
        REQUIRE(d.blocks.size() == 1);
        CHECK(d.blocks[0].direction == BlockDirection::TransmissionFront);
        CHECK(d.blocks[0].matrix().values == ref.blocks[0].matrix().values);
    }
    // Rows: incident index is the slow one.
    std::string rows = base;
    replace_all(rows, ">Columns<", ">Rows<");
    CHECK(parse_bsdf_document(rows).blocks[0].matrix().values == ref.blocks[0].matrix().values);
}

TEST_CASE("xml_reader: a custom basis defined in the file") {
    std::string text = quarter_doc();
    // Redefine the quarter basis under another name; the matrix refers to it.
    std::string def = "<AngleBasis><AngleBasisName>My Basis</AngleBasisName>";
    const KlemsBasis& Q = KlemsBasis::quarter();
    for (int b = 0; b < Q.band_count(); ++b)
        def += "<AngleBasisBlock><Theta>1</Theta><nPhis>" + std::to_string(Q.band(b).nphi) +
               "</nPhis><ThetaBounds><LowerTheta>" + std::to_string(Q.band(b).theta_lo) +
               "</LowerTheta><UpperTheta>" + std::to_string(Q.band(b).theta_hi) + "</UpperTheta></ThetaBounds></AngleBasisBlock>";
    def += "</AngleBasis>";
    replace_all(text, "</DataDefinition>", def + "</DataDefinition>");
    replace_all(text, "<ColumnAngleBasis>LBNL/Klems Quarter", "<ColumnAngleBasis>my basis");
    const BsdfDocument d = parse_bsdf_document(text);
    REQUIRE(d.bases.size() == 2);
    CHECK(d.blocks[0].matrix().incident.name() == "My Basis");
    CHECK(d.blocks[0].matrix().incident.size() == 41);
}

// Acceptance 5: one case each, with the file and the line in the message.
TEST_CASE("xml_reader: truncated file") {
    const std::string text = quarter_doc();
    const std::string e = error_of(text.substr(0, text.size() / 2));
    CHECK(e.find("bad.xml:") == 0);
    CHECK(e.find("malformed XML") != std::string::npos);
}

TEST_CASE("xml_reader: wrong number of values for the basis") {
    std::string text = quarter_doc();
    const std::size_t end = text.find("</ScatteringData>");
    const std::size_t last = text.rfind(" 0", end);
    text.erase(last, 2);  // one value short
    const std::string e = error_of(text);
    CHECK(e.find("bad.xml:17:") == 0);  // the ScatteringData line
    CHECK(e.find("found 1680 values, the basis needs 1681") != std::string::npos);
    std::string extra = quarter_doc();
    replace_all(extra, "</ScatteringData>", " 0.5\n</ScatteringData>");
    CHECK(error_of(extra).find("more than the 1681 values") != std::string::npos);
}

TEST_CASE("xml_reader: negative and NaN values") {
    std::string neg = quarter_doc();
    const std::size_t p = neg.find("\n0 ", neg.find("<ScatteringData>") + 20);
    neg.replace(p, 3, "\n-0.25 ");
    const std::string e = error_of(neg);
    CHECK(e.find("bad.xml:19:") == 0);  // second data row
    CHECK(e.find("negative value -0.25") != std::string::npos);
    std::string nan = quarter_doc();
    nan.replace(nan.find("\n0 ", nan.find("<ScatteringData>") + 20), 3, "\nnan ");
    CHECK(error_of(nan).find("NaN") != std::string::npos);
    // Trees too.
    std::string tree = slurp(testdata::local("ignis_simple_tensor_trans_tt4.xml"));
    replace_all(tree, "0.254647909", "-0.254647909");
    CHECK(error_of(tree).find("negative value") != std::string::npos);
    replace_all(tree, "-0.254647909", "nan");
    CHECK(error_of(tree).find("value 'nan' is not finite") != std::string::npos);
}

TEST_CASE("xml_reader: unknown IncidentDataStructure") {
    std::string text = quarter_doc();
    replace_all(text, ">Columns<", ">Diagonal<");
    const std::string e = error_of(text);
    CHECK(e.find("bad.xml:8:") == 0);
    CHECK(e.find("unsupported IncidentDataStructure 'Diagonal'") != std::string::npos);
}

TEST_CASE("xml_reader: missing file, non-BSDF XML, unknown basis, bad tree") {
    try {
        read_bsdf_document("/nonexistent/none.xml");
        CHECK(false);
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("/nonexistent/none.xml: cannot open file") == 0);
    }
    CHECK(error_of("<?xml version=\"1.0\"?>\n<html><body/></html>\n").find("not a BSDF file") != std::string::npos);
    CHECK(error_of("just text").find("not an XML file") != std::string::npos);
    std::string basis = quarter_doc();
    replace_all(basis, "<RowAngleBasis>LBNL/Klems Quarter", "<RowAngleBasis>LBNL/Klems Eighth");
    CHECK(error_of(basis).find("unknown angle basis 'LBNL/Klems Eighth'") != std::string::npos);
    std::string tree = slurp(testdata::local("ignis_simple_tensor_d2_trans_tt4.xml"));
    const std::size_t open = tree.find("{", tree.find("<ScatteringData>"));
    tree.erase(tree.find("{", open + 1), 1);  // a branch with a broken child
    CHECK(error_of(tree).find("bad.xml:") == 0);
}

TEST_CASE("xml_reader: line numbers count the stray text before the declaration") {
    std::string neg = quarter_doc();
    neg.replace(neg.find("\n0 ", neg.find("<ScatteringData>") + 20), 3, "\n-0.25 ");
    CHECK(error_of(neg).find("bad.xml:19:") == 0);
    CHECK(error_of("Recover using: genBSDF -recover /tmp/x\nsecond stray line\n" + neg).find("bad.xml:21:") == 0);
    CHECK(error_of("\xEF\xBB\xBF" + neg).find("bad.xml:19:") == 0);
}
